/* test_ss.c: the state-space model (1.6)-(1.8), modal damping and the
 * static correction.
 *
 * Oracles: a 2-DOF system whose modes are known in closed form
 * (K = 100 [2 -1; -1 2], M = 2 I: omega^2 = 50, 150, phi = [1 1]/2,
 * [1 -1]/2), with A, B, C, E, Cm written out by hand and the residual
 * flexibility of the truncated mode phi2 phi2' / omega2^2 (free variant:
 * phi2 phi2' / (omega2^2 - s)); and, on a 40-DOF chain with Rayleigh
 * damping, the full-order frequency response Cy (K - w^2 M + i w Dd)^{-1} Bu
 * by a dense complex solve (LAPACKE_zgesv), which the reduced model with the
 * static correction must match within 1% of the largest full-order response
 * below fmax (the criterion of issue 4).
 */
#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>

#include "pz_test.h"
#include "rd_testmat.h"
#include "reduce/modes.h"
#include "reduce/ss.h"

static pz_mat *mat(pz_ctx *c, int m, int n, const double *colmajor)
{
    pz_mat *A = NULL;
    assert_int_equal(pz_mat_new(c, m, n, &A), PZ_OK);
    if (colmajor) memcpy(A->x, colmajor, (size_t)m * (size_t)n * sizeof(double));
    return A;
}

/* rd_modes by hand: the first r of the given modes */
static rd_modes *modes_by_hand(pz_ctx *c, int n, int r, const double *lam,
                               const double *phi, double sigma)
{
    rd_modes *md = pz_calloc(c, 1, sizeof *md);
    assert_non_null(md);
    md->n = n;
    md->r = r;
    md->sigma = sigma;
    md->number = pz_malloc(c, (size_t)r, sizeof(int));
    md->lambda = pz_malloc(c, (size_t)r, sizeof(double));
    md->freq_hz = pz_malloc(c, (size_t)r, sizeof(double));
    md->resid = pz_calloc(c, (size_t)r, sizeof(double));
    for (int k = 0; k < r; k++) {
        md->number[k] = k + 1;
        md->lambda[k] = lam[k];
        md->freq_hz[k] = sqrt(lam[k]) / RDT_2PI;
    }
    md->Phi = mat(c, n, r, phi);
    return md;
}

static void assert_mat(const pz_mat *A, int m, int n, const double *want,
                       double tol)
{
    assert_int_equal(A->m, m);
    assert_int_equal(A->n, n);
    for (int j = 0; j < n; j++)
        for (int i = 0; i < m; i++)
            assert_close(PZ_AT(A, i, j), want[i + (size_t)j * m], tol, tol);
}

static void test_two_dof_by_hand(void **state)
{
    pz_ctx *c = *state;
    const double K2[] = {200, -100, -100, 200}, M2[] = {2, 0, 0, 2};
    const double lam[] = {50, 150}, phi[] = {0.5, 0.5, 0.5, -0.5};
    const double bu[] = {1, 0}, ew[] = {0, 1}, cy[] = {0, 1}, cm[] = {1, 0};
    const double z = 0.02, w1 = sqrt(50.0), w2 = sqrt(150.0);
    pz_sparse *K = rdt_sparse(c, 2, K2), *M = rdt_sparse(c, 2, M2);
    pz_mat *Bu = mat(c, 2, 1, bu), *Ew = mat(c, 2, 1, ew);
    pz_mat *Cy = mat(c, 1, 2, cy), *Cm = mat(c, 1, 2, cm);
    rd_modes *md = modes_by_hand(c, 2, 2, lam, phi, -1.0);
    rd_ss_opts o;
    rd_ss *ss = NULL;

    rd_ss_opts_init(&o);
    o.zeta = z;
    assert_int_equal(rd_ss_build(c, K, M, md, Bu, Ew, Cy, Cm, &o, &ss), PZ_OK);
    {
        /* A = [0 I; -Omega -Delta] (1.6), column-major */
        const double A[] = {0, 0, -50, 0,
                            0, 0, 0, -150,
                            1, 0, -2 * z * w1, 0,
                            0, 1, 0, -2 * z * w2};
        const double B[] = {0, 0, 0.5, 0.5}, E[] = {0, 0, 0.5, -0.5};
        const double C[] = {0.5, -0.5, 0, 0}, CM[] = {0.5, 0.5, 0, 0};
        const double zero[] = {0};
        assert_int_equal(ss->nx, 4);
        assert_mat(ss->A, 4, 4, A, 1e-14);
        assert_mat(ss->B, 4, 1, B, 1e-14);
        assert_mat(ss->E, 4, 1, E, 1e-14);
        assert_mat(ss->C, 1, 4, C, 1e-14);
        assert_mat(ss->Cm, 1, 4, CM, 1e-14);
        assert_mat(ss->D, 1, 1, zero, 0);
        assert_mat(ss->F, 1, 1, zero, 0);
        assert_close(ss->zeta[0], z, 1e-14, 0);
        assert_close(ss->zeta[1], z, 1e-14, 0);
    }
    rd_ss_free(c, &ss);

    /* one mode kept, static correction from K: D = Cy phi2 phi2' Bu / 150
     * = (-1/2)(1/2)/150 = -1/600; F = Cy phi2 phi2' Ew / 150 = 1/600 */
    md->r = 1;
    md->Phi->n = 1;
    o.static_correction = 1;
    assert_int_equal(rd_ss_build(c, K, M, md, Bu, Ew, Cy, Cm, &o, &ss), PZ_OK);
    assert_int_equal(ss->nx, 2);
    assert_close(PZ_AT(ss->D, 0, 0), -1.0 / 600.0, 1e-13, 0);
    assert_close(PZ_AT(ss->F, 0, 0), 1.0 / 600.0, 1e-13, 0);
    assert_close(ss->sc_shift, 0.0, 0, 0);
    rd_ss_free(c, &ss);

    /* per-mode ratios and matrix damping Dd = a M + b K: Delta = a + b w^2 */
    {
        double zs[] = {0.03};
        const double a = 0.4, b = 1e-3;
        double dd[4];
        pz_sparse *Dd;
        o.static_correction = 0;
        o.damping = RD_DAMP_ZETAS;
        o.zetas = zs;
        o.nzetas = 1;
        assert_int_equal(rd_ss_build(c, K, M, md, Bu, Ew, Cy, Cm, &o, &ss), PZ_OK);
        assert_close(PZ_AT(ss->A, 1, 1), -2 * 0.03 * w1, 1e-14, 0);
        rd_ss_free(c, &ss);
        for (int k = 0; k < 4; k++) dd[k] = a * M2[k] + b * K2[k];
        Dd = rdt_sparse(c, 2, dd);
        o.damping = RD_DAMP_MATRIX;
        o.Dd = Dd;
        assert_int_equal(rd_ss_build(c, K, M, md, Bu, Ew, Cy, Cm, &o, &ss), PZ_OK);
        assert_close(PZ_AT(ss->Delta, 0, 0), a + b * 50, 1e-13, 0);
        assert_close(ss->zeta[0], (a + b * 50) / (2 * w1), 1e-13, 0);
        rd_ss_free(c, &ss);
        rdt_sparse_free(c, &Dd);
    }
    md->r = 2;
    md->Phi->n = 2;
    rd_modes_free(c, &md);
    rdt_sparse_free(c, &K);
    rdt_sparse_free(c, &M);

    /* free 2-DOF: K = 100 [1 -1; -1 1], M = I, rigid mode kept, s = -10:
     * D = Cy phi2 phi2' Bu / (200 + 10) = -1/420 */
    {
        const double Kf[] = {100, -100, -100, 100}, Mf[] = {1, 0, 0, 1};
        const double lf[] = {0, 200};
        const double s2 = sqrt(0.5);
        const double pf[] = {s2, s2, s2, -s2};
        K = rdt_sparse(c, 2, Kf);
        M = rdt_sparse(c, 2, Mf);
        md = modes_by_hand(c, 2, 1, lf, pf, -10.0);
        rd_ss_opts_init(&o);
        o.static_correction = 1;
        /* not declared free: K is singular */
        assert_status_msg(c, rd_ss_build(c, K, M, md, Bu, Ew, Cy, Cm, &o, &ss),
                          PZ_ERR_INPUT, "rigid-body|declare the structure free");
        pz_ctx_clear(c);
        o.free = 1;
        assert_int_equal(rd_ss_build(c, K, M, md, Bu, Ew, Cy, Cm, &o, &ss), PZ_OK);
        assert_close(PZ_AT(ss->D, 0, 0), -1.0 / 420.0, 1e-12, 0);
        assert_close(ss->sc_shift, -10.0, 0, 0);
        assert_close(ss->zeta[0], 0.0, 0, 0);
        rd_ss_free(c, &ss);
        rd_modes_free(c, &md);
        rdt_sparse_free(c, &K);
        rdt_sparse_free(c, &M);
    }
    pz_mat_free(c, &Bu);
    pz_mat_free(c, &Ew);
    pz_mat_free(c, &Cy);
    pz_mat_free(c, &Cm);
}

static void test_bad_inputs(void **state)
{
    pz_ctx *c = *state;
    const double K2[] = {200, -100, -100, 200}, M2[] = {2, 0, 0, 2};
    const double lam[] = {50, 150}, phi[] = {0.5, 0.5, 0.5, -0.5};
    const double one[] = {1, 0, 0};
    pz_sparse *K = rdt_sparse(c, 2, K2), *M = rdt_sparse(c, 2, M2);
    pz_mat *Bu = mat(c, 2, 1, one), *B3 = mat(c, 3, 1, one), *Cy = mat(c, 1, 2, one);
    rd_modes *md = modes_by_hand(c, 2, 2, lam, phi, -1.0);
    rd_ss_opts o;
    rd_ss *ss = NULL;
    double zs[] = {0.01};

    rd_ss_opts_init(&o);
    assert_status_msg(c, rd_ss_build(c, K, M, md, B3, NULL, Cy, NULL, &o, &ss),
                      PZ_ERR_INPUT, "Bu is 3 x 1|expected 2 x 1");
    pz_ctx_clear(c);
    o.zeta = -0.1;
    assert_status_msg(c, rd_ss_build(c, K, M, md, Bu, NULL, Cy, NULL, &o, &ss),
                      PZ_ERR_INPUT, "damping ratio -0.1");
    pz_ctx_clear(c);
    o.damping = RD_DAMP_ZETAS;
    o.zetas = zs;
    o.nzetas = 1;
    assert_status_msg(c, rd_ss_build(c, K, M, md, Bu, NULL, Cy, NULL, &o, &ss),
                      PZ_ERR_INPUT, "1 damping ratios for 2 modes");
    pz_ctx_clear(c);
    o.damping = RD_DAMP_MATRIX;
    assert_status_msg(c, rd_ss_build(c, K, M, md, Bu, NULL, Cy, NULL, &o, &ss),
                      PZ_ERR_INPUT, "no damping matrix");
    pz_ctx_clear(c);
    assert_null(ss);
    rd_modes_free(c, &md);
    rdt_sparse_free(c, &K);
    rdt_sparse_free(c, &M);
    pz_mat_free(c, &Bu);
    pz_mat_free(c, &B3);
    pz_mat_free(c, &Cy);
}

/* Largest |H_red - H_full| over f in (0, fmax] relative to max |H_full|,
 * worst actuator-sensor pair. */
static double frf_error(int n, const double *Kd, const double *Md,
                        const double *Dd, const pz_mat *Bu, const pz_mat *Cy,
                        const rd_ss *ss, double fmax)
{
    int nu = Bu->n, ny = Cy->m, nx = ss->nx, nf = 300;
    double worst = 0.0;
    lapack_complex_double *Z = malloc((size_t)n * n * sizeof *Z);
    lapack_complex_double *X = malloc((size_t)n * nu * sizeof *X);
    lapack_complex_double *S = malloc((size_t)nx * nx * sizeof *S);
    lapack_complex_double *Y = malloc((size_t)nx * nu * sizeof *Y);
    double complex *Hf = malloc((size_t)nf * ny * nu * sizeof *Hf);
    double complex *Hr = malloc((size_t)nf * ny * nu * sizeof *Hr);
    lapack_int *ipiv = malloc((size_t)(n > nx ? n : nx) * sizeof *ipiv);
    assert_true(Z && X && S && Y && Hf && Hr && ipiv);
    for (int q = 0; q < nf; q++) {
        double w = RDT_2PI * fmax * (q + 1) / nf;
        /* full: (K - w^2 M + i w Dd) X = Bu */
        for (size_t k = 0; k < (size_t)n * n; k++)
            Z[k] = Kd[k] - w * w * Md[k] + I * w * Dd[k];
        for (int j = 0; j < nu; j++)
            for (int i = 0; i < n; i++) X[i + (size_t)j * n] = PZ_AT(Bu, i, j);
        assert_int_equal(LAPACKE_zgesv(LAPACK_COL_MAJOR, n, nu, Z, n, ipiv, X, n), 0);
        /* reduced: (i w I - A) Y = B, H = C Y + D */
        for (int j = 0; j < nx; j++)
            for (int i = 0; i < nx; i++)
                S[i + (size_t)j * nx] = (i == j ? I * w : 0) - PZ_AT(ss->A, i, j);
        for (int j = 0; j < nu; j++)
            for (int i = 0; i < nx; i++) Y[i + (size_t)j * nx] = PZ_AT(ss->B, i, j);
        assert_int_equal(LAPACKE_zgesv(LAPACK_COL_MAJOR, nx, nu, S, nx, ipiv, Y, nx), 0);
        for (int j = 0; j < nu; j++)
            for (int s = 0; s < ny; s++) {
                double complex hf = 0, hr = PZ_AT(ss->D, s, j);
                for (int i = 0; i < n; i++) hf += PZ_AT(Cy, s, i) * X[i + (size_t)j * n];
                for (int i = 0; i < nx; i++) hr += PZ_AT(ss->C, s, i) * Y[i + (size_t)j * nx];
                Hf[(q * ny + s) * nu + j] = hf;
                Hr[(q * ny + s) * nu + j] = hr;
            }
    }
    for (int j = 0; j < nu; j++)
        for (int s = 0; s < ny; s++) {
            double hmax = 0, dmax = 0;
            for (int q = 0; q < nf; q++) {
                size_t k = (size_t)(q * ny + s) * nu + j;
                if (cabs(Hf[k]) > hmax) hmax = cabs(Hf[k]);
                if (cabs(Hf[k] - Hr[k]) > dmax) dmax = cabs(Hf[k] - Hr[k]);
            }
            if (dmax / hmax > worst) worst = dmax / hmax;
        }
    free(Z); free(X); free(S); free(Y); free(Hf); free(Hr); free(ipiv);
    return worst;
}

static void test_frf_static_correction(void **state)
{
    pz_ctx *c = *state;
    int n = 40;
    double *Kd, *Md, *Dd, *w, fmax, err_sc, err_plain;
    const double a = 0.2, b = 2e-4;              /* Rayleigh alpha, beta */
    pz_sparse *K, *M, *Ds;
    pz_mat *Bu, *Cy;
    rd_modes_opts mo;
    rd_modes *md = NULL;
    rd_ss_opts o;
    rd_ss *ss = NULL;

    rdt_chain(n, 1, &Kd, &Md);
    Dd = malloc((size_t)n * n * sizeof *Dd);
    w = malloc((size_t)n * sizeof *w);
    assert_true(Dd && w);
    for (int k = 0; k < n * n; k++) Dd[k] = a * Md[k] + b * Kd[k];
    rdt_dense_eig(n, Kd, Md, w, NULL);
    K = rdt_sparse(c, n, Kd);
    M = rdt_sparse(c, n, Md);
    Ds = rdt_sparse(c, n, Dd);
    assert_int_equal(pz_mat_new(c, n, 2, &Bu), PZ_OK);   /* forces on 5, 31 */
    PZ_AT(Bu, 4, 0) = 1.0;
    PZ_AT(Bu, 30, 1) = 1.0;
    assert_int_equal(pz_mat_new(c, 3, n, &Cy), PZ_OK);   /* displacements */
    PZ_AT(Cy, 0, 9) = 1.0;
    PZ_AT(Cy, 1, 25) = 1.0;
    PZ_AT(Cy, 2, 39) = 1.0;

    /* the model keeps the modes below the band edge between modes 12 and
     * 13 (as the truth model keeps those below truth_fmax); the response is
     * compared up to fmax between modes 8 and 9, as the design band */
    fmax = sqrt(0.5 * (w[7] + w[8])) / RDT_2PI;
    rd_modes_opts_init(&mo);
    mo.select = RD_SELECT_BAND;
    mo.fmax_hz = sqrt(0.5 * (w[11] + w[12])) / RDT_2PI;
    assert_int_equal(rd_modes_compute(c, K, M, &mo, &md), PZ_OK);
    assert_int_equal(md->r, 12);
    rd_ss_opts_init(&o);
    o.damping = RD_DAMP_MATRIX;
    o.Dd = Ds;
    o.static_correction = 1;
    assert_int_equal(rd_ss_build(c, K, M, md, Bu, NULL, Cy, NULL, &o, &ss), PZ_OK);
    err_sc = frf_error(n, Kd, Md, Dd, Bu, Cy, ss, fmax);
    rd_ss_free(c, &ss);
    o.static_correction = 0;
    assert_int_equal(rd_ss_build(c, K, M, md, Bu, NULL, Cy, NULL, &o, &ss), PZ_OK);
    err_plain = frf_error(n, Kd, Md, Dd, Bu, Cy, ss, fmax);
    rd_ss_free(c, &ss);
    print_message("FRF error below fmax: %.3g%% with, %.3g%% without static"
                  " correction\n", 100 * err_sc, 100 * err_plain);
    assert_true(err_sc <= 0.01);
    assert_true(err_sc < err_plain);

    rd_modes_free(c, &md);
    rdt_sparse_free(c, &K);
    rdt_sparse_free(c, &M);
    rdt_sparse_free(c, &Ds);
    pz_mat_free(c, &Bu);
    pz_mat_free(c, &Cy);
    free(Kd); free(Md); free(Dd); free(w);
}

/* Every allocation of rd_ss_build with the static correction (and its
 * CHOLMOD factorization) fails once in turn: an error, no leak. */
typedef struct alloc_ss {
    pz_sparse *K, *M;
    rd_modes *md;
    pz_mat *Bu, *Ew, *Cy;
} alloc_ss;

static int alloc_ss_run(pz_ctx *c, void *data)
{
    alloc_ss *a = data;
    rd_ss_opts o;
    rd_ss *ss = NULL;
    int st;
    rd_ss_opts_init(&o);
    o.static_correction = 1;
    st = rd_ss_build(c, a->K, a->M, a->md, a->Bu, a->Ew, a->Cy, NULL, &o, &ss);
    rd_ss_free(c, &ss);
    return st;
}

static void test_alloc_failures(void **state)
{
    pz_ctx *c = *state;
    const double K2[] = {200, -100, -100, 200}, M2[] = {2, 0, 0, 2};
    const double lam[] = {50, 150}, phi[] = {0.5, 0.5, 0.5, -0.5};
    const double bu[] = {1, 0}, ew[] = {0, 1}, cy[] = {0, 1};
    alloc_ss a;
    a.K = rdt_sparse(c, 2, K2);
    a.M = rdt_sparse(c, 2, M2);
    a.md = modes_by_hand(c, 2, 1, lam, phi, -1.0);
    a.Bu = mat(c, 2, 1, bu);
    a.Ew = mat(c, 2, 1, ew);
    a.Cy = mat(c, 1, 2, cy);
    assert_true(pz_test_alloc_loop(alloc_ss_run, &a) > 10);
    pz_suitesparse_install(c);
    rd_modes_free(c, &a.md);
    rdt_sparse_free(c, &a.K);
    rdt_sparse_free(c, &a.M);
    pz_mat_free(c, &a.Bu);
    pz_mat_free(c, &a.Ew);
    pz_mat_free(c, &a.Cy);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_two_dof_by_hand,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_bad_inputs,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_frf_static_correction,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_alloc_failures,
                                        pz_test_ctx_setup, pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
