/* test_truth.c: the controller against the truth model (design/truth.h)
 * and the design options against spillover (docs/design.md, "Spillover"),
 * on the synthetic model of tests/data/synthetic (3 design modes; truth: 20
 * modes to 192.8 Hz with a static correction in D).
 *
 * Oracles: (1) with the design model as the "truth" (D = 0) the loop is the
 * analysis's plant + controller loop plus nu poles at 0 (the held input),
 * so the radii agree; (2) scipy's radii of the same loops
 * (bench/design/spillover_oracle.py, scipy 1.17.1):
 *     A2R/S2L, Rv 1e-6:                      0.9986613153 at 23.48 Hz
 *     A2R/S2L, Rv 1e-8:                      1.0014403578 at 49.38 Hz
 *     A2R/S2L, Rv 1e-8, first 5 truth modes: 0.9986671221
 *     A2R/S2L, Rv 1e-8, first 8 truth modes: 0.9986702371
 * (scipy's and our gains agree to ~1e-8 on these well-conditioned designs,
 * test_design.c, so the radii agree to ~1e-8).  Option (a), more modes in
 * the design model (n = 10, 16 > 6), and option (b), a larger Rv, each turn
 * the unstable Rv = 1e-8 loop into a stable one.
 */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "design/analysis.h"
#include "design/design.h"
#include "design/truth.h"
#include "dsn_testutil.h"

typedef struct model4 {
    pz_mat *A, *B, *E, *C, *D;
} model4;

static void m4_free(pz_ctx *c, model4 *m)
{
    pz_mat_free(c, &m->A); pz_mat_free(c, &m->B); pz_mat_free(c, &m->E);
    pz_mat_free(c, &m->C); pz_mat_free(c, &m->D);
}

static void load_truth(pz_ctx *c, model4 *t)
{
    t->A = dt_load(c, "synthetic/reduce/truth/A.mtx");
    t->B = dt_load(c, "synthetic/reduce/truth/B.mtx");
    t->E = dt_load(c, "synthetic/reduce/truth/E.mtx");
    t->C = dt_load(c, "synthetic/reduce/truth/C.mtx");
    t->D = dt_load(c, "synthetic/reduce/truth/D.mtx");
}

/* the first k modes of the modal truth model (x = [z; dz/dt]), no D */
static void first_modes(pz_ctx *c, const model4 *t, int k, model4 *m)
{
    int N = t->A->n / 2, i, j, nb = t->B->n, ne = t->E->n, nc = t->C->m;
    memset(m, 0, sizeof(*m));
    assert_int_equal(pz_mat_new(c, 2 * k, 2 * k, &m->A), PZ_OK);
    assert_int_equal(pz_mat_new(c, 2 * k, nb, &m->B), PZ_OK);
    assert_int_equal(pz_mat_new(c, 2 * k, ne, &m->E), PZ_OK);
    assert_int_equal(pz_mat_new(c, nc, 2 * k, &m->C), PZ_OK);
    for (i = 0; i < 2 * k; i++) {
        int ii = i < k ? i : N + i - k;
        for (j = 0; j < 2 * k; j++) {
            int jj = j < k ? j : N + j - k;
            PZ_AT(m->A, i, j) = PZ_AT(t->A, ii, jj);
        }
        for (j = 0; j < nb; j++) PZ_AT(m->B, i, j) = PZ_AT(t->B, ii, j);
        for (j = 0; j < ne; j++) PZ_AT(m->E, i, j) = PZ_AT(t->E, ii, j);
        for (j = 0; j < nc; j++) PZ_AT(m->C, j, i) = PZ_AT(t->C, j, ii);
    }
}

static const char *const act[1] = {"u5"};    /* A2R */
static const char *const sen[1] = {"y2"};    /* S2L */
static const double tones[3] = {9.573, 23.333, 31.439};

static int run(pz_ctx *c, const model4 *m, double Rv, const double *f,
               int nf, dsn_design **d)
{
    dsn_model dm;
    dsn_options o;
    memset(&dm, 0, sizeof(dm));
    dm.A = m->A; dm.B = m->B; dm.E = m->E; dm.C = m->C;
    dm.nu = m->B->n;
    dm.ny = m->C->m;
    dm.where = "test";
    dsn_options_init(&o);
    o.actuators = act; o.nact = 1;
    o.sensors = sen; o.nsens = 1;
    o.freq_hz = f; o.ntones = nf;
    o.Rv.s = Rv;
    return dsn_design_run(c, &dm, &o, d);
}

static double truth_radius(pz_ctx *c, const model4 *t, const dsn_design *d,
                           dsn_truth_result *r)
{
    assert_int_equal(dsn_truth_loop(c, t->A, t->B, t->C, t->D, d->iu, d->nu,
                                    d->iy, d->ny, d->T, d->ctrl, r), PZ_OK);
    return r->rho;
}

/* oracle (1): the design model itself as the truth */
static void test_truth_nominal(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    model4 red;
    dsn_design *d = NULL;
    dsn_truth_result r;
    memset(&red, 0, sizeof(red));
    red.A = dt_load(c, "synthetic/reduce/A.mtx");
    red.B = dt_load(c, "synthetic/reduce/B.mtx");
    red.E = dt_load(c, "synthetic/reduce/E.mtx");
    red.C = dt_load(c, "synthetic/reduce/C.mtx");
    assert_int_equal(run(c, &red, 1e-6, tones, 3, &d), PZ_OK);
    truth_radius(c, &red, d, &r);
    assert_close(r.rho, d->an->rho_closed, 1e-12, 0);
    assert_int_equal(r.unstable, 0);
    assert_int_equal(r.ncl, 6 + 1 + 12);
    dsn_design_free(c, &d);
    m4_free(c, &red);
}

/* oracle (2): the synthetic truth, stable at the paper's Rv, unstable at
 * Rv = 1e-8; option (b), option (a) */
static void test_truth_options(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    model4 red, tru, m5, m8;
    dsn_design *d = NULL;
    dsn_truth_result r;
    memset(&red, 0, sizeof(red));
    load_truth(c, &tru);
    first_modes(c, &tru, 3, &red);
    /* the 3-mode design model is the truth's first 3 modes */
    {
        pz_mat *A3 = dt_load(c, "synthetic/reduce/A.mtx");
        assert_true(dt_reldiff(red.A, A3) < 1e-15);
        pz_mat_free(c, &A3);
    }
    /* Rv = 1e-8: spillover at 49.38 Hz */
    assert_int_equal(run(c, &red, 1e-8, tones, 3, &d), PZ_OK);
    assert_close(truth_radius(c, &tru, d, &r), 1.0014403578, 1e-7, 0);
    assert_close(r.freq_hz, 49.383330, 1e-5, 0);
    assert_true(r.unstable >= 1);
    assert_true(r.im > 0.0);
    dsn_design_free(c, &d);
    /* option (b): the paper's Rv = 1e-6, a lower estimator bandwidth */
    assert_int_equal(run(c, &red, 1e-6, tones, 3, &d), PZ_OK);
    assert_close(truth_radius(c, &tru, d, &r), 0.9986613153, 1e-7, 0);
    assert_int_equal(r.unstable, 0);
    dsn_design_free(c, &d);
    /* option (a): 5 and 8 modes in the design model (n = 10, 16) */
    first_modes(c, &tru, 5, &m5);
    assert_int_equal(run(c, &m5, 1e-8, tones, 3, &d), PZ_OK);
    assert_int_equal(d->n, 10);
    assert_close(truth_radius(c, &tru, d, &r), 0.9986671221, 1e-7, 0);
    assert_int_equal(r.unstable, 0);
    assert_true(d->an->max_ratio < 1e-6);
    dsn_design_free(c, &d);
    first_modes(c, &tru, 8, &m8);
    assert_int_equal(run(c, &m8, 1e-8, tones, 3, &d), PZ_OK);
    assert_int_equal(d->n, 16);
    assert_close(truth_radius(c, &tru, d, &r), 0.9986702371, 1e-7, 0);
    dsn_design_free(c, &d);
    /* tones that are not at modes (15 and 27 Hz) on the 10-state model:
     * the design, its tone rejection and a stable truth loop */
    {
        static const double off[2] = {15.0, 27.0};
        int st = run(c, &m5, 1e-8, off, 2, &d);
        assert_true(st == PZ_OK || st == PZ_WARNING);   /* digits warning */
        pz_ctx_clear(c);
        assert_true(d->an->max_ratio < 1e-6);
        assert_true(truth_radius(c, &tru, d, &r) < 1.0);
        dsn_design_free(c, &d);
    }
    m4_free(c, &red); m4_free(c, &tru); m4_free(c, &m5); m4_free(c, &m8);
}

static void test_truth_bad(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    model4 red, tru;
    dsn_design *d = NULL;
    dsn_truth_result r;
    int iu = 9;
    memset(&red, 0, sizeof(red));
    load_truth(c, &tru);
    first_modes(c, &tru, 3, &red);
    assert_int_equal(run(c, &red, 1e-6, tones, 3, &d), PZ_OK);
    /* truth with the wrong number of rows in C */
    assert_status_msg(c, dsn_truth_loop(c, tru.A, tru.B, red.C, tru.D,
                                        d->iu, 1, d->iy, 1, d->T, d->ctrl,
                                        &r),
                      PZ_ERR_INPUT, "reduce/truth|sizes do not match");
    pz_ctx_clear(c);
    assert_status_msg(c, dsn_truth_loop(c, tru.A, tru.B, tru.C, tru.D, &iu,
                                        1, d->iy, 1, d->T, d->ctrl, &r),
                      PZ_ERR_INPUT, "reduce/truth|u10");
    pz_ctx_clear(c);
    dsn_design_free(c, &d);
    m4_free(c, &red); m4_free(c, &tru);
}

typedef struct alloc_data {
    const model4 *tru;
    const dsn_design *d;
} alloc_data;

static int truth_alloc(pz_ctx *c, void *data)
{
    const alloc_data *a = (const alloc_data *)data;
    dsn_truth_result r;
    return dsn_truth_loop(c, a->tru->A, a->tru->B, a->tru->C, a->tru->D,
                          a->d->iu, a->d->nu, a->d->iy, a->d->ny, a->d->T,
                          a->d->ctrl, &r);
}

/* every allocation of dsn_truth_loop failing in turn: an error, no leak */
static void test_truth_alloc(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    model4 red, tru;
    dsn_design *d = NULL;
    alloc_data a;
    long n;
    load_truth(c, &tru);
    first_modes(c, &tru, 3, &red);
    assert_int_equal(run(c, &red, 1e-6, tones, 3, &d), PZ_OK);
    a.tru = &tru;
    a.d = d;
    n = pz_test_alloc_loop(truth_alloc, &a);
    assert_true(n > 5);
    dsn_design_free(c, &d);
    m4_free(c, &red); m4_free(c, &tru);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_truth_nominal, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_truth_options, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_truth_bad, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_truth_alloc, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
