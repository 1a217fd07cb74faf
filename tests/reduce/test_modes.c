/* test_modes.c: rd_modes_compute against an independent dense solve.
 *
 * Oracle: LAPACKE_dsygvd on the same K and M as dense matrices (LAPACK's
 * divide-and-conquer generalized symmetric eigensolver), to 1e-10 relative.
 * Invariants: relative residuals and M-orthonormality of every pair; the
 * inertia count (Sylvester) for missed modes; rigid-body modes of a free
 * chain (eigenvalue 0, shape constant).  Models: spring-mass chains with
 * unequal masses and springs (rd_testmat.c), and two identical decoupled
 * chains, whose eigenvalues are all exactly double.
 * Every test runs three times: with the single-vector Spectra path
 * (block 0), with block Lanczos in blocks of 1 (which, like any
 * single-vector Krylov method, finds one vector of an exactly degenerate
 * pair per run, so the inertia count's deflated re-runs are exercised on
 * the block path) and in blocks of 3 (which finds such pairs in one run).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pz_test.h"
#include "rd_testmat.h"
#include "reduce/modes.h"

static int g_block;            /* rd_modes_opts.block of this group */

static void opts_init(rd_modes_opts *o)
{
    rd_modes_opts_init(o);
    o->block = g_block;
}

typedef struct model {
    int n;
    double *Kd, *Md, *w;   /* dense K, M and their eigenvalues (dsygvd) */
    pz_sparse *K, *M;
} model;

static void model_make(pz_ctx *c, model *m, int n, int fixed, int doubled)
{
    double *K, *M;
    rdt_chain(n, fixed, &K, &M);
    if (doubled) {
        m->Kd = rdt_blkdiag2(n, K);
        m->Md = rdt_blkdiag2(n, M);
        free(K);
        free(M);
        n *= 2;
    } else {
        m->Kd = K;
        m->Md = M;
    }
    m->n = n;
    m->w = malloc((size_t)n * sizeof *m->w);
    assert_non_null(m->w);
    rdt_dense_eig(n, m->Kd, m->Md, m->w, NULL);
    m->K = rdt_sparse(c, n, m->Kd);
    m->M = rdt_sparse(c, n, m->Md);
}

static void model_free(pz_ctx *c, model *m)
{
    rdt_sparse_free(c, &m->K);
    rdt_sparse_free(c, &m->M);
    free(m->Kd);
    free(m->Md);
    free(m->w);
}

/* Phi' M Phi = I and residuals, recomputed here from the dense matrices */
static void check_pairs(const model *m, const rd_modes *md, double tol)
{
    int n = m->n;
    double *Kp = malloc((size_t)n * sizeof *Kp), *Mp = malloc((size_t)n * sizeof *Mp);
    assert_non_null(Kp);
    assert_non_null(Mp);
    for (int k = 0; k < md->r; k++) {
        const double *phi = &PZ_AT(md->Phi, 0, k);
        double rr = 0, nk = 0, nm = 0;
        for (int i = 0; i < n; i++) {
            Kp[i] = Mp[i] = 0;
            for (int j = 0; j < n; j++) {
                Kp[i] += m->Kd[i + (size_t)j * n] * phi[j];
                Mp[i] += m->Md[i + (size_t)j * n] * phi[j];
            }
        }
        for (int i = 0; i < n; i++) {
            double d = Kp[i] - md->lambda[k] * Mp[i];
            rr += d * d;
            nk += Kp[i] * Kp[i];
            nm += Mp[i] * Mp[i];
        }
        if (md->lambda[k] > 1e-8)
            assert_true(sqrt(rr) / (sqrt(nk) + md->lambda[k] * sqrt(nm)) <= tol);
        for (int l = 0; l < md->r; l++) {
            double g = 0;
            for (int i = 0; i < n; i++) g += PZ_AT(md->Phi, i, l) * Mp[i];
            assert_close(g, k == l ? 1.0 : 0.0, 0, tol);
        }
    }
    assert_true(md->max_resid <= tol);
    assert_true(md->orth <= tol);
    free(Kp);
    free(Mp);
}

static void test_fixed_chain_count(void **state)
{
    pz_ctx *c = *state;
    model m;
    rd_modes_opts o;
    rd_modes *md = NULL;

    model_make(c, &m, 40, 1, 0);
    opts_init(&o);
    o.count = 6;
    assert_int_equal(rd_modes_compute(c, m.K, m.M, &o, &md), PZ_OK);
    assert_int_equal(md->r, 6);
    for (int k = 0; k < 6; k++) {
        assert_close(md->lambda[k], m.w[k], 1e-10, 0);
        assert_close(md->freq_hz[k], sqrt(m.w[k]) / RDT_2PI, 1e-10, 0);
        assert_int_equal(md->number[k], k + 1);
    }
    assert_int_equal(md->count_below, 6);
    assert_int_equal(md->nrigid, 0);
    assert_int_equal(md->block, g_block);        /* the path asked for */
    assert_true(md->sigma < 0);
    check_pairs(&m, md, 1e-8);
    rd_modes_free(c, &md);
    model_free(c, &m);
}

static void test_free_chain_rigid(void **state)
{
    pz_ctx *c = *state;
    model m;
    rd_modes_opts o;
    rd_modes *md = NULL;

    model_make(c, &m, 30, 0, 0);
    opts_init(&o);
    o.count = 4;
    o.free = 1;
    o.sigma = -10.0;
    assert_int_equal(rd_modes_compute(c, m.K, m.M, &o, &md), PZ_OK);
    assert_int_equal(md->r, 4);
    assert_int_equal(md->nrigid, 1);
    /* rigid translation: lambda = 0 (to rounding of K's scale ~ 400) and a
     * constant shape */
    assert_close(md->lambda[0], 0.0, 0, 1e-10);
    assert_close(md->freq_hz[0], 0.0, 0, 1e-5);
    for (int i = 1; i < m.n; i++)
        assert_close(PZ_AT(md->Phi, i, 0), PZ_AT(md->Phi, 0, 0), 1e-9, 0);
    for (int k = 1; k < 4; k++) assert_close(md->lambda[k], m.w[k], 1e-10, 0);
    check_pairs(&m, md, 1e-8);
    rd_modes_free(c, &md);
    model_free(c, &m);
}

static void test_repeated_pairs_in_full(void **state)
{
    pz_ctx *c = *state;
    model m;
    rd_modes_opts o;
    rd_modes *md = NULL;

    /* two identical chains: every eigenvalue exactly double */
    model_make(c, &m, 25, 1, 1);
    opts_init(&o);
    o.count = 6;
    assert_int_equal(rd_modes_compute(c, m.K, m.M, &o, &md), PZ_OK);
    assert_int_equal(md->r, 6);
    for (int k = 0; k < 6; k++) assert_close(md->lambda[k], m.w[k], 1e-10, 0);
    for (int k = 0; k < 6; k += 2)
        assert_close(md->lambda[k], md->lambda[k + 1], 1e-12, 0);
    print_message("repeated: %d Lanczos run(s), %ld solves\n", md->nruns, md->nops);
    check_pairs(&m, md, 1e-8);
    rd_modes_free(c, &md);

    /* the 5th mode's partner is the 6th: asking for 5 keeps both */
    o.count = 5;
    assert_int_equal(rd_modes_compute(c, m.K, m.M, &o, &md), PZ_WARNING);
    assert_int_equal(md->r, 6);
    assert_non_null(strstr(c->warnings, "degenerate"));
    rd_modes_free(c, &md);
    pz_ctx_clear(c);

    /* band: the band edge between the 3rd and 4th distinct eigenvalue */
    opts_init(&o);
    o.select = RD_SELECT_BAND;
    o.fmax_hz = sqrt(0.5 * (m.w[5] + m.w[6])) / RDT_2PI;
    assert_int_equal(rd_modes_compute(c, m.K, m.M, &o, &md), PZ_OK);
    assert_int_equal(md->r, 6);
    for (int k = 0; k < 6; k++) assert_close(md->lambda[k], m.w[k], 1e-10, 0);
    rd_modes_free(c, &md);
    model_free(c, &m);
}

/* Exactly degenerate pairs in a model too large for the Krylov space to
 * break down first: a single-vector start [x1; x2] on two identical chains
 * spans only vectors [q(C1) x1; q(C1) x2], one of each pair, so the
 * partners come from the inertia count's deflated re-run (block 1), or
 * from the block's other start vectors (block 3). */
static void test_degenerate_rerun(void **state)
{
    pz_ctx *c = *state;
    model m;
    rd_modes_opts o;
    rd_modes *md = NULL;

    model_make(c, &m, 150, 1, 1);
    opts_init(&o);
    o.count = 4;
    assert_int_equal(rd_modes_compute(c, m.K, m.M, &o, &md), PZ_OK);
    print_message("degenerate, block %d: %d run(s), %ld solves, resid %.3g,"
                  " orth %.3g\n", g_block, md->nruns, md->nops, md->max_resid,
                  md->orth);
    assert_int_equal(md->r, 4);
    for (int k = 0; k < 4; k++) assert_close(md->lambda[k], m.w[k], 1e-10, 0);
    if (g_block == 1) assert_true(md->nruns >= 2);   /* deflation exercised */
    if (g_block == 3) assert_int_equal(md->nruns, 1);
    /* Both paths stop on Spectra's test, ||C y - theta y|| <= 1e-10 theta
     * for C = L^-1 M L^-T; in K phi - lambda M phi that residual is
     * amplified by up to (lambda_max - sigma) / (lambda - sigma), about
     * 1e2 on this 300-DOF chain pair after the polish: measured 1.3e-8
     * for blocks of 3, 5e-11 for Spectra, which converges past its test.
     * The contract is rd_modes_opts.tol (1e-6). */
    check_pairs(&m, md, 1e-7);
    rd_modes_free(c, &md);
    model_free(c, &m);
}

static void test_band_and_list(void **state)
{
    pz_ctx *c = *state;
    model m;
    rd_modes_opts o;
    rd_modes *md = NULL;
    int list[] = {2, 3, 5};

    model_make(c, &m, 50, 1, 0);
    opts_init(&o);
    o.select = RD_SELECT_BAND;
    o.fmax_hz = sqrt(0.5 * (m.w[6] + m.w[7])) / RDT_2PI;   /* 7 modes */
    assert_int_equal(rd_modes_compute(c, m.K, m.M, &o, &md), PZ_OK);
    assert_int_equal(md->r, 7);
    assert_int_equal(md->count_below, 7);
    for (int k = 0; k < 7; k++) assert_close(md->lambda[k], m.w[k], 1e-10, 0);
    check_pairs(&m, md, 1e-8);
    rd_modes_free(c, &md);

    opts_init(&o);
    o.select = RD_SELECT_LIST;
    o.list = list;
    o.nlist = 3;
    assert_int_equal(rd_modes_compute(c, m.K, m.M, &o, &md), PZ_OK);
    assert_int_equal(md->r, 3);
    for (int k = 0; k < 3; k++) {
        assert_int_equal(md->number[k], list[k]);
        assert_close(md->lambda[k], m.w[list[k] - 1], 1e-10, 0);
    }
    check_pairs(&m, md, 1e-8);
    rd_modes_free(c, &md);
    model_free(c, &m);
}

static void test_inertia_catches_missed_mode(void **state)
{
    pz_ctx *c = *state;
    model m;
    rd_modes_opts o;
    rd_modes *md = NULL;
    long cnt = -1;

    model_make(c, &m, 30, 1, 0);
    /* the count itself, against dsygvd: 4 eigenvalues below the midpoint */
    assert_int_equal(rd_modes_count_below(c, m.K, m.M, 0.5 * (m.w[3] + m.w[4]),
                                          &cnt), PZ_OK);
    assert_int_equal(cnt, 4);
    /* ask Lanczos for 2 modes, then claim the band holding 3 */
    opts_init(&o);
    o.count = 2;
    assert_int_equal(rd_modes_compute(c, m.K, m.M, &o, &md), PZ_OK);
    assert_int_equal(rd_modes_check_band(c, m.K, m.M, md,
                         sqrt(0.5 * (m.w[1] + m.w[2])) / RDT_2PI), PZ_OK);
    assert_status_msg(c, rd_modes_check_band(c, m.K, m.M, md,
                          sqrt(0.5 * (m.w[2] + m.w[3])) / RDT_2PI),
                      PZ_ERR_NUMERIC, "missed mode|3 eigenvalues|hold 2");
    rd_modes_free(c, &md);
    pz_ctx_clear(c);
    model_free(c, &m);
}

static void test_bad_inputs(void **state)
{
    pz_ctx *c = *state;
    model m;
    rd_modes_opts o;
    rd_modes *md = NULL;

    model_make(c, &m, 10, 1, 0);
    opts_init(&o);
    o.count = 10;                                /* = n: more than n - 1 */
    assert_status_msg(c, rd_modes_compute(c, m.K, m.M, &o, &md),
                      PZ_ERR_INPUT, "asks for 10 modes|10 DOFs");
    pz_ctx_clear(c);
    o.count = 0;
    assert_status_msg(c, rd_modes_compute(c, m.K, m.M, &o, &md),
                      PZ_ERR_INPUT, "at least one mode");
    pz_ctx_clear(c);
    opts_init(&o);
    o.block = -2;
    assert_status_msg(c, rd_modes_compute(c, m.K, m.M, &o, &md),
                      PZ_ERR_INPUT, "block = -2|block size");
    pz_ctx_clear(c);
    o.block = RD_BLOCK_MAX + 1;
    assert_status_msg(c, rd_modes_compute(c, m.K, m.M, &o, &md),
                      PZ_ERR_INPUT, "block = 65|block size");
    pz_ctx_clear(c);
    opts_init(&o);
    o.sigma = 5.0;
    assert_status_msg(c, rd_modes_compute(c, m.K, m.M, &o, &md),
                      PZ_ERR_INPUT, "sigma|negative");
    pz_ctx_clear(c);
    opts_init(&o);
    o.select = RD_SELECT_BAND;
    o.fmax_hz = 0.5 * sqrt(m.w[0]) / RDT_2PI;
    assert_status_msg(c, rd_modes_compute(c, m.K, m.M, &o, &md),
                      PZ_ERR_INPUT, "holds no mode");
    pz_ctx_clear(c);
    assert_null(md);
    model_free(c, &m);

    /* rigid-body mode in a model not declared free */
    model_make(c, &m, 12, 0, 0);
    opts_init(&o);
    o.count = 3;
    o.sigma = -10;
    assert_status_msg(c, rd_modes_compute(c, m.K, m.M, &o, &md),
                      PZ_ERR_INPUT, "rigid-body|not declared free");
    pz_ctx_clear(c);
    model_free(c, &m);

    /* K - sigma M singular: DOF 3 and 4 have no stiffness and a singular
     * mass block [1 1; 1 1] (positive diagonal), so K - sigma M has the
     * null vector e3 - e4 */
    model_make(c, &m, 8, 1, 0);
    {
        int n = 8;
        for (int i = 0; i < n; i++) {
            for (int j = 2; j < 4; j++) {
                m.Kd[i + (size_t)j * n] = m.Kd[j + (size_t)i * n] = 0;
                m.Md[i + (size_t)j * n] = m.Md[j + (size_t)i * n] = 0;
            }
        }
        for (int i = 2; i < 4; i++)
            for (int j = 2; j < 4; j++) m.Md[i + (size_t)j * n] = 1.0;
        rdt_sparse_free(c, &m.K);
        rdt_sparse_free(c, &m.M);
        m.K = rdt_sparse(c, n, m.Kd);
        m.M = rdt_sparse(c, n, m.Md);
    }
    opts_init(&o);
    o.count = 2;
    o.sigma = -1.0;
    assert_status_msg(c, rd_modes_compute(c, m.K, m.M, &o, &md),
                      PZ_ERR_INPUT, "not positive definite at DOF");
    pz_ctx_clear(c);
    /* a mass matrix with a zero diagonal */
    m.M->x[m.M->p[5]] = 0.0;
    assert_status_msg(c, rd_modes_compute(c, m.K, m.M, &o, &md),
                      PZ_ERR_INPUT, "M(6,6)|without mass");
    pz_ctx_clear(c);
    /* upper-triangle storage refused */
    m.K->i[m.K->p[1]] = 0;
    assert_status_msg(c, rd_modes_compute(c, m.K, m.M, &o, &md),
                      PZ_ERR_INPUT, "K|lower triangle");
    pz_ctx_clear(c);
    model_free(c, &m);
}

/* Subsets of a band result: no new solve, the same pairs */
static void test_subset(void **state)
{
    pz_ctx *c = *state;
    model m;
    rd_modes_opts o, so;
    rd_modes *all = NULL, *sub = NULL;
    int list[] = {2, 5};

    model_make(c, &m, 16, 1, 1);                 /* exact pairs, n = 32 */
    opts_init(&o);
    o.select = RD_SELECT_BAND;
    o.fmax_hz = sqrt(0.5 * (m.w[7] + m.w[8])) / RDT_2PI;    /* 8 modes */
    assert_int_equal(rd_modes_compute(c, m.K, m.M, &o, &all), PZ_OK);
    assert_int_equal(all->r, 8);
    rd_modes_opts_init(&so);
    so.count = 3;                                /* 3rd has its partner */
    assert_int_equal(rd_modes_subset(c, all, &so, &sub), PZ_OK);
    assert_non_null(strstr(c->warnings, "degenerate"));
    assert_int_equal(sub->r, 4);
    for (int k = 0; k < 4; k++) {
        assert_close(sub->lambda[k], m.w[k], 1e-10, 0);
        assert_close(PZ_AT(sub->Phi, 7, k), PZ_AT(all->Phi, 7, k), 0, 0);
    }
    rd_modes_free(c, &sub);
    pz_ctx_clear(c);
    so.count = 8;             /* all: complete, a partner would be below */
    assert_int_equal(rd_modes_subset(c, all, &so, &sub), PZ_OK);
    assert_int_equal(sub->r, 8);
    rd_modes_free(c, &sub);
    so.count = 9;                                /* beyond the set */
    assert_int_equal(rd_modes_subset(c, all, &so, &sub), PZ_WARNING);
    assert_null(sub);
    pz_ctx_clear(c);
    so.select = RD_SELECT_LIST;
    so.list = list;
    so.nlist = 2;
    assert_int_equal(rd_modes_subset(c, all, &so, &sub), PZ_OK);
    assert_int_equal(sub->r, 2);
    assert_int_equal(sub->number[1], 5);
    assert_close(sub->lambda[1], m.w[4], 1e-10, 0);
    rd_modes_free(c, &sub);
    so.select = RD_SELECT_BAND;
    so.fmax_hz = 2 * o.fmax_hz;                  /* beyond the set */
    assert_int_equal(rd_modes_subset(c, all, &so, &sub), PZ_WARNING);
    assert_null(sub);
    so.fmax_hz = 0.5 * sqrt(m.w[0]) / RDT_2PI;   /* below every mode */
    assert_status_msg(c, rd_modes_subset(c, all, &so, &sub), PZ_ERR_INPUT,
                      "holds no mode");
    pz_ctx_clear(c);
    rd_modes_free(c, &all);
    model_free(c, &m);
}

typedef struct alloc_case {
    model *m;
} alloc_case;

static int alloc_run(pz_ctx *c, void *data)
{
    alloc_case *a = data;
    rd_modes_opts o;
    rd_modes *md = NULL;
    int st;
    opts_init(&o);
    o.count = 3;
    st = rd_modes_compute(c, a->m->K, a->m->M, &o, &md);
    rd_modes_free(c, &md);
    return st;
}

static void test_alloc_failures(void **state)
{
    pz_ctx *c = *state;
    model m;
    alloc_case a = {&m};
    /* matrices from the fixture's context: the loop uses its own contexts */
    model_make(c, &m, 12, 1, 0);
    assert_true(pz_test_alloc_loop(alloc_run, &a) > 10);
    pz_suitesparse_install(c);
    model_free(c, &m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_fixed_chain_count,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_free_chain_rigid,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_repeated_pairs_in_full,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_degenerate_rerun,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_band_and_list,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_inertia_catches_missed_mode,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_bad_inputs,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_subset,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_alloc_failures,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
    };
    static const int blocks[] = {0, 1, 3};
    int fails = 0;
    for (size_t b = 0; b < sizeof blocks / sizeof blocks[0]; b++) {
        char name[32];
        g_block = blocks[b];
        snprintf(name, sizeof name, "modes, block %d", g_block);
        fails += _cmocka_run_group_tests(name, tests, sizeof tests / sizeof tests[0],
                                         NULL, NULL);
    }
    return fails;
}
