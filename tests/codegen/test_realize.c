/* test_realize.c: the real block-diagonal realization (codegen/src/
 * realize.c) -- equivalence with the design's (Ac, Bc, Cc, Dc, Bcu) on a
 * frequency grid, block structure, exact internal model, refusals. */
#include <math.h>

#include "cg_close.h"
#include "cg_test.h"
#include "core/dense.h"

/* Synthetic design (brief: THE CONTROLLER FORM) at 1 and 10 kHz: the
 * realized transfer functions from [y, u_app - u] to u agree to 1e-10
 * (FIXEDPOINT.md "Checks worth having"), the internal model is the last
 * three blocks, resonators with e = 2 sin(theta/2), and G has zero
 * internal-model rows. */
static void check_synthetic(pz_ctx *c, int tenk)
{
    cg_inputs *in = cg_test_load(c, tenk);
    cg_real *r = NULL;
    double err = 1.0;
    int k, i, nres = 0;
    assert_int_equal(cg_realize(c, &in->d, &r), PZ_OK);
    assert_int_equal(cg_real_check(c, &in->d, r, 400, &err), PZ_OK);
    print_message("%s: equivalence error %.3g, off-block %.3g, cond(P) %.3g,"
                  " %d blocks\n", CG_TEST_NAMES[tenk], err, r->offblock,
                  r->cond_P, r->nblk);
    assert_true(err < 1e-10);
    for (k = 0; k < r->nblk; k++) {
        if (r->bkind[k] != CG_BLK_RESONATOR)
            continue;
        assert_int_equal(r->bstart[k], in->d.n_est + 2 * nres);
        assert_close(r->e[k], 2.0 * sin(0.5 * in->theta[nres]), 0, 0);
        /* det of the magic circle is 1: 1 (1 - e^2) + e^2 */
        assert_close(PZ_AT(r->A, r->bstart[k], r->bstart[k]) *
                         PZ_AT(r->A, r->bstart[k] + 1, r->bstart[k] + 1)
                     - PZ_AT(r->A, r->bstart[k], r->bstart[k] + 1) *
                         PZ_AT(r->A, r->bstart[k] + 1, r->bstart[k]),
                     1.0, 1e-15, 0);
        nres++;
    }
    assert_int_equal(nres, in->d.ntones);
    for (i = in->d.n_est; i < r->nz; i++)
        for (k = 0; k < r->nu; k++)
            assert_true(PZ_AT(r->G, i, k) == 0.0);
    /* unstable compensator modes come first */
    for (k = 1; k < r->nblk; k++)
        assert_true(!(r->bunstable[k] && !r->bunstable[k - 1]));
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
}

static void test_synthetic_1k(void **state)
{
    check_synthetic((pz_ctx *)*state, 0);
}

static void test_synthetic_10k(void **state)
{
    check_synthetic((pz_ctx *)*state, 1);
}

static void test_mimo(void **state)
{
    check_synthetic((pz_ctx *)*state, 4);
}

/* A constructed controller: estimator block V diag(blocks) V^-1 with an
 * unstable real pole 1.05, a stable real pole 0.5, a pair at radius 0.99
 * and 0.3 rad; one tone at 0.2 rad; random coupling A12, B, C, G.  The
 * realization must find the unstable pole first and agree to 1e-10. */
static void test_constructed(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_mat *Ac = NULL, *Bc = NULL, *Cc = NULL, *Dc = NULL, *Bcu = NULL;
    pz_mat *V = NULL, *J = NULL, *VJ = NULL, *A11 = NULL;
    cg_design d;
    cg_real *r = NULL;
    double th = 0.2, err = 1.0, Vi[16];
    /* V and its inverse, both exact in binary: V = I + N, N nilpotent */
    double Vx[16] = {1, 0, 0, 0, 0.5, 1, 0, 0, -0.25, 0.75, 1, 0,
                     0.125, -0.5, 0.25, 1};
    int i, j, k;
    uint32_t seed = 12345u;
    assert_int_equal(pz_mat_new(c, 8, 8, &Ac), PZ_OK);
    assert_int_equal(pz_mat_new(c, 8, 1, &Bc), PZ_OK);
    assert_int_equal(pz_mat_new(c, 1, 8, &Cc), PZ_OK);
    assert_int_equal(pz_mat_new(c, 1, 1, &Dc), PZ_OK);
    assert_int_equal(pz_mat_new(c, 8, 1, &Bcu), PZ_OK);
    assert_int_equal(pz_mat_new(c, 4, 4, &V), PZ_OK);
    assert_int_equal(pz_mat_new(c, 4, 4, &J), PZ_OK);
    memcpy(V->x, Vx, sizeof Vx);
    /* inverse of unit upper triangular V by back substitution */
    for (j = 0; j < 4; j++)
        for (i = 3; i >= 0; i--) {
            double s = i == j ? 1.0 : 0.0;
            for (k = i + 1; k < 4; k++)
                s -= Vx[i + 4 * k] * Vi[k + 4 * j];
            Vi[i + 4 * j] = s;
        }
    PZ_AT(J, 0, 0) = 0.5;
    PZ_AT(J, 1, 1) = 0.99 * cos(0.3);
    PZ_AT(J, 1, 2) = 0.99 * sin(0.3);
    PZ_AT(J, 2, 1) = -0.99 * sin(0.3);
    PZ_AT(J, 2, 2) = 0.99 * cos(0.3);
    PZ_AT(J, 3, 3) = 1.05;
    assert_int_equal(pz_mat_mul(c, 0, 0, V, J, &VJ), PZ_OK);
    memcpy(V->x, Vi, sizeof Vi);
    assert_int_equal(pz_mat_mul(c, 0, 0, VJ, V, &A11), PZ_OK);
    for (j = 0; j < 4; j++)
        for (i = 0; i < 4; i++)
            PZ_AT(Ac, i, j) = PZ_AT(A11, i, j);
    for (j = 0; j < 8; j++) {
        for (i = 0; i < 4; i++) {
            seed = seed * 1664525u + 1013904223u;
            if (j >= 4)
                PZ_AT(Ac, i, j) = ((double)(seed >> 8) / 16777216.0 - 0.5) * 0.1;
        }
    }
    for (k = 0; k < 2; k++) {
        double t = k == 0 ? th : 0.45;
        int p = 4 + 2 * k;
        PZ_AT(Ac, p, p) = cos(t);
        PZ_AT(Ac, p, p + 1) = sin(t);
        PZ_AT(Ac, p + 1, p) = -sin(t);
        PZ_AT(Ac, p + 1, p + 1) = cos(t);
        PZ_AT(Bc, p + 1, 0) = 1.0;
    }
    for (i = 0; i < 4; i++) {
        PZ_AT(Bc, i, 0) = 0.3 * (i + 1);
        PZ_AT(Bcu, i, 0) = 0.01 * (4 - i);
    }
    for (j = 0; j < 8; j++)
        PZ_AT(Cc, 0, j) = 0.2 * (j % 3) - 0.15;
    PZ_AT(Dc, 0, 0) = -0.7;
    {
        double thetas[2] = {th, 0.45};
        d.Ac = Ac;
        d.Bc = Bc;
        d.Cc = Cc;
        d.Dc = Dc;
        d.Bcu = Bcu;
        d.n_est = 4;
        d.ntones = 2;
        d.theta = thetas;
        d.T = 1e-3;
        assert_int_equal(cg_realize(c, &d, &r), PZ_OK);
        assert_int_equal(cg_real_check(c, &d, r, 300, &err), PZ_OK);
    }
    print_message("constructed: equivalence error %.3g, blocks %d\n", err,
                  r->nblk);
    assert_true(err < 1e-10);
    assert_int_equal(r->nblk, 5);
    assert_int_equal(r->bkind[0], CG_BLK_REAL);
    assert_true(r->bunstable[0]);
    assert_close(PZ_AT(r->A, 0, 0), 1.05, 1e-12, 0);
    for (k = 1; k < 3; k++)
        assert_false(r->bunstable[k]);
    assert_int_equal(r->bkind[3], CG_BLK_RESONATOR);
    assert_int_equal(r->bkind[4], CG_BLK_RESONATOR);
    /* the pair is normal: equal diagonal, opposite off-diagonals */
    for (k = 0; k < r->nblk; k++)
        if (r->bkind[k] == CG_BLK_PAIR) {
            int q = r->bstart[k];
            assert_true(PZ_AT(r->A, q, q) == PZ_AT(r->A, q + 1, q + 1));
            assert_true(PZ_AT(r->A, q, q + 1) == -PZ_AT(r->A, q + 1, q));
            assert_close(hypot(PZ_AT(r->A, q, q), PZ_AT(r->A, q, q + 1)), 0.99,
                         1e-12, 0);
        }
    cg_real_free(c, &r);
    pz_mat_free(c, &Ac);
    pz_mat_free(c, &Bc);
    pz_mat_free(c, &Cc);
    pz_mat_free(c, &Dc);
    pz_mat_free(c, &Bcu);
    pz_mat_free(c, &V);
    pz_mat_free(c, &J);
    pz_mat_free(c, &VJ);
    pz_mat_free(c, &A11);
}

/* A close pair of estimator poles (3e-5 rad apart): the decoupling
 * Sylvester solution would be large, so the pair stays one cluster block
 * (Schur form), and the realization still agrees to 1e-10; a well
 * separated pair (0.05 rad) is split into two normal pairs. */
static void test_close_pair(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    double dth[2] = {3e-5, 0.05};
    int v, k;
    for (v = 0; v < 2; v++) {
        cg_close cl;
        cg_real *r = NULL;
        double err = 1.0;
        int ncl = 0, npair = 0;
        cg_close_make(c, &cl, dth[v], 20.0);
        assert_int_equal(cg_realize(c, &cl.d, &r), PZ_OK);
        assert_int_equal(cg_real_check(c, &cl.d, r, 400, &err), PZ_OK);
        for (k = 0; k < r->nblk; k++) {
            ncl += r->bkind[k] == CG_BLK_CLUSTER;
            npair += r->bkind[k] == CG_BLK_PAIR;
        }
        print_message("poles %g rad apart: %d blocks (%d cluster, %d pairs), "
                      "equivalence %.3g, cond(P) %.3g\n", dth[v], r->nblk, ncl,
                      npair, err, r->cond_P);
        assert_true(err < 1e-10);
        if (v == 0) {
            assert_int_equal(ncl, 1);
            assert_int_equal(r->bstart[1] - r->bstart[0], 4);
        } else {
            assert_int_equal(ncl, 0);
            assert_int_equal(npair, 2);
        }
        cg_real_free(c, &r);
        cg_close_free(c, &cl);
    }
}

/* Refusals: each structural fault of the design gives PZ_ERR_INPUT with a
 * message naming the file and the entry. */
static void test_refusals(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    cg_inputs *in = cg_test_load(c, 0);
    cg_real *r = NULL;
    double keep;
    int st;
    keep = PZ_AT(in->Ac, 7, 2);
    PZ_AT(in->Ac, 7, 2) = 1e-3;
    st = cg_realize(c, &in->d, &r);
    assert_status_msg(c, st, PZ_ERR_INPUT, "Ac.mtx|(8,3)|internal-model rows");
    PZ_AT(in->Ac, 7, 2) = keep;
    pz_ctx_clear(c);
    keep = PZ_AT(in->Ac, 8, 9);
    PZ_AT(in->Ac, 8, 9) = keep * 1.001;
    st = cg_realize(c, &in->d, &r);
    assert_status_msg(c, st, PZ_ERR_INPUT, "Ac.mtx|rotation block of tone 2");
    PZ_AT(in->Ac, 8, 9) = keep;
    pz_ctx_clear(c);
    PZ_AT(in->Bcu, 10, 0) = 0.5;
    st = cg_realize(c, &in->d, &r);
    assert_status_msg(c, st, PZ_ERR_INPUT, "Bcu.mtx|(11,1)");
    PZ_AT(in->Bcu, 10, 0) = 0.0;
    pz_ctx_clear(c);
    in->d.n_est = 4;
    st = cg_realize(c, &in->d, &r);
    assert_status_msg(c, st, PZ_ERR_INPUT, "partition|nx_ctrl = 12");
    assert_null(r);
    cg_inputs_free(c, &in);
}

/* Every allocation failure is reported and leaks nothing. */
static int realize_once(pz_ctx *c, void *data)
{
    cg_real *r = NULL;
    int st = cg_realize(c, &((cg_inputs *)data)->d, &r);
    cg_real_free(c, &r);
    return st;
}

static void test_alloc_failures(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    cg_inputs *in = cg_test_load(c, 0);
    long n = pz_test_alloc_loop(realize_once, in);
    assert_true(n > 0);
    cg_inputs_free(c, &in);
}

/* The whole chain after the realization: scale, fixed-point build (with
 * its closed-loop checks), emission; each allocation failure is reported
 * and leaks nothing. */
typedef struct chain_data {
    cg_inputs *in;
    cg_real *r;
    const char *dir;
} chain_data;

static int chain_once(pz_ctx *c, void *data)
{
    chain_data *d = (chain_data *)data;
    cg_scale *s = NULL;
    cg_impl *im = NULL;
    cg_hw hw = cg_test_hw();
    cg_emit_info info;
    int st = cg_scale_compute(c, d->r, &d->in->p, &hw, &s);
    if (!st)
        st = cg_impl_build(c, d->r, s, &d->in->p, &hw, CG_NUM_FIXED, 16, 32, &im);
    if (!st) {
        memset(&info, 0, sizeof info);
        info.prefix = "ctrl";
        info.T = d->in->d.T;
        info.nvec = 20;
        st = cg_emit(c, im, d->r, s, &d->in->p, &hw, &info, d->dir);
    }
    cg_impl_free(c, &im);
    cg_scale_free(c, &s);
    return st;
}

static int inputs_once(pz_ctx *c, void *data)
{
    char dd[1024], rd[1024];
    cg_inputs *in = NULL;
    int st;
    (void)data;
    snprintf(dd, sizeof dd, "%s", pz_test_src("tests/data/synthetic/design"));
    snprintf(rd, sizeof rd, "%s", pz_test_src("tests/data/synthetic/reduce"));
    st = cg_inputs_load(c, dd, rd, &in);
    cg_inputs_free(c, &in);
    return st;
}

static void test_alloc_failures_chain(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    chain_data d;
    d.in = cg_test_load(c, 2);          /* order 8: fewer allocations */
    d.r = NULL;
    d.dir = pz_test_tmpdir("alloc_chain");
    assert_int_equal(cg_realize(c, &d.in->d, &d.r), PZ_OK);
    assert_true(pz_test_alloc_loop(chain_once, &d) > 0);
    assert_true(pz_test_alloc_loop(inputs_once, NULL) > 0);
    cg_real_free(c, &d.r);
    cg_inputs_free(c, &d.in);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_synthetic_1k, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_synthetic_10k, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mimo, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_constructed, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_close_pair, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_refusals, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_alloc_failures, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_alloc_failures_chain, pz_test_ctx_setup, pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
