/* test_expm.c: matrix exponential and zero-order hold (2.2) against the
 * closed-form solution of a damped modal block
 *   A = [0 1; -w^2 -2 z w],  e^{At} = e^{-z w t} [c + a s, s/wd; -w^2 s/wd,
 *   c - a s],  c = cos(wd t), s = sin(wd t)/1, a = z w / wd, wd = w sqrt(1-z^2)
 * (any vibration text, e.g. Meirovitch, Fundamentals of Vibrations, 2001,
 * sec. 2.3), and Gamma = A^-1 (Phi - I) b for b = [0; 1], i.e.
 * Gamma = [(1 - Phi11)/w^2; Phi12]; and diagonal / nilpotent matrices whose
 * exponentials are exact. */
#include "pz_test.h"

#include <math.h>

#include "core/dense.h"
#include "design/expm.h"

#define PI 3.14159265358979323846

static void modal_closed_form(double w, double z, double t, double P[4])
{
    double wd = w * sqrt(1.0 - z * z), e = exp(-z * w * t);
    double cs = cos(wd * t), sn = sin(wd * t), a = z * w / wd;
    P[0] = e * (cs + a * sn);          /* (0,0) */
    P[1] = -e * w * w * sn / wd;       /* (1,0) */
    P[2] = e * sn / wd;                /* (0,1) */
    P[3] = e * (cs - a * sn);          /* (1,1) */
}

static void check_modal(pz_ctx *c, double f, double z, double t, double rtol)
{
    pz_mat *A = NULL, *E = NULL;
    double w = 2.0 * PI * f, P[4];
    int deg = 0, sq = 0, k;
    assert_int_equal(pz_mat_new(c, 2, 2, &A), PZ_OK);
    PZ_AT(A, 0, 1) = t;
    PZ_AT(A, 1, 0) = -w * w * t;
    PZ_AT(A, 1, 1) = -2.0 * z * w * t;
    assert_int_equal(dsn_expm(c, A, &E, &deg, &sq), PZ_OK);
    modal_closed_form(w, z, t, P);
    for (k = 0; k < 4; k++) {
        double scale = fabs(P[k]) + (k == 1 ? w * w * fabs(P[2]) : 0.0)
                       + (k == 2 ? fabs(P[1]) / (w * w) : 0.0);
        assert_close(E->x[k], P[k], 0, rtol * scale + 1e-300);
    }
    pz_mat_free(c, &A);
    pz_mat_free(c, &E);
}

static void test_expm_modal(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    /* the synthetic model's modes at 1 kHz and 100 kHz (small norms: low
     * degrees), and long horizons that need degree 13 with squaring */
    check_modal(c, 9.573, 0.01, 1e-3, 1e-14);
    check_modal(c, 31.439, 0.01, 1e-5, 1e-14);
    check_modal(c, 200.0, 0.05, 1e-3, 1e-13);
    check_modal(c, 9.573, 0.01, 0.5, 1e-12);
    check_modal(c, 50.0, 0.2, 2.0, 1e-11);
}

static void test_expm_degrees(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    /* diagonal: exact e^{d_i}; the norm decides the degree and squarings */
    static const double norms[] = {1e-3, 0.2, 0.9, 2.0, 5.0, 60.0, -30.0};
    static const int want[] = {3, 5, 7, 9, 13, 13, 13};
    int k;
    for (k = 0; k < 7; k++) {
        pz_mat *A = NULL, *E = NULL;
        int deg = 0, sq = -1;
        assert_int_equal(pz_mat_new(c, 3, 3, &A), PZ_OK);
        PZ_AT(A, 0, 0) = norms[k];
        PZ_AT(A, 1, 1) = -0.5 * norms[k];
        PZ_AT(A, 2, 2) = 0.25 * norms[k];
        assert_int_equal(dsn_expm(c, A, &E, &deg, &sq), PZ_OK);
        assert_int_equal(deg, want[k]);
        assert_close(PZ_AT(E, 0, 0), exp(norms[k]), 1e-13, 0);
        assert_close(PZ_AT(E, 1, 1), exp(-0.5 * norms[k]), 1e-13, 0);
        assert_close(PZ_AT(E, 2, 2), exp(0.25 * norms[k]), 1e-13, 0);
        assert_close(PZ_AT(E, 0, 1), 0.0, 0, 1e-300);
        pz_mat_free(c, &A);
        pz_mat_free(c, &E);
    }
    {
        /* nilpotent Jordan block N (4x4): e^{aN} = I + aN + a^2N^2/2 + a^3N^3/6 */
        pz_mat *A = NULL, *E = NULL;
        double a = 3.0;
        int i;
        assert_int_equal(pz_mat_new(c, 4, 4, &A), PZ_OK);
        for (i = 0; i < 3; i++) PZ_AT(A, i, i + 1) = a;
        assert_int_equal(dsn_expm(c, A, &E, NULL, NULL), PZ_OK);
        assert_close(PZ_AT(E, 0, 1), a, 1e-14, 0);
        assert_close(PZ_AT(E, 0, 2), a * a / 2.0, 1e-14, 0);
        assert_close(PZ_AT(E, 0, 3), a * a * a / 6.0, 1e-14, 0);
        assert_close(PZ_AT(E, 3, 3), 1.0, 1e-15, 0);
        assert_close(PZ_AT(E, 3, 0), 0.0, 0, 1e-15);
        pz_mat_free(c, &A);
        pz_mat_free(c, &E);
    }
}

static void test_zoh_modal(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const double fs[] = {9.573, 23.333, 31.439};
    static const double Ts[] = {1e-3, 1e-4, 1e-5};
    int kf, kt;
    for (kf = 0; kf < 3; kf++)
        for (kt = 0; kt < 3; kt++) {
            pz_mat *A = NULL, *B = NULL, *E = NULL, *Phi = NULL, *G = NULL,
                   *Ep = NULL;
            double w = 2.0 * PI * fs[kf], z = 0.01, T = Ts[kt], P[4];
            double g0, g1;
            assert_int_equal(pz_mat_new(c, 2, 2, &A), PZ_OK);
            assert_int_equal(pz_mat_new(c, 2, 1, &B), PZ_OK);
            assert_int_equal(pz_mat_new(c, 2, 1, &E), PZ_OK);
            PZ_AT(A, 0, 1) = 1.0;
            PZ_AT(A, 1, 0) = -w * w;
            PZ_AT(A, 1, 1) = -2.0 * z * w;
            PZ_AT(B, 1, 0) = 1.0;
            PZ_AT(E, 1, 0) = -2.5;
            assert_int_equal(dsn_zoh(c, A, B, E, T, &Phi, &G, &Ep), PZ_OK);
            modal_closed_form(w, z, T, P);
            assert_close(PZ_AT(Phi, 0, 0), P[0], 1e-14, 0);
            assert_close(PZ_AT(Phi, 1, 1), P[3], 1e-14, 0);
            assert_close(PZ_AT(Phi, 0, 1), P[2], 1e-13, 0);
            assert_close(PZ_AT(Phi, 1, 0), P[1], 1e-13, 0);
            /* Gamma_1 = (1 - Phi11)/w^2 = int_0^T Phi12(t) dt: evaluate the
             * integral in closed form without cancellation:
             * 1 - e^{-a t}(cos + (a/wd) sin) = ... use the series-free form
             * via the exact expression below. */
            {
                /* int_0^T e^{-a t} sin(wd t)/wd dt by composite 5-point
                 * Gauss-Legendre (20 panels): exact to rounding for this
                 * smooth integrand, free of the cancellation in
                 * (1 - Phi11)/w^2 */
                static const double gx[5] = {
                    0.0, 0.5384693101056831, -0.5384693101056831,
                    0.9061798459386640, -0.9061798459386640};
                static const double gw[5] = {
                    0.5688888888888889, 0.4786286704993665,
                    0.4786286704993665, 0.2369268850561891,
                    0.2369268850561891};
                double wd = w * sqrt(1.0 - z * z), a = z * w, h = T / 20.0;
                int p, q;
                g0 = 0.0;
                for (p = 0; p < 20; p++)
                    for (q = 0; q < 5; q++) {
                        double tt = h * (p + 0.5 + 0.5 * gx[q]);
                        g0 += 0.5 * h * gw[q] * exp(-a * tt) * sin(wd * tt)
                              / wd;
                    }
                g1 = P[2];
            }
            assert_close(PZ_AT(G, 0, 0), g0, 1e-13, 0);
            assert_close(PZ_AT(G, 1, 0), g1, 1e-13, 0);
            /* E = -2.5 B: same columns up to rounding relative to ||Gamma|| */
            assert_close(PZ_AT(Ep, 0, 0), -2.5 * PZ_AT(G, 0, 0), 0,
                         1e-14 * fabs(PZ_AT(G, 1, 0)));
            assert_close(PZ_AT(Ep, 1, 0), -2.5 * PZ_AT(G, 1, 0), 1e-14, 0);
            pz_mat_free(c, &A); pz_mat_free(c, &B); pz_mat_free(c, &E);
            pz_mat_free(c, &Phi); pz_mat_free(c, &G); pz_mat_free(c, &Ep);
        }
}

static void test_zoh_bad_T(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_mat *A = NULL, *B = NULL, *Phi = NULL, *G = NULL;
    assert_int_equal(pz_mat_new(c, 2, 2, &A), PZ_OK);
    assert_int_equal(pz_mat_new(c, 2, 1, &B), PZ_OK);
    assert_status_msg(c, dsn_zoh(c, A, B, NULL, 0.0, &Phi, &G, NULL),
                      PZ_ERR_INPUT, "design.T|> 0");
    pz_ctx_clear(c);
    assert_status_msg(c, dsn_zoh(c, A, B, NULL, -1e-3, &Phi, &G, NULL),
                      PZ_ERR_INPUT, "design.T");
    pz_ctx_clear(c);
    assert_null(Phi);
    PZ_AT(A, 0, 0) = NAN;
    assert_status_msg(c, dsn_zoh(c, A, B, NULL, 1e-3, &Phi, &G, NULL),
                      PZ_ERR_INPUT, "non-finite");
    pz_ctx_clear(c);
    pz_mat_free(c, &A);
    pz_mat_free(c, &B);
}

static int zoh_alloc(pz_ctx *c, void *data)
{
    pz_mat *A = NULL, *B = NULL, *Phi = NULL, *G = NULL;
    int st;
    (void)data;
    st = pz_mat_new(c, 2, 2, &A);
    if (st == PZ_OK) st = pz_mat_new(c, 2, 1, &B);
    if (st == PZ_OK) {
        PZ_AT(A, 0, 1) = 1.0;
        PZ_AT(A, 1, 0) = -1e4;
        PZ_AT(B, 1, 0) = 1.0;
        st = dsn_zoh(c, A, B, NULL, 0.1, &Phi, &G, NULL);
    }
    pz_mat_free(c, &A); pz_mat_free(c, &B);
    pz_mat_free(c, &Phi); pz_mat_free(c, &G);
    return st;
}

static void test_zoh_alloc_failures(void **state)
{
    (void)state;
    assert_true(pz_test_alloc_loop(zoh_alloc, NULL) > 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_expm_modal, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_expm_degrees, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_zoh_modal, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_zoh_bad_T, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test(test_zoh_alloc_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
