/* design.c: the design of the paper's section 2 as one call (design.h):
 * channel selection, ZOH (2.2), internal model (2.3-2.5), design model
 * (2.7), PBH tests that name the channels, LQ gain (2.8-2.9), Kalman
 * current estimator (2.10-2.12), controller assembly and analysis.
 * Failure modes are listed in design.h; each error names the case-file key
 * or channel that explains it.
 */
#include "design/design.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "design/expm.h"
#include "design/lqg.h"
#include "dsn_internal.h"

void dsn_options_init(dsn_options *o)
{
    memset(o, 0, sizeof(*o));
    o->T = 1e-3;
    o->form = DSN_IM_ROTATION;
    o->Q.kind = DSN_W_IDENTITY;
    o->R.kind = DSN_W_SCALAR;
    o->R.s = 10.0;
    o->Qw.kind = DSN_W_SCALAR;
    o->Qw.s = 1.0;
    o->Rv.kind = DSN_W_SCALAR;
    o->Rv.s = 1e-6;
    o->solver = DSN_DARE_QZ;
    o->analysis = 1;
}

void dsn_design_free(pz_ctx *c, dsn_design **d)
{
    dsn_design *x;
    if (d == NULL || *d == NULL) return;
    x = *d;
    pz_free(c, x->iu);
    pz_free(c, x->iy);
    pz_mat_free(c, &x->Phi); pz_mat_free(c, &x->Gamma);
    pz_mat_free(c, &x->Eps); pz_mat_free(c, &x->Cy); pz_mat_free(c, &x->Fy);
    dsn_intmodel_free(c, &x->im);
    pz_mat_free(c, &x->Phi_d); pz_mat_free(c, &x->Gamma_d);
    pz_mat_free(c, &x->Q); pz_mat_free(c, &x->R);
    pz_mat_free(c, &x->Qw); pz_mat_free(c, &x->Rv);
    pz_mat_free(c, &x->P); pz_mat_free(c, &x->L);
    pz_mat_free(c, &x->L1); pz_mat_free(c, &x->L2);
    pz_mat_free(c, &x->Lest); pz_mat_free(c, &x->M); pz_mat_free(c, &x->Pk);
    dsn_controller_free(c, &x->ctrl);
    dsn_analysis_free(c, &x->an);
    pz_free(c, x);
    *d = NULL;
}

int dsn_weight_matrix(pz_ctx *c, const dsn_weight *w, int n,
                      const char *what, pz_mat **M)
{
    int st, i, j;
    *M = NULL;
    switch (w->kind) {
    case DSN_W_IDENTITY:
        return pz_mat_eye(c, n, M);
    case DSN_W_SCALAR:
        if (!isfinite(w->s))
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s = %g is not finite", what,
                            w->s);
        if ((st = pz_mat_eye(c, n, M)) != PZ_OK) return st;
        pz_mat_scale(*M, w->s);
        return PZ_OK;
    case DSN_W_DIAG:
        if (w->nv != n)
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %d diagonal values given, "
                            "the matrix is %dx%d", what, w->nv, n, n);
        if ((st = pz_mat_new(c, n, n, M)) != PZ_OK) return st;
        for (i = 0; i < n; i++) {
            if (!isfinite(w->v[i])) {
                pz_mat_free(c, M);
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s[%d] is not finite", what,
                                i);
            }
            PZ_AT(*M, i, i) = w->v[i];
        }
        return PZ_OK;
    case DSN_W_FULL:
        if (w->nv != n * n)
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %d values given, the matrix"
                            " is %dx%d", what, w->nv, n, n);
        if ((st = pz_mat_new(c, n, n, M)) != PZ_OK) return st;
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) PZ_AT(*M, i, j) = w->v[i + j * n];
        if (!pz_mat_all_finite(*M)) {
            pz_mat_free(c, M);
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s has non-finite values", what);
        }
        return PZ_OK;
    }
    return PZ_ERROR(c, PZ_ERR_INTERNAL, "%s: unknown weight kind", what);
}

/* index of channel 'name' among names[0..n-1] (or "u3"/"y2" by number) */
static int find_channel(pz_ctx *c, const char *key, const char *name,
                        const char *const *names, int n, char prefix,
                        int *idx)
{
    int i;
    char known[512];
    size_t len = 0;
    for (i = 0; i < n; i++)
        if (names != NULL && names[i] != NULL && strcmp(names[i], name) == 0) {
            *idx = i;
            return PZ_OK;
        }
    if (name[0] == prefix && name[1] != '\0') {
        char *end = NULL;
        long v = strtol(name + 1, &end, 10);
        if (end != NULL && *end == '\0' && v >= 1 && v <= n) {
            *idx = (int)v - 1;
            return PZ_OK;
        }
    }
    known[0] = '\0';
    for (i = 0; i < n && names != NULL && len + 16 < sizeof(known); i++) {
        int w = snprintf(known + len, sizeof(known) - len, "%s%s",
                         i ? ", " : "", names[i] ? names[i] : "?");
        if (w > 0) len += (size_t)w;
    }
    return PZ_ERROR(c, PZ_ERR_INPUT, "%s: the model has no %s channel '%s' "
                    "(it has: %s)", key,
                    prefix == 'u' ? "actuator" : "sensor", name,
                    names != NULL ? known : "numbered channels only");
}

/* a readable list of the chosen channels, "A2R, A1L" */
static void chan_list(const char *const *names, const int *idx, int k,
                      char prefix, char *buf, size_t sz)
{
    size_t len = 0;
    int i;
    buf[0] = '\0';
    for (i = 0; i < k && len + 8 < sz; i++) {
        int w;
        if (names != NULL && names[idx[i]] != NULL)
            w = snprintf(buf + len, sz - len, "%s%s", i ? ", " : "",
                         names[idx[i]]);
        else
            w = snprintf(buf + len, sz - len, "%s%c%d", i ? ", " : "", prefix,
                         idx[i] + 1);
        if (w > 0) len += (size_t)w;
    }
}

/* replace the recorded error by a new one (keeping the warnings) */
static int reraise(pz_ctx *c, int st, const char *fmt, const char *a1,
                   double x1, const char *inner)
{
    char warn[PZ_WARN_LEN];
    memcpy(warn, c->warnings, sizeof(warn));
    pz_ctx_clear(c);
    memcpy(c->warnings, warn, sizeof(warn));
    return PZ_ERROR(c, st, fmt, a1, x1, inner);
}

int dsn_design_run(pz_ctx *c, const dsn_model *m, const dsn_options *o,
                   dsn_design **dout)
{
    dsn_design *d = NULL;
    pz_mat *Bsel = NULL, *EQ = NULL, *PhiT = NULL, *Ct = NULL;
    dsn_dare_opts dopt;
    int st = PZ_OK, warn = 0, i, j, n, ok = 1;
    char acts[256], sens[256];
    double lre, lim, smin;
    *dout = NULL;
    if (m->A == NULL || m->B == NULL || m->C == NULL || m->E == NULL)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: the model needs A, B, C and E",
                        m->where ? m->where : "model");
    n = m->A->n;
    if (m->A->m != n || m->B->m != n || m->C->n != n || m->E->m != n
        || (m->D && (m->D->m != m->C->m || m->D->n != m->B->n))
        || (m->F && (m->F->m != m->C->m || m->F->n != m->E->n)))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: model sizes do not match (A "
                        "%dx%d, B %dx%d, C %dx%d, E %dx%d)",
                        m->where ? m->where : "model", m->A->m, n, m->B->m,
                        m->B->n, m->C->m, m->C->n, m->E->m, m->E->n);
    if (!(o->T > 0.0) || !isfinite(o->T))
        return PZ_ERROR(c, PZ_ERR_INPUT, "design.T = %g s: the sample time "
                        "must be > 0 and finite", o->T);
    if (o->nact < 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "design.actuators: at least one "
                        "actuator channel is needed");
    if (o->nsens < 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "design.sensors: at least one "
                        "sensor channel is needed");
    d = (dsn_design *)pz_calloc(c, 1, sizeof(dsn_design));
    if (d == NULL) return PZ_ERR_NOMEM;
    d->T = o->T;
    d->n = n;
    d->nu = o->nact;
    d->ny = o->nsens;
    d->nw = m->E->n;
    d->iu = (int *)pz_malloc(c, (size_t)o->nact, sizeof(int));
    d->iy = (int *)pz_malloc(c, (size_t)o->nsens, sizeof(int));
    if (d->iu == NULL || d->iy == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (i = 0; i < o->nact; i++) {
        if ((st = find_channel(c, "design.actuators", o->actuators[i],
                               m->input_names, m->B->n, 'u', &d->iu[i]))
            != PZ_OK)
            goto done;
        for (j = 0; j < i; j++)
            if (d->iu[j] == d->iu[i]) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "design.actuators: '%s' is "
                              "listed twice", o->actuators[i]);
                goto done;
            }
    }
    for (i = 0; i < o->nsens; i++) {
        if ((st = find_channel(c, "design.sensors", o->sensors[i],
                               m->output_names, m->C->m, 'y', &d->iy[i]))
            != PZ_OK)
            goto done;
        for (j = 0; j < i; j++)
            if (d->iy[j] == d->iy[i]) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "design.sensors: '%s' is "
                              "listed twice", o->sensors[i]);
                goto done;
            }
    }
    chan_list(m->input_names, d->iu, d->nu, 'u', acts, sizeof(acts));
    chan_list(m->output_names, d->iy, d->ny, 'y', sens, sizeof(sens));
    /* chosen B columns, C rows, F rows; D must vanish between them */
    if ((st = pz_mat_new(c, n, d->nu, &Bsel)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, d->ny, n, &d->Cy)) != PZ_OK) goto done;
    for (j = 0; j < d->nu; j++)
        for (i = 0; i < n; i++) PZ_AT(Bsel, i, j) = PZ_AT(m->B, i, d->iu[j]);
    for (j = 0; j < n; j++)
        for (i = 0; i < d->ny; i++)
            PZ_AT(d->Cy, i, j) = PZ_AT(m->C, d->iy[i], j);
    if (m->F != NULL) {
        if ((st = pz_mat_new(c, d->ny, d->nw, &d->Fy)) != PZ_OK) goto done;
        for (j = 0; j < d->nw; j++)
            for (i = 0; i < d->ny; i++)
                PZ_AT(d->Fy, i, j) = PZ_AT(m->F, d->iy[i], j);
    }
    /* D between the chosen channels: y[k] is sampled before u[k] is
     * written, so a feedthrough acts through the held u[k-1]; the plant
     * state is then augmented with it (below, after the ZOH) */
    d->n_model = n;
    if (m->D != NULL)
        for (j = 0; j < d->nu; j++)
            for (i = 0; i < d->ny; i++) {
                double v = PZ_AT(m->D, d->iy[i], d->iu[j]);
                if (!isfinite(v)) {
                    st = PZ_ERROR(c, PZ_ERR_INPUT, "%s/D.mtx: the feedthrough"
                                  " from actuator %s to sensor %s is not "
                                  "finite", m->where ? m->where : "reduce",
                                  m->input_names ? m->input_names[d->iu[j]]
                                                 : "?",
                                  m->output_names ? m->output_names[d->iy[i]]
                                                  : "?");
                    goto done;
                }
                if (v != 0.0) d->held_input = 1;
            }
    /* (2.2) */
    if ((st = dsn_zoh(c, m->A, Bsel, m->E, o->T, &d->Phi, &d->Gamma,
                      &d->Eps)) != PZ_OK)
        goto done;
    /* D != 0: x_aug = [x; u[k-1]], Phi_aug = [Phi 0; 0 0], Gamma_aug =
     * [Gamma; I], Eps_aug = [Eps; 0], C_aug = [C D]; n -> n + nu, and the
     * controller form of controller.h holds unchanged */
    if (d->held_input) {
        pz_mat *P2 = NULL, *G2 = NULL, *E2 = NULL, *C2 = NULL;
        int na = n + d->nu;
        if ((st = pz_mat_new(c, na, na, &P2)) == PZ_OK
            && (st = pz_mat_new(c, na, d->nu, &G2)) == PZ_OK
            && (st = pz_mat_new(c, na, d->nw, &E2)) == PZ_OK)
            st = pz_mat_new(c, d->ny, na, &C2);
        if (st != PZ_OK) {
            pz_mat_free(c, &P2); pz_mat_free(c, &G2);
            pz_mat_free(c, &E2); pz_mat_free(c, &C2);
            goto done;
        }
        for (j = 0; j < n; j++) {
            for (i = 0; i < n; i++) PZ_AT(P2, i, j) = PZ_AT(d->Phi, i, j);
            for (i = 0; i < d->ny; i++) PZ_AT(C2, i, j) = PZ_AT(d->Cy, i, j);
        }
        for (j = 0; j < d->nu; j++) {
            for (i = 0; i < n; i++) PZ_AT(G2, i, j) = PZ_AT(d->Gamma, i, j);
            PZ_AT(G2, n + j, j) = 1.0;
            for (i = 0; i < d->ny; i++)
                PZ_AT(C2, i, n + j) = PZ_AT(m->D, d->iy[i], d->iu[j]);
        }
        for (j = 0; j < d->nw; j++)
            for (i = 0; i < n; i++) PZ_AT(E2, i, j) = PZ_AT(d->Eps, i, j);
        pz_mat_free(c, &d->Phi); pz_mat_free(c, &d->Gamma);
        pz_mat_free(c, &d->Eps); pz_mat_free(c, &d->Cy);
        d->Phi = P2; d->Gamma = G2; d->Eps = E2; d->Cy = C2;
        n = na;
        d->n = n;
    }
    /* (2.3)-(2.5) */
    if ((st = dsn_intmodel_new(c, o->form, o->freq_hz, o->mult, o->ntones,
                               o->T, d->ny, o->im_rtol, o->freq_where,
                               o->T_where, &d->im)) != PZ_OK)
        goto done;
    /* (2.7) */
    if ((st = dsn_design_model(c, d->Phi, d->Gamma, d->Cy, d->im, &d->Phi_d,
                               &d->Gamma_d)) != PZ_OK)
        goto done;
    /* weights */
    if ((st = dsn_weight_matrix(c, &o->Q, d->Phi_d->n, "design.Q", &d->Q))
        != PZ_OK) goto done;
    if ((st = dsn_weight_matrix(c, &o->R, d->nu, "design.R", &d->R))
        != PZ_OK) goto done;
    if ((st = dsn_weight_matrix(c, &o->Qw, d->nw, "design.Qw", &d->Qw))
        != PZ_OK) goto done;
    if ((st = dsn_weight_matrix(c, &o->Rv, d->ny, "design.Rv", &d->Rv))
        != PZ_OK) goto done;
    /* PBH: the design model must be stabilizable at its unit-circle
     * eigenvalues (the tones) and unstable plant modes */
    if ((st = dsn_pbh_stabilizable(c, d->Phi_d, d->Gamma_d, &ok, &lre, &lim,
                                   &smin)) != PZ_OK)
        goto done;
    if (!ok) {
        double f = fabs(atan2(lim, lre)) / (2.0 * M_PI * o->T);
        int tone = -1;
        for (i = 0; i < o->ntones; i++)
            if (fabs(o->freq_hz[i] - f) <= 1e-6 * o->freq_hz[i] + 1e-9)
                tone = i;
        if (tone >= 0)
            st = PZ_ERROR(c, PZ_ERR_INPUT, "design.frequencies[%d] = %g Hz: "
                          "the design model (2.7) with actuators [%s] and "
                          "sensors [%s] is not stabilizable at this tone (PBH "
                          "rank test): the plant from the actuators to the "
                          "sensors transmits nothing there (a zero, or a "
                          "channel that sees no mode); choose other channels",
                          tone, o->freq_hz[tone], acts, sens);
        else
            st = PZ_ERROR(c, PZ_ERR_INPUT, "design.actuators [%s]: the plant "
                          "mode at %.6g Hz (|z| = %.9g) is not stabilizable "
                          "from these actuators (PBH rank test)", acts, f,
                          hypot(lre, lim));
        goto done;
    }
    /* PBH: (Q, Phi_d) detectable at the unit-circle eigenvalues */
    if ((st = pz_mat_transpose(c, d->Phi_d, &PhiT)) != PZ_OK) goto done;
    if ((st = dsn_pbh_stabilizable(c, PhiT, d->Q, &ok, &lre, &lim, &smin))
        != PZ_OK)
        goto done;
    if (!ok) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "design.Q does not weight the "
                      "design-model mode at %.6g Hz (|z| = %.9g): (Q, Phi_d) "
                      "is not detectable, the LQ problem (2.8) has no "
                      "stabilizing solution",
                      fabs(atan2(lim, lre)) / (2.0 * M_PI * o->T),
                      hypot(lre, lim));
        goto done;
    }
    pz_mat_free(c, &PhiT);
    /* (2.8)-(2.9) */
    dsn_dare_opts_init(&dopt);
    dopt.method = o->solver;
    st = dsn_lq_gain(c, d->Phi_d, d->Gamma_d, d->Q, d->R, n, &dopt, &d->P,
                     &d->L, &d->L1, &d->L2, &d->lq);
    if (st == PZ_ERR_NUMERIC) {
        char inner[PZ_MSG_LEN];
        snprintf(inner, sizeof(inner), "%s", c->msg);
        st = reraise(c, PZ_ERR_INPUT, "%s = %g s: no stabilizing LQ gain "
                     "could be computed at this sample time (%s); use a "
                     "longer sample time", "design.T", o->T, inner);
        goto done;
    }
    if (st < 0) goto done;
    if (st == PZ_WARNING) warn = 1;
    /* Kalman: (C, Phi) detectable, (Phi, Eps Qw) stabilizable */
    if ((st = pz_mat_transpose(c, d->Phi, &PhiT)) != PZ_OK) goto done;
    if ((st = pz_mat_transpose(c, d->Cy, &Ct)) != PZ_OK) goto done;
    if ((st = dsn_pbh_stabilizable(c, PhiT, Ct, &ok, &lre, &lim, &smin))
        != PZ_OK)
        goto done;
    if (!ok) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "design.sensors [%s]: the plant mode "
                      "at %.6g Hz (|z| = %.9g) is not detectable from these "
                      "sensors (PBH rank test): no Kalman estimator", sens,
                      fabs(atan2(lim, lre)) / (2.0 * M_PI * o->T),
                      hypot(lre, lim));
        goto done;
    }
    if ((st = pz_mat_mul(c, 0, 0, d->Eps, d->Qw, &EQ)) != PZ_OK) goto done;
    if ((st = dsn_pbh_stabilizable(c, d->Phi, EQ, &ok, &lre, &lim, &smin))
        != PZ_OK)
        goto done;
    if (!ok) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "design.Qw: the plant mode at %.6g Hz"
                      " (|z| = %.9g) is not excited by the process noise "
                      "(Eps Qw): the filter Riccati equation (2.12) has no "
                      "stabilizing solution",
                      fabs(atan2(lim, lre)) / (2.0 * M_PI * o->T),
                      hypot(lre, lim));
        goto done;
    }
    /* (2.10)-(2.12) */
    dsn_dare_opts_init(&dopt);
    dopt.method = o->solver;
    st = dsn_kalman_steady(c, d->Phi, d->Cy, d->Eps, d->Qw, d->Rv, &dopt,
                           &d->Lest, &d->M, &d->Pk, &d->kf);
    if (st == PZ_ERR_NUMERIC) {
        char inner[PZ_MSG_LEN];
        snprintf(inner, sizeof(inner), "%s", c->msg);
        st = reraise(c, PZ_ERR_INPUT, "%s = %g s: no stabilizing Kalman gain"
                     " could be computed at this sample time (%s); use a "
                     "longer sample time", "design.T", o->T, inner);
        goto done;
    }
    if (st < 0) goto done;
    if (st == PZ_WARNING) warn = 1;
    /* the controller */
    if ((st = dsn_controller_build(c, d->Phi, d->Gamma, d->Cy, d->im->Phi_a,
                                   d->im->Gamma_a, d->L, d->Lest, &d->ctrl))
        != PZ_OK)
        goto done;
    if (o->analysis) {
        if ((st = dsn_analysis_run(c, d->Phi, d->Gamma, d->Eps, d->Cy, d->Fy,
                                   d->Phi_d, d->Gamma_d, d->L, d->Lest,
                                   d->ctrl, o->freq_hz, o->ntones, o->T,
                                   &d->an)) != PZ_OK)
            goto done;
    }
    *dout = d;
    d = NULL;
    st = warn ? PZ_WARNING : PZ_OK;
done:
    dsn_design_free(c, &d);
    pz_mat_free(c, &Bsel);
    pz_mat_free(c, &EQ);
    pz_mat_free(c, &PhiT);
    pz_mat_free(c, &Ct);
    return st;
}
