/* intmodel.c: additional dynamics (paper eq. 2.3-2.5) in the companion form
 * (2.4) or as exact rotation blocks, with the check of eig(Phi_a) against
 * the tones, and the design model (2.6-2.7).
 *
 * delta(z) (2.3) is formed by multiplying the real quadratics
 * z^2 - 2 cos(theta) z + 1 (theta = 2 pi f T), m_i times each.  The
 * eigenvalue check matches every expected root e^{+-j theta_i} (with its
 * multiplicity) greedily to the nearest unmatched eigenvalue of one
 * output's Phi_a (dgeev), and compares the mean of each root's cluster
 * (m_i eigenvalues) with the root; the replicas (2.5) are identical.
 * Failure modes: tones outside (0, Nyquist), repeated tones, eigenvalues of
 * the companion matrix that miss the tones (rounded delta coefficients at
 * high sampling rates, FIXEDPOINT.md): PZ_ERR_INPUT naming the tone and T.
 */
#include "design/intmodel.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include "dsn_internal.h"

void dsn_intmodel_free(pz_ctx *c, dsn_intmodel **im)
{
    if (im == NULL || *im == NULL) return;
    pz_free(c, (*im)->freq_hz);
    pz_free(c, (*im)->mult);
    pz_free(c, (*im)->delta);
    pz_free(c, (*im)->blocks);
    pz_mat_free(c, &(*im)->Phi_a);
    pz_mat_free(c, &(*im)->Gamma_a);
    pz_free(c, *im);
    *im = NULL;
}

/* eig(Phi_a of output 0) against the tones: fills eig_err, freq_err_hz,
 * radius_err and returns the index of the worst tone (or -1 when all
 * matched within tol) */
static int check_eigs(pz_ctx *c, dsn_intmodel *im, double tol, int *worst,
                      double *worst_rel)
{
    int s = im->s, i, k, r, st, nexp = 0;
    pz_mat *P1 = NULL;
    double *wr = NULL, *wi = NULL;
    int *used = NULL;
    *worst = -1;
    *worst_rel = 0.0;
    im->eig_err = im->freq_err_hz = im->radius_err = 0.0;
    wr = (double *)pz_malloc(c, 2 * (size_t)s, sizeof(double));
    used = (int *)pz_calloc(c, (size_t)s, sizeof(int));
    if (wr == NULL || used == NULL) { st = PZ_ERR_NOMEM; goto done; }
    wi = wr + s;
    if ((st = pz_mat_sub(c, im->Phi_a, 0, 0, s, s, &P1)) != PZ_OK) goto done;
    if ((st = dsn_eigvals(c, P1, wr, wi)) != PZ_OK) goto done;
    /* per tone and sign: the mean of the mult[i] nearest unmatched
     * eigenvalues (a cluster of a repeated root is perturbed like
     * eps^(1/m), its mean like eps) */
    for (i = 0; i < im->ntones; i++)
        for (r = 0; r < 2; r++) {
            double th = 2.0 * M_PI * im->freq_hz[i] * im->T;
            double er = cos(th), ei = (r == 0) ? sin(th) : -sin(th);
            double mr = 0.0, mi = 0.0, best, fe, re, rel;
            int q;
            for (q = 0; q < im->mult[i]; q++) {
                int kb = -1;
                best = HUGE_VAL;
                for (k = 0; k < s; k++) {
                    double d;
                    if (used[k]) continue;
                    d = hypot(wr[k] - er, wi[k] - ei);
                    if (d < best) { best = d; kb = k; }
                }
                if (kb < 0) {
                    st = PZ_ERROR(c, PZ_ERR_INTERNAL, "eig match");
                    goto done;
                }
                used[kb] = 1;
                nexp++;
                mr += wr[kb] / im->mult[i];
                mi += wi[kb] / im->mult[i];
            }
            best = hypot(mr - er, mi - ei);
            fe = fabs(fabs(atan2(mi, mr)) / (2.0 * M_PI * im->T)
                      - im->freq_hz[i]);
            re = fabs(hypot(mr, mi) - 1.0);
            if (best > im->eig_err) im->eig_err = best;
            if (fe > im->freq_err_hz) im->freq_err_hz = fe;
            if (re > im->radius_err) im->radius_err = re;
            rel = fe / im->freq_hz[i];
            if (re > rel) rel = re;
            if (rel > *worst_rel) *worst_rel = rel;
            if (rel > tol && (*worst < 0 || rel >= *worst_rel)) *worst = i;
        }
    if (nexp != s) st = PZ_ERROR(c, PZ_ERR_INTERNAL, "eig count %d != %d",
                                 nexp, s);
done:
    pz_mat_free(c, &P1);
    pz_free(c, wr);
    pz_free(c, used);
    return st;
}

int dsn_intmodel_new(pz_ctx *c, dsn_im_form form, const double *freq_hz,
                     const int *mult, int ntones, double T, int ny,
                     double freq_rtol, const char *const *where,
                     const char *T_where, dsn_intmodel **imp)
{
    /* "<position>: " of tone i / of T in the messages, when known */
#define AT(i) (where != NULL ? where[i] : ""), (where != NULL ? ": " : "")
#define AT_T (T_where != NULL ? " (" : ""), (T_where != NULL ? T_where : ""), \
             (T_where != NULL ? ")" : "")
    dsn_intmodel *im = NULL;
    int st = PZ_OK, i, j, k, o, s = 0, deg, nb = 0, worst = -1;
    double nyq, worst_rel = 0.0;
    *imp = NULL;
    if (freq_rtol <= 0.0) freq_rtol = 1e-6;
    if (!(T > 0.0) || !isfinite(T))
        return PZ_ERROR(c, PZ_ERR_INPUT, "design.T = %g s%s%s%s: the sample "
                        "time must be > 0 and finite", T, AT_T);
    if (ntones < 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "design.frequencies: at least one "
                        "design frequency is needed");
    if (ny < 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "design.sensors: at least one "
                        "sensor is needed");
    nyq = 0.5 / T;
    for (i = 0; i < ntones; i++) {
        if (!(freq_hz[i] > 0.0) || !isfinite(freq_hz[i]))
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s%sdesign.frequencies[%d] = "
                            "%g Hz: a design frequency must be > 0", AT(i), i,
                            freq_hz[i]);
        if (freq_hz[i] >= nyq)
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s%sdesign.frequencies[%d] = "
                            "%g Hz is at or above the Nyquist frequency %g Hz "
                            "of design.T = %g s%s%s%s: a shorter sample time, "
                            "or drop the tone", AT(i), i, freq_hz[i], nyq, T,
                            AT_T);
        for (j = 0; j < i; j++)
            if (freq_hz[j] == freq_hz[i])
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s%sdesign.frequencies[%d] = "
                                "%g Hz repeats design.frequencies[%d]: the "
                                "design model would be uncontrollable; give a "
                                "repeated tone once with design.multiplicity",
                                AT(i), i, freq_hz[i], j);
        if (mult != NULL && (mult[i] < 1 || mult[i] > 8))
            return PZ_ERROR(c, PZ_ERR_INPUT, "design.multiplicity[%d] = %d: "
                            "must be 1..8", i, mult[i]);
        s += 2 * (mult != NULL ? mult[i] : 1);
    }
    im = (dsn_intmodel *)pz_calloc(c, 1, sizeof(dsn_intmodel));
    if (im == NULL) return PZ_ERR_NOMEM;
    im->form = form;
    im->T = T;
    im->ntones = ntones;
    im->s = s;
    im->ny = ny;
    im->freq_hz = (double *)pz_malloc(c, (size_t)ntones, sizeof(double));
    im->mult = (int *)pz_malloc(c, (size_t)ntones, sizeof(int));
    im->delta = (double *)pz_calloc(c, (size_t)s + 1, sizeof(double));
    nb = form == DSN_IM_ROTATION ? ny * s / 2 : ny * ntones;
    im->blocks = (dsn_im_block *)pz_calloc(c, (size_t)nb,
                                           sizeof(dsn_im_block));
    if (im->freq_hz == NULL || im->mult == NULL || im->delta == NULL
        || im->blocks == NULL) { st = PZ_ERR_NOMEM; goto done; }
    im->nblocks = nb;
    for (i = 0; i < ntones; i++) {
        im->freq_hz[i] = freq_hz[i];
        im->mult[i] = mult != NULL ? mult[i] : 1;
    }
    /* delta(z) (2.3): delta[0] z^s + delta[1] z^{s-1} + ... */
    im->delta[0] = 1.0;
    deg = 0;
    for (i = 0; i < ntones; i++) {
        double c1 = -2.0 * cos(2.0 * M_PI * freq_hz[i] * T);
        for (k = 0; k < im->mult[i]; k++) {
            /* multiply by z^2 + c1 z + 1 */
            for (j = deg + 2; j >= 1; j--) {
                double v = im->delta[j];
                if (j >= 1) v += c1 * im->delta[j - 1];
                if (j >= 2) v += im->delta[j - 2];
                im->delta[j] = v;
            }
            deg += 2;
        }
    }
    if ((st = pz_mat_new(c, ny * s, ny * s, &im->Phi_a)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, ny * s, ny, &im->Gamma_a)) != PZ_OK) goto done;
    nb = 0;
    for (o = 0; o < ny; o++) {
        int b0 = o * s;
        if (form == DSN_IM_COMPANION) {
            /* (2.4): first column -delta_1..-delta_s, superdiagonal ones */
            for (k = 0; k < s; k++) {
                PZ_AT(im->Phi_a, b0 + k, b0) = -im->delta[k + 1];
                PZ_AT(im->Gamma_a, b0 + k, o) = -im->delta[k + 1];
                if (k + 1 < s) PZ_AT(im->Phi_a, b0 + k, b0 + k + 1) = 1.0;
            }
            for (i = 0; i < ntones; i++) {
                dsn_im_block *b = &im->blocks[nb++];
                b->freq_hz = freq_hz[i];
                b->theta = 2.0 * M_PI * freq_hz[i] * T;
                b->tone = i;
                b->section = 0;
                b->output = o;
                b->state0 = b0;
                b->nstates = s;
            }
        } else {
            int q = b0;
            for (i = 0; i < ntones; i++)
                for (k = 0; k < im->mult[i]; k++) {
                    dsn_im_block *b = &im->blocks[nb++];
                    double th = 2.0 * M_PI * freq_hz[i] * T;
                    b->freq_hz = freq_hz[i];
                    b->theta = th;
                    b->tone = i;
                    b->section = k;
                    b->output = o;
                    b->state0 = q;
                    b->nstates = 2;
                    /* R(theta) = [cos t, sin t; -sin t, cos t] */
                    PZ_AT(im->Phi_a, q, q) = cos(th);
                    PZ_AT(im->Phi_a, q, q + 1) = sin(th);
                    PZ_AT(im->Phi_a, q + 1, q) = -sin(th);
                    PZ_AT(im->Phi_a, q + 1, q + 1) = cos(th);
                    if (k == 0)
                        PZ_AT(im->Gamma_a, q + 1, o) = 1.0;  /* input [0;1] */
                    else
                        PZ_AT(im->Phi_a, q + 1, q - 2) = 1.0; /* cascade */
                    q += 2;
                }
        }
    }
    if ((st = check_eigs(c, im, freq_rtol, &worst, &worst_rel)) != PZ_OK)
        goto done;
    if (worst >= 0) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "design.frequencies[%d] = %g Hz: the "
                      "%s internal model's eigenvalues miss the tone (relative"
                      " error %.3g > %.3g) at design.T = %g s; use "
                      "design.internal_model: rotation or a longer T",
                      worst, freq_hz[worst],
                      form == DSN_IM_COMPANION ? "companion (2.4)" : "rotation",
                      worst_rel, freq_rtol, T);
        goto done;
    }
    *imp = im;
    im = NULL;
done:
    dsn_intmodel_free(c, &im);
    return st;
#undef AT
#undef AT_T
}

int dsn_design_model(pz_ctx *c, const pz_mat *Phi, const pz_mat *Gamma,
                     const pz_mat *C, const dsn_intmodel *im, pz_mat **Phi_d,
                     pz_mat **Gamma_d)
{
    int n = Phi->n, nu = Gamma->n, na = im->Phi_a->n, st;
    pz_mat *GC = NULL;
    *Phi_d = NULL;
    *Gamma_d = NULL;
    if (Phi->m != n || Gamma->m != n || C->n != n || C->m != im->ny)
        return PZ_ERROR(c, PZ_ERR_INPUT, "design model (2.7): sizes Phi "
                        "%dx%d, Gamma %dx%d, C %dx%d, %d internal-model "
                        "outputs do not match", Phi->m, n, Gamma->m, nu,
                        C->m, C->n, im->ny);
    if ((st = pz_mat_new(c, n + na, n + na, Phi_d)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, n + na, nu, Gamma_d)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 0, 0, im->Gamma_a, C, &GC)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, *Phi_d, 0, 0, Phi)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, *Phi_d, n, 0, GC)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, *Phi_d, n, n, im->Phi_a)) != PZ_OK)
        goto done;
    st = pz_mat_set_block(c, *Gamma_d, 0, 0, Gamma);
done:
    pz_mat_free(c, &GC);
    if (st != PZ_OK) {
        pz_mat_free(c, Phi_d);
        pz_mat_free(c, Gamma_d);
    }
    return st;
}
