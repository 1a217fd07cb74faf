/* test_design.c: the whole design (dsn_design_run) on the synthetic model
 * of tests/data/synthetic (the funnel model does not exist yet; these
 * tests run there and should be repeated on the funnel when it lands):
 *  - the rotation-block design A2R/S2L, T = 1 ms, Q = I(12), R = 10 against
 *    the independent scipy design in tests/data/synthetic/design/ (README
 *    there: scipy solve_discrete_are, gains agree with SDA to 1.5e-9), to
 *    1e-8 relative;
 *  - the companion design (2.4) against oracle/companion by LQ cost;
 *  - the internal model works: disturbance -> sensor at each tone below
 *    1e-6 of the open loop, nominal and with the plant's frequencies off by
 *    +-2 %; MIMO replication (2.5) and a repeated tone;
 *  - bad inputs, each with its status and message words;
 *  - sample rates 1 to 100 kHz.
 */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/dense.h"
#include "design/design.h"
#include "design/expm.h"
#include "design/lqg.h"
#include "design/truth.h"
#include "dsn_testutil.h"

static const char *const in_names[6] = {"A1L", "A2L", "A3L",
                                        "A1R", "A2R", "A3R"};
static const char *const out_names[6] = {"S1L", "S2L", "S3L",
                                         "S1R", "S2R", "S3R"};
static const double tones3[3] = {9.573, 23.333, 31.439};

typedef struct synth {
    pz_mat *A, *B, *E, *C, *D, *F;
    dsn_model m;
} synth;

static void synth_load(pz_ctx *c, synth *s)
{
    s->A = dt_load(c, "synthetic/reduce/A.mtx");
    s->B = dt_load(c, "synthetic/reduce/B.mtx");
    s->E = dt_load(c, "synthetic/reduce/E.mtx");
    s->C = dt_load(c, "synthetic/reduce/C.mtx");
    s->D = dt_load(c, "synthetic/reduce/D.mtx");
    s->F = dt_load(c, "synthetic/reduce/F.mtx");
    memset(&s->m, 0, sizeof(s->m));
    s->m.A = s->A; s->m.B = s->B; s->m.E = s->E; s->m.C = s->C;
    s->m.D = s->D; s->m.F = s->F;
    s->m.nu = 6; s->m.ny = 6;
    s->m.input_names = in_names;
    s->m.output_names = out_names;
    s->m.where = "tests/data/synthetic/reduce";
}

static void synth_free(pz_ctx *c, synth *s)
{
    pz_mat_free(c, &s->A); pz_mat_free(c, &s->B); pz_mat_free(c, &s->E);
    pz_mat_free(c, &s->C); pz_mat_free(c, &s->D); pz_mat_free(c, &s->F);
}

static const char *const act_a2r[1] = {"A2R"};
static const char *const sen_s2l[1] = {"S2L"};

static void opts_paper(dsn_options *o)
{
    dsn_options_init(o);
    o->actuators = act_a2r;
    o->nact = 1;
    o->sensors = sen_s2l;
    o->nsens = 1;
    o->freq_hz = tones3;
    o->ntones = 3;
}

static void expect_close_mat(pz_ctx *c, const pz_mat *X, const char *rel,
                             double tol)
{
    pz_mat *R = dt_load(c, rel);
    double d = dt_reldiff(X, R);
    if (!(d <= tol)) print_error("%s: relative difference %.3g > %.3g\n",
                                 rel, d, tol);
    assert_true(d <= tol);
    pz_mat_free(c, &R);
}

static void test_rotation_vs_scipy(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    synth s;
    dsn_options o;
    dsn_design *d = NULL;
    int st, i;
    synth_load(c, &s);
    opts_paper(&o);
    st = dsn_design_run(c, &s.m, &o, &d);
    if (st != PZ_OK) print_error("%d: %s\n%s\n", st, c->msg, c->warnings);
    assert_int_equal(st, PZ_OK);
    /* ZOH and internal model: essentially exact */
    expect_close_mat(c, d->Phi, "synthetic/design/Phi.mtx", 1e-14);
    expect_close_mat(c, d->Gamma, "synthetic/design/Gamma.mtx", 1e-13);
    expect_close_mat(c, d->Eps, "synthetic/design/Eps.mtx", 1e-13);
    expect_close_mat(c, d->im->Phi_a, "synthetic/design/Phi_a.mtx", 1e-15);
    expect_close_mat(c, d->im->Gamma_a, "synthetic/design/Gamma_a.mtx", 0);
    expect_close_mat(c, d->Phi_d, "synthetic/design/Phi_d.mtx", 1e-14);
    expect_close_mat(c, d->Gamma_d, "synthetic/design/Gamma_d.mtx", 1e-13);
    /* Riccati solutions and gains: 1e-8 relative (issue 5) */
    expect_close_mat(c, d->P, "synthetic/design/P.mtx", 1e-8);
    expect_close_mat(c, d->L, "synthetic/design/L.mtx", 1e-8);
    expect_close_mat(c, d->M, "synthetic/design/M.mtx", 1e-8);
    expect_close_mat(c, d->Lest, "synthetic/design/Lest.mtx", 1e-8);
    expect_close_mat(c, d->ctrl->Ac, "synthetic/design/Ac.mtx", 1e-8);
    expect_close_mat(c, d->ctrl->Bc, "synthetic/design/Bc.mtx", 1e-8);
    expect_close_mat(c, d->ctrl->Cc, "synthetic/design/Cc.mtx", 1e-8);
    expect_close_mat(c, d->ctrl->Dc, "synthetic/design/Dc.mtx", 1e-8);
    expect_close_mat(c, d->ctrl->Bcu, "synthetic/design/Bcu.mtx", 1e-13);
    /* checks of the solves (oracle analysis.yaml: residuals 3.7e-12 and
     * 4.5e-12 for scipy; radius 0.998655787022525) */
    print_message("LQ: residual %.3g (qz %.3g sda %.3g) cond %.3g cond(P) "
                  "%.3g digits %.1f rho %.15g; KF residual %.3g rho_cl "
                  "%.15g sep %.3g\n", d->lq.residual, d->lq.qz_residual,
                  d->lq.sda_residual, d->lq.cond, d->lq.cond_P,
                  d->lq.digits, d->lq.spectral_radius, d->kf.residual,
                  d->an->rho_closed, d->an->separation_error);
    assert_true(d->lq.residual <= 1e-11);
    assert_true(d->kf.residual <= 1e-11);
    assert_close(d->lq.spectral_radius, 0.9986557870225253, 1e-9, 0);
    assert_close(d->an->rho_estimator, 0.9952034348832768, 1e-9, 0);
    assert_true(d->an->rho_closed < 1.0);
    assert_true(d->an->separation_error < 1e-9);
    /* internal model exactly on the tones */
    assert_true(d->im->radius_err < 1e-15);
    assert_true(d->im->freq_err_hz < 1e-12);
    /* tone rejection, nominal loop */
    assert_int_equal(d->an->natt, 3);
    for (i = 0; i < 3; i++) assert_true(d->an->att[i].ratio < 1e-6);
    /* margins exist and are sane */
    assert_true(d->an->margin[0].disk_alpha > 0.0
                && d->an->margin[0].disk_alpha < 2.0);
    dsn_design_free(c, &d);
    synth_free(c, &s);
}

/* The paper's two designs (section 3; issue 5): additional dynamics at f1,
 * order 8, Q = I(8), R = 10, and at f1, f2, f3, order 12, Q = I(12),
 * R = 10, each in the companion and the rotation form, on the synthetic
 * model (3 modes, like the paper's design model).  All stabilizing, the
 * residuals and condition estimates reported; the order-8 designs against
 * scipy (tests/data/design/make_oracle.py: residuals 8.9e-13 rotation and
 * 2.2e-12 companion) to 1e-8. */
static void test_paper_designs(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const double f1[1] = {9.573};
    synth s;
    int k;
    synth_load(c, &s);
    for (k = 0; k < 4; k++) {
        dsn_options o;
        dsn_design *d = NULL;
        int st;
        opts_paper(&o);
        o.form = (k % 2) ? DSN_IM_COMPANION : DSN_IM_ROTATION;
        if (k < 2) { o.freq_hz = f1; o.ntones = 1; }
        pz_ctx_clear(c);
        st = dsn_design_run(c, &s.m, &o, &d);
        if (st < 0) print_error("%s\n", c->msg);
        assert_true(st >= 0);
        print_message("order %d %s: LQ residual %.3g, cond %.3g, cond(P) "
                      "%.3g, digits %.1f, rho %.12f; Kalman residual %.3g; "
                      "closed loop %.12f; worst tone ratio %.3g%s\n",
                      d->Phi_d->n, k % 2 ? "companion" : "rotation",
                      d->lq.residual, d->lq.cond, d->lq.cond_P, d->lq.digits,
                      d->lq.spectral_radius, d->kf.residual,
                      d->an->rho_closed, d->an->max_ratio,
                      st == PZ_WARNING ? " (warning)" : "");
        assert_int_equal(d->Phi_d->n, k < 2 ? 8 : 12);
        assert_true(d->lq.spectral_radius < 1.0);
        assert_true(d->an->rho_closed < 1.0);
        assert_true(d->an->max_ratio < 1e-6);
        if (k < 2) {
            const char *dir = k ? "design/order8_companion"
                                : "design/order8_rotation";
            char p[128];
            snprintf(p, sizeof(p), "%s/Phi_d.mtx", dir);
            expect_close_mat(c, d->Phi_d, p, 1e-13);
            snprintf(p, sizeof(p), "%s/P.mtx", dir);
            expect_close_mat(c, d->P, p, 1e-8);
            snprintf(p, sizeof(p), "%s/L.mtx", dir);
            expect_close_mat(c, d->L, p, 1e-8);
        }
        dsn_design_free(c, &d);
    }
    pz_ctx_clear(c);
    synth_free(c, &s);
}

static void test_margins(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    synth s;
    dsn_options o;
    dsn_design *d = NULL;
    const dsn_margin *m;
    synth_load(c, &s);
    opts_paper(&o);
    assert_int_equal(dsn_design_run(c, &s.m, &o, &d), PZ_OK);
    m = &d->an->margin[0];
    print_message("margins: disk %.12g at %.9g Hz, pm %.9g deg at %.9g Hz, "
                  "gm up %.9g dB at %.9g Hz, down %.9g dB, mimo %.9g\n",
                  m->disk_alpha, m->f_disk, m->pm_deg, m->f_pm, m->gm_up_db,
                  m->f_gm_up, m->gm_low_db, d->an->mimo_disk_alpha);
    /* independent values: tests/data/design/margins.py (numpy on the scipy
     * design of tests/data/synthetic/design, 2e5-point grid refined):
     * disk_alpha 1.16270007388 at 10.1416781 Hz, phase margin 61.6288254
     * deg at 10.2859982 Hz, gain margin up 20.3514074 dB at 18.3258314 Hz,
     * no downward gain margin */
    assert_close(m->disk_alpha, 1.16270007388, 1e-6, 0);
    assert_close(m->f_disk, 10.1416781, 1e-5, 0);
    assert_close(m->pm_deg, 61.6288254, 0, 1e-5);
    assert_close(m->f_pm, 10.2859982, 1e-7, 0);
    assert_close(m->gm_up_db, 20.3514074, 0, 1e-5);
    assert_close(m->f_gm_up, 18.3258314, 1e-7, 0);
    assert_true(isinf(m->gm_low_db));
    /* SISO: the full-block disk margin is the loop-at-a-time one */
    assert_close(d->an->mimo_disk_alpha, m->disk_alpha, 1e-6, 0);
    dsn_design_free(c, &d);
    synth_free(c, &s);
}

static void test_companion_vs_scipy(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    synth s;
    dsn_options o;
    dsn_design *d = NULL;
    pz_mat *Lref = NULL;
    double J, Jref;
    int st;
    synth_load(c, &s);
    opts_paper(&o);
    o.form = DSN_IM_COMPANION;
    st = dsn_design_run(c, &s.m, &o, &d);
    if (st < 0) print_error("%d: %s\n", st, c->msg);
    /* ill-conditioned (cond(P) ~ 1e18): a result with a warning */
    assert_int_equal(st, PZ_WARNING);
    assert_non_null(strstr(c->warnings, "significant digits"));
    expect_close_mat(c, d->im->Phi_a, "synthetic/oracle/companion/Phi_a.mtx",
                     1e-14);
    expect_close_mat(c, d->Phi_d, "synthetic/oracle/companion/Phi_d.mtx",
                     1e-13);
    assert_true(d->lq.spectral_radius < 1.0);
    assert_true(d->an->rho_closed < 1.0);
    /* cost of our gain on our design model vs scipy's gain on it */
    Lref = dt_load(c, "synthetic/oracle/companion/L.mtx");
    assert_int_equal(dsn_lq_cost(c, d->Phi_d, d->Gamma_d, d->Q, d->R, d->L,
                                 &J), PZ_OK);
    assert_int_equal(dsn_lq_cost(c, d->Phi_d, d->Gamma_d, d->Q, d->R, Lref,
                                 &Jref), PZ_OK);
    print_message("companion: cost %.12g vs scipy %.12g, digits %.1f, "
                  "residual %.3g, max ratio %.3g\n", J, Jref, d->lq.digits,
                  d->lq.residual, d->an->max_ratio);
    assert_true(J <= Jref * (1.0 + 1e-6));
    pz_mat_free(c, &Lref);
    dsn_design_free(c, &d);
    synth_free(c, &s);
}

/* plant with all modal frequencies scaled by s: A = [0 I; -s^2 W, -s D] */
static void perturbed_A(pz_ctx *c, const pz_mat *A, double s, pz_mat **Ap)
{
    int r = A->n / 2, i, j;
    assert_int_equal(pz_mat_dup(c, A, Ap), PZ_OK);
    for (j = 0; j < r; j++)
        for (i = 0; i < r; i++) {
            PZ_AT(*Ap, r + i, j) *= s * s;
            PZ_AT(*Ap, r + i, r + j) *= s;
        }
}

static void check_rejection(pz_ctx *c, synth *sy, const dsn_design *d,
                            double scale)
{
    pz_mat *Ap = NULL, *Bs = NULL, *Phi = NULL, *G = NULL, *Ep = NULL,
           *Acl = NULL, *Bw = NULL, *Cw = NULL, *Dw = NULL;
    double rho = 0.0, mo[8], mc[8];
    int i, j, q;
    perturbed_A(c, sy->A, scale, &Ap);
    assert_int_equal(pz_mat_new(c, Ap->n, d->nu, &Bs), PZ_OK);
    for (j = 0; j < d->nu; j++)
        for (i = 0; i < Ap->n; i++) PZ_AT(Bs, i, j) = PZ_AT(sy->B, i, d->iu[j]);
    assert_int_equal(dsn_zoh(c, Ap, Bs, sy->E, d->T, &Phi, &G, &Ep), PZ_OK);
    assert_int_equal(dsn_closed_loop(c, Phi, G, Ep, d->Cy, d->Fy, d->ctrl,
                                     &Acl, &Bw, &Cw, &Dw), PZ_OK);
    {
        double *w = (double *)test_malloc(2 * sizeof(double) * Acl->n);
        double *wr = w, *wi = w + Acl->n;
        pz_mat *W = NULL;
        (void)W;
        /* spectral radius via the analysis helper path: eigenvalues */
        {
            extern int dsn_eigvals(pz_ctx *, const pz_mat *, double *,
                                   double *);
            assert_int_equal(dsn_eigvals(c, Acl, wr, wi), PZ_OK);
        }
        for (i = 0; i < Acl->n; i++)
            if (hypot(wr[i], wi[i]) > rho) rho = hypot(wr[i], wi[i]);
        test_free(w);
    }
    assert_true(rho < 1.0);
    for (q = 0; q < d->im->ntones; q++) {
        double f = d->im->freq_hz[q];
        assert_int_equal(dsn_freq_mag(c, Phi, Ep, d->Cy, d->Fy, d->T, f, mo),
                         PZ_OK);
        assert_int_equal(dsn_freq_mag(c, Acl, Bw, Cw, Dw, d->T, f, mc),
                         PZ_OK);
        for (i = 0; i < d->ny * d->nw; i++) {
            if (!(mc[i] < 1e-6 * mo[i]))
                print_error("scale %g, tone %g Hz, output %d: closed %.3g "
                            "open %.3g\n", scale, f, i, mc[i], mo[i]);
            assert_true(mc[i] < 1e-6 * mo[i]);
        }
    }
    pz_mat_free(c, &Ap); pz_mat_free(c, &Bs); pz_mat_free(c, &Phi);
    pz_mat_free(c, &G); pz_mat_free(c, &Ep); pz_mat_free(c, &Acl);
    pz_mat_free(c, &Bw); pz_mat_free(c, &Cw); pz_mat_free(c, &Dw);
}

static void test_rejection_robust(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    synth s;
    dsn_options o;
    dsn_design *d = NULL;
    synth_load(c, &s);
    opts_paper(&o);
    assert_int_equal(dsn_design_run(c, &s.m, &o, &d), PZ_OK);
    check_rejection(c, &s, d, 1.0);
    check_rejection(c, &s, d, 1.02);
    check_rejection(c, &s, d, 0.98);
    dsn_design_free(c, &d);
    synth_free(c, &s);
}

static void test_mimo_and_multiplicity(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const char *const acts[2] = {"A2R", "A1L"};
    static const char *const sens[2] = {"S2L", "S3L"};
    static const double f1[1] = {9.573};
    static const int m2[1] = {2};
    synth s;
    dsn_options o;
    dsn_design *d = NULL;
    int st;
    synth_load(c, &s);
    /* MIMO: two actuators, two sensors, the internal model replicated per
     * output (2.5): 2 x 6 states */
    opts_paper(&o);
    o.actuators = acts; o.nact = 2;
    o.sensors = sens; o.nsens = 2;
    st = dsn_design_run(c, &s.m, &o, &d);
    if (st < 0) print_error("%s\n", c->msg);
    assert_true(st >= 0);
    assert_int_equal(d->im->Phi_a->n, 12);
    assert_int_equal(d->ctrl->Ac->n, 18);
    assert_int_equal(d->im->blocks[3].output, 1);
    assert_int_equal(d->im->blocks[3].state0, 6);
    check_rejection(c, &s, d, 1.0);
    check_rejection(c, &s, d, 1.02);
    dsn_design_free(c, &d);
    pz_ctx_clear(c);
    /* MIMO companion form: (2.4) replicated per output (2.5) */
    {
        static const double f13[2] = {9.573, 31.439};
        opts_paper(&o);
        o.actuators = acts; o.nact = 2;
        o.sensors = sens; o.nsens = 2;
        o.freq_hz = f13; o.ntones = 2;
        o.form = DSN_IM_COMPANION;
        st = dsn_design_run(c, &s.m, &o, &d);
        if (st < 0) print_error("%s\n", c->msg);
        assert_true(st >= 0);
        assert_int_equal(d->im->Phi_a->n, 8);
        /* the two 4x4 companion blocks are equal, the off blocks zero */
        assert_true(PZ_AT(d->im->Phi_a, 4, 4) == PZ_AT(d->im->Phi_a, 0, 0));
        assert_true(PZ_AT(d->im->Phi_a, 7, 4) == PZ_AT(d->im->Phi_a, 3, 0));
        assert_true(PZ_AT(d->im->Phi_a, 4, 0) == 0.0);
        assert_true(PZ_AT(d->im->Gamma_a, 5, 1) == PZ_AT(d->im->Gamma_a, 1, 0));
        assert_true(PZ_AT(d->im->Gamma_a, 5, 0) == 0.0);
        check_rejection(c, &s, d, 1.0);
        dsn_design_free(c, &d);
        pz_ctx_clear(c);
    }
    /* a tone of multiplicity 2 (rotation cascade, (z^2 - 2cz + 1)^2) */
    opts_paper(&o);
    o.freq_hz = f1; o.ntones = 1; o.mult = m2;
    st = dsn_design_run(c, &s.m, &o, &d);
    if (st < 0) print_error("%s\n", c->msg);
    assert_true(st >= 0);
    assert_int_equal(d->im->s, 4);
    check_rejection(c, &s, d, 1.0);
    dsn_design_free(c, &d);
    pz_ctx_clear(c);
    /* the same in the companion form */
    o.form = DSN_IM_COMPANION;
    st = dsn_design_run(c, &s.m, &o, &d);
    if (st < 0) print_error("%s\n", c->msg);
    assert_true(st >= 0);
    check_rejection(c, &s, d, 1.0);
    dsn_design_free(c, &d);
    synth_free(c, &s);
}

static void test_kalman_forms(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    synth s;
    dsn_options o;
    dsn_design *d = NULL;
    pz_mat *K = NULL, *M = NULL, *P = NULL, *Lp = NULL, *PL = NULL;
    synth_load(c, &s);
    opts_paper(&o);
    o.analysis = 0;
    assert_int_equal(dsn_design_run(c, &s.m, &o, &d), PZ_OK);
    /* the steady a-priori covariance is a fixed point of the Joseph-form
     * recursion (2.11)-(2.12) */
    assert_int_equal(dsn_kalman_recursion(c, d->Phi, d->Cy, d->Eps, d->Qw,
                                          d->Rv, d->M, 50, &K, &M, &P),
                     PZ_OK);
    assert_true(dt_reldiff(M, d->M) < 1e-9);
    assert_true(dt_reldiff(K, d->Lest) < 1e-9);
    assert_true(dt_reldiff(P, d->Pk) < 1e-9);
    /* predictor gain = Phi Lest, not Lest */
    assert_int_equal(dsn_kalman_predictor_gain(c, d->Phi, d->Lest, &Lp),
                     PZ_OK);
    assert_int_equal(pz_mat_mul(c, 0, 0, d->Phi, d->Lest, &PL), PZ_OK);
    assert_true(dt_reldiff(Lp, PL) == 0.0);
    assert_true(dt_reldiff(Lp, d->Lest) > 1e-3);
    pz_mat_free(c, &K); pz_mat_free(c, &M); pz_mat_free(c, &P);
    pz_mat_free(c, &Lp); pz_mat_free(c, &PL);
    dsn_design_free(c, &d);
    synth_free(c, &s);
}

static void test_bad_inputs(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const char *const bad_act[1] = {"A9X"};
    static const char *const bad_sen[1] = {"S7Q"};
    static const double nyq[2] = {9.573, 500.0};
    static const double dup[2] = {9.573, 9.573};
    static const double negq[12] = {1, 1, 1, 1, 1, 1, -1, 1, 1, 1, 1, 1};
    synth s;
    dsn_options o;
    dsn_design *d = NULL;
    synth_load(c, &s);
    /* T <= 0 */
    opts_paper(&o);
    o.T = 0.0;
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "design.T|> 0");
    pz_ctx_clear(c);
    o.T = -1e-3;
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "design.T");
    pz_ctx_clear(c);
    /* unknown channels */
    opts_paper(&o);
    o.actuators = bad_act;
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "design.actuators|A9X|A2R");
    pz_ctx_clear(c);
    opts_paper(&o);
    o.sensors = bad_sen;
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "design.sensors|S7Q|S2L");
    pz_ctx_clear(c);
    /* a tone at Nyquist */
    opts_paper(&o);
    o.freq_hz = nyq;
    o.ntones = 2;
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "design.frequencies[1]|500|Nyquist");
    pz_ctx_clear(c);
    /* a repeated tone: the design model would be uncontrollable */
    o.freq_hz = dup;
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "design.frequencies[1]|uncontrollable|multiplicity");
    pz_ctx_clear(c);
    /* R not positive definite */
    opts_paper(&o);
    o.R.s = -10.0;
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "design.R|not positive definite");
    pz_ctx_clear(c);
    o.R.s = 0.0;
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "design.R|not positive definite");
    pz_ctx_clear(c);
    /* Q not positive semi-definite; Q of the wrong size */
    opts_paper(&o);
    o.Q.kind = DSN_W_DIAG;
    o.Q.v = negq;
    o.Q.nv = 12;
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "design.Q|not positive semi-definite");
    pz_ctx_clear(c);
    o.Q.nv = 8;
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "design.Q|8|12x12");
    pz_ctx_clear(c);
    /* Rv not positive definite */
    opts_paper(&o);
    o.Rv.s = -1.0;
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "design.Rv|not positive definite");
    pz_ctx_clear(c);
    /* an unstabilizable choice: a sensor that sees no mode */
    {
        int j;
        for (j = 0; j < s.C->n; j++) PZ_AT(s.C, 1, j) = 0.0;
        opts_paper(&o);
        assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                          "not stabilizable|A2R|S2L|PBH");
        pz_ctx_clear(c);
        synth_free(c, &s);
        synth_load(c, &s);
    }
    /* an undamped plant mode (23.333 Hz, zeta = 0, |z| = 1) that the
     * sensor does not see: undetectable; that the actuator does not reach:
     * unstabilizable (tones 9.573 and 31.439 Hz only) */
    {
        static const double two[2] = {9.573, 31.439};
        int j;
        PZ_AT(s.A, 4, 4) = 0.0;                 /* -2 zeta w of mode 2 */
        for (j = 0; j < s.C->m; j++) PZ_AT(s.C, j, 1) = 0.0;
        opts_paper(&o);
        o.freq_hz = two;
        o.ntones = 2;
        assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                          "design.sensors [S2L]|23.33|not detectable");
        pz_ctx_clear(c);
        synth_free(c, &s);
        synth_load(c, &s);
        PZ_AT(s.A, 4, 4) = 0.0;
        for (j = 0; j < s.B->n; j++) PZ_AT(s.B, 4, j) = 0.0;
        assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                          "design.actuators [A2R]|23.33|not stabilizable");
        pz_ctx_clear(c);
        synth_free(c, &s);
        synth_load(c, &s);
    }
    /* a non-finite feedthrough D between the chosen channels (a finite
     * one is carried through the held input: test_feedthrough) */
    PZ_AT(s.D, 1, 4) = NAN;
    opts_paper(&o);
    assert_status_msg(c, dsn_design_run(c, &s.m, &o, &d), PZ_ERR_INPUT,
                      "D.mtx|A2R|S2L|not finite");
    pz_ctx_clear(c);
    assert_null(d);
    synth_free(c, &s);
}

/* D != 0 (issue 5, item 2): y[k] is sampled before u[k] is written, so the
 * feedthrough acts through the held u[k-1]; the design augments the plant
 * state with it.  Checked against an independent closed loop built here
 * from the reduced model itself (not from the design's augmented
 * matrices): state [x; u[k-1]; s],
 *     y[k] = C x[k] + D u[k-1] + F w[k],   u[k] = Cc s[k] + Dc y[k],
 *     x[k+1] = Phi x + Gamma u + Eps w,    s[k+1] = Ac s + Bc y,
 * with Phi, Gamma, Eps the ZOH of the 6-state model: stable, and the tones
 * rejected (closed/open < 1e-6); also through dsn_truth_loop (the sim
 * stage's loop form).  D = 5e-4 V/V, about a third of the A2R -> S2L DC
 * gain -C A^-1 B = 1.38e-3 of the synthetic model (computed from
 * tests/data/synthetic/reduce). */
static void test_feedthrough(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    synth s;
    dsn_options o;
    dsn_design *d = NULL, *d0 = NULL;
    pz_mat *Bs = NULL, *Phi = NULL, *G = NULL, *Ep = NULL, *Acl = NULL,
           *Bw = NULL, *Cw = NULL, *Dw = NULL;
    const dsn_controller *k;
    dsn_truth_result tr, tr0;
    const double Dv = 5e-4;
    double *wr = NULL, rho = 0.0, mo[1], mc[1];
    int st, n = 6, nc, N, i, j, q, iu = 4, iy = 1;
    synth_load(c, &s);
    PZ_AT(s.D, iy, iu) = Dv;
    opts_paper(&o);
    st = dsn_design_run(c, &s.m, &o, &d);
    if (st < 0) print_error("%s\n", c->msg);
    assert_true(st >= 0);
    /* the augmented plant: [x; u[k-1]] */
    assert_int_equal(d->held_input, 1);
    assert_int_equal(d->n_model, 6);
    assert_int_equal(d->n, 7);
    assert_int_equal(d->Phi_d->n, 7 + 6);
    assert_int_equal(d->ctrl->Ac->n, 13);
    assert_int_equal(d->ctrl->n_est, 7);
    assert_true(PZ_AT(d->Cy, 0, 6) == Dv);
    assert_true(PZ_AT(d->Gamma, 6, 0) == 1.0);
    for (j = 0; j < 7; j++) assert_true(PZ_AT(d->Phi, 6, j) == 0.0);
    assert_true(PZ_AT(d->ctrl->Bcu, 6, 0) == 1.0);
    assert_true(d->lq.spectral_radius < 1.0 && d->an->rho_closed < 1.0);
    assert_true(d->an->max_ratio < 1e-6);
    k = d->ctrl;
    nc = k->Ac->n;
    N = n + 1 + nc;
    /* the independent loop from the 6-state model */
    assert_int_equal(pz_mat_new(c, n, 1, &Bs), PZ_OK);
    for (i = 0; i < n; i++) PZ_AT(Bs, i, 0) = PZ_AT(s.B, i, iu);
    assert_int_equal(dsn_zoh(c, s.A, Bs, s.E, o.T, &Phi, &G, &Ep), PZ_OK);
    assert_int_equal(pz_mat_new(c, N, N, &Acl), PZ_OK);
    assert_int_equal(pz_mat_new(c, N, 1, &Bw), PZ_OK);
    assert_int_equal(pz_mat_new(c, 1, N, &Cw), PZ_OK);
    assert_int_equal(pz_mat_new(c, 1, 1, &Dw), PZ_OK);
    {
        double dc = PZ_AT(k->Dc, 0, 0), f = PZ_AT(s.F, iy, 0);
        /* u = Dc C x + Dc D up + Cc s + Dc F w */
        for (j = 0; j < n; j++) {
            double cj = PZ_AT(s.C, iy, j);
            for (i = 0; i < n; i++)
                PZ_AT(Acl, i, j) = PZ_AT(Phi, i, j) + PZ_AT(G, i, 0) * dc * cj;
            PZ_AT(Acl, n, j) = dc * cj;
            for (i = 0; i < nc; i++)
                PZ_AT(Acl, n + 1 + i, j) = PZ_AT(k->Bc, i, 0) * cj;
            PZ_AT(Cw, 0, j) = cj;
        }
        for (i = 0; i < n; i++) PZ_AT(Acl, i, n) = PZ_AT(G, i, 0) * dc * Dv;
        PZ_AT(Acl, n, n) = dc * Dv;
        for (i = 0; i < nc; i++) PZ_AT(Acl, n + 1 + i, n) = PZ_AT(k->Bc, i, 0) * Dv;
        PZ_AT(Cw, 0, n) = Dv;
        for (j = 0; j < nc; j++) {
            double cc = PZ_AT(k->Cc, 0, j);
            for (i = 0; i < n; i++) PZ_AT(Acl, i, n + 1 + j) = PZ_AT(G, i, 0) * cc;
            PZ_AT(Acl, n, n + 1 + j) = cc;
            for (i = 0; i < nc; i++)
                PZ_AT(Acl, n + 1 + i, n + 1 + j) = PZ_AT(k->Ac, i, j);
        }
        for (i = 0; i < n; i++)
            PZ_AT(Bw, i, 0) = PZ_AT(Ep, i, 0) + PZ_AT(G, i, 0) * dc * f;
        PZ_AT(Bw, n, 0) = dc * f;
        for (i = 0; i < nc; i++) PZ_AT(Bw, n + 1 + i, 0) = PZ_AT(k->Bc, i, 0) * f;
        PZ_AT(Dw, 0, 0) = f;
    }
    wr = (double *)test_malloc(2 * sizeof(double) * (size_t)N);
    {
        extern int dsn_eigvals(pz_ctx *, const pz_mat *, double *, double *);
        assert_int_equal(dsn_eigvals(c, Acl, wr, wr + N), PZ_OK);
    }
    for (i = 0; i < N; i++)
        if (hypot(wr[i], wr[N + i]) > rho) rho = hypot(wr[i], wr[N + i]);
    test_free(wr);
    assert_true(rho < 1.0);
    /* the sim stage's loop form gives the same radius */
    assert_int_equal(dsn_truth_loop(c, s.A, s.B, s.C, s.D, &iu, 1, &iy, 1,
                                    o.T, k, &tr), PZ_OK);
    assert_true(fabs(tr.rho - rho) < 1e-9);
    for (q = 0; q < 3; q++) {
        {
            /* open loop of the 6-state model: C (zI - Phi)^-1 Eps + F */
            pz_mat *C1 = NULL, *F1 = NULL;
            assert_int_equal(pz_mat_new(c, 1, n, &C1), PZ_OK);
            assert_int_equal(pz_mat_new(c, 1, 1, &F1), PZ_OK);
            for (j = 0; j < n; j++) PZ_AT(C1, 0, j) = PZ_AT(s.C, iy, j);
            PZ_AT(F1, 0, 0) = PZ_AT(s.F, iy, 0);
            assert_int_equal(dsn_freq_mag(c, Phi, Ep, C1, F1, o.T, tones3[q],
                                          mo), PZ_OK);
            pz_mat_free(c, &C1);
            pz_mat_free(c, &F1);
        }
        assert_int_equal(dsn_freq_mag(c, Acl, Bw, Cw, Dw, o.T, tones3[q], mc),
                         PZ_OK);
        print_message("D = %g: %.3f Hz closed/open %.3g\n", Dv, tones3[q],
                      mc[0] / mo[0]);
        assert_true(mo[0] > 0.0 && mc[0] < 1e-6 * mo[0]);
    }
    /* for contrast: the design that ignores D, closed with the same plant */
    PZ_AT(s.D, iy, iu) = 0.0;
    assert_true(dsn_design_run(c, &s.m, &o, &d0) >= 0);
    assert_int_equal(d0->held_input, 0);
    PZ_AT(s.D, iy, iu) = Dv;
    assert_int_equal(dsn_truth_loop(c, s.A, s.B, s.C, s.D, &iu, 1, &iy, 1,
                                    o.T, d0->ctrl, &tr0), PZ_OK);
    print_message("D = %g: radius %.9f with the held-input design, %.9f with "
                  "a design that ignores D\n", Dv, rho, tr0.rho);
    dsn_design_free(c, &d0);
    pz_mat_free(c, &Bs); pz_mat_free(c, &Phi); pz_mat_free(c, &G);
    pz_mat_free(c, &Ep); pz_mat_free(c, &Acl); pz_mat_free(c, &Bw);
    pz_mat_free(c, &Cw); pz_mat_free(c, &Dw);
    dsn_design_free(c, &d);
    synth_free(c, &s);
}

static void test_sample_rates(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const double fs[] = {1e3, 2e3, 5e3, 1e4, 2e4, 5e4, 1e5};
    synth s;
    int k;
    synth_load(c, &s);
    for (k = 0; k < 7; k++) {
        dsn_options o;
        dsn_design *d = NULL;
        int st;
        opts_paper(&o);
        o.T = 1.0 / fs[k];
        pz_ctx_clear(c);
        st = dsn_design_run(c, &s.m, &o, &d);
        if (st >= 0) {
            print_message("fs %6.0f Hz: LQ residual %.3g (qz %.3g sda %.3g, "
                          "%s), digits %.1f, rho %.12f; KF residual %.3g; "
                          "closed loop rho %.12f, worst tone ratio %.3g%s\n",
                          fs[k], d->lq.residual, d->lq.qz_residual,
                          d->lq.sda_residual,
                          d->lq.method == DSN_DARE_QZ ? "qz" : "sda",
                          d->lq.digits, d->lq.spectral_radius,
                          d->kf.residual, d->an->rho_closed,
                          d->an->max_ratio, st == PZ_WARNING ? " (warning)"
                                                             : "");
            assert_true(d->lq.spectral_radius < 1.0);
            assert_true(d->an->rho_closed < 1.0);
            assert_true(d->an->max_ratio < 1e-6);
            if (fs[k] <= 1e4) {
                assert_true(d->lq.residual <= 1e-10);
                assert_true(d->kf.residual <= 1e-10);
            }
            dsn_design_free(c, &d);
        } else {
            print_message("fs %6.0f Hz: refused: %s\n", fs[k], c->msg);
            assert_true(fs[k] > 1e4);
            assert_status_msg(c, st, PZ_ERR_INPUT, "design.T");
        }
    }
    pz_ctx_clear(c);
    synth_free(c, &s);
}

static int design_alloc(pz_ctx *c, void *data)
{
    static const double f1[1] = {9.573};
    synth *sy = (synth *)data;
    dsn_options o;
    dsn_design *d = NULL;
    int st;
    opts_paper(&o);
    o.freq_hz = f1;
    o.ntones = 1;
    o.analysis = 0;
    st = dsn_design_run(c, &sy->m, &o, &d);
    dsn_design_free(c, &d);
    return st;
}

static void test_alloc_failures(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    synth s;
    long n;
    synth_load(c, &s);
    n = pz_test_alloc_loop(design_alloc, &s);
    print_message("design: %ld allocations\n", n);
    assert_true(n > 100);
    synth_free(c, &s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_rotation_vs_scipy,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_margins, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_paper_designs,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_companion_vs_scipy,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_rejection_robust,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mimo_and_multiplicity,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_kalman_forms, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_bad_inputs, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_feedthrough, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_sample_rates, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_alloc_failures,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
