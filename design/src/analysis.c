/* analysis.c: closed-loop poles, margins at the plant input, disturbance
 * responses and tone attenuation of a design (analysis.h).
 *
 * Sweep: 400 frequencies, logarithmic from min(0.1 Hz, 0.1 * lowest tone)
 * to 0.98 Nyquist, plus each design tone exactly and 4 points on either
 * side of it (relative offsets 1e-3 to 1e-2), so that the closed-loop notch
 * at every tone is resolved on the grid (and in freqresp.png); the margin crossings
 * found between grid points are refined by 50 bisection steps on the exact
 * loop transfer.  Crossings through a pole of the loop (the internal model
 * at the tones, |l| > 1e6) are not phase crossovers and are skipped.
 * Failure modes: an unstable nominal closed loop (PZ_ERR_NUMERIC).
 */
#include "design/analysis.h"

#include <complex.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>

#include "dsn_internal.h"

int dsn_closed_loop(pz_ctx *c, const pz_mat *Phi, const pz_mat *Gamma,
                    const pz_mat *Eps, const pz_mat *C, const pz_mat *F,
                    const dsn_controller *k, pz_mat **Acl, pz_mat **Bw,
                    pz_mat **Cw, pz_mat **Dw)
{
    int n = Phi->n, ns = k->Ac->n, nw = Eps->n, ny = C->m, st;
    pz_mat *T = NULL, *GC = NULL, *BcC = NULL;
    *Acl = *Bw = *Cw = *Dw = NULL;
    if ((st = pz_mat_new(c, n + ns, n + ns, Acl)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, n + ns, nw, Bw)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, ny, n + ns, Cw)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, ny, nw, Dw)) != PZ_OK) goto done;
    /* [Phi + Gamma Dc C, Gamma Cc; Bc C, Ac] */
    if ((st = dsn_mat_mul3(c, 0, Gamma, 0, k->Dc, 0, C, &T)) != PZ_OK)
        goto done;
    if ((st = pz_mat_axpy(c, 1.0, Phi, T)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, *Acl, 0, 0, T)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 0, 0, Gamma, k->Cc, &GC)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, *Acl, 0, n, GC)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 0, 0, k->Bc, C, &BcC)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, *Acl, n, 0, BcC)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, *Acl, n, n, k->Ac)) != PZ_OK) goto done;
    pz_mat_free(c, &T);
    /* Bw = [Eps + Gamma Dc F; Bc F] */
    if ((st = pz_mat_set_block(c, *Bw, 0, 0, Eps)) != PZ_OK) goto done;
    if (F != NULL) {
        pz_mat *T2 = NULL;
        if ((st = dsn_mat_mul3(c, 0, Gamma, 0, k->Dc, 0, F, &T)) != PZ_OK)
            goto done;
        if ((st = pz_mat_axpy(c, 1.0, Eps, T)) != PZ_OK) goto done;
        if ((st = pz_mat_set_block(c, *Bw, 0, 0, T)) != PZ_OK) goto done;
        if ((st = pz_mat_mul(c, 0, 0, k->Bc, F, &T2)) != PZ_OK) goto done;
        st = pz_mat_set_block(c, *Bw, n, 0, T2);
        pz_mat_free(c, &T2);
        if (st != PZ_OK) goto done;
        if ((st = pz_mat_copy(c, F, *Dw)) != PZ_OK) goto done;
    }
    st = pz_mat_set_block(c, *Cw, 0, 0, C);
done:
    pz_mat_free(c, &T);
    pz_mat_free(c, &GC);
    pz_mat_free(c, &BcC);
    if (st != PZ_OK) {
        pz_mat_free(c, Acl);
        pz_mat_free(c, Bw);
        pz_mat_free(c, Cw);
        pz_mat_free(c, Dw);
    }
    return st;
}

int dsn_freq_mag(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                 const pz_mat *Cm, const pz_mat *D, double T, double f,
                 double *mag)
{
    int p = Cm->m, m = B->n, i, st;
    double complex *G = NULL;
    double th = 2.0 * M_PI * f * T;
    if (A->m != A->n || B->m != A->n || Cm->n != A->n
        || (D != NULL && (D->m != p || D->n != m)))
        return PZ_ERROR(c, PZ_ERR_INPUT, "frequency response: sizes A %dx%d,"
                        " B %dx%d, C %dx%d do not match", A->m, A->n, B->m,
                        B->n, Cm->m, Cm->n);
    G = (double complex *)pz_malloc(c, (size_t)p * (size_t)m + 1,
                                    sizeof(double complex));
    if (G == NULL) return PZ_ERR_NOMEM;
    st = dsn_tf_eval(c, A, B, Cm, D, cos(th) + sin(th) * _Complex_I, G);
    if (st == PZ_OK)
        for (i = 0; i < p * m; i++) mag[i] = cabs(G[i]);
    pz_free(c, G);
    return st;
}

void dsn_analysis_free(pz_ctx *c, dsn_analysis **a)
{
    if (a == NULL || *a == NULL) return;
    pz_free(c, (*a)->dm_re);
    pz_free(c, (*a)->cl_re);
    pz_free(c, (*a)->margin);
    pz_free(c, (*a)->att);
    pz_free(c, (*a)->f);
    pz_free(c, (*a)->ol);
    pz_free(c, (*a)->cl);
    pz_free(c, *a);
    *a = NULL;
}

/* loop data at one frequency: l[i] (loop at a time, channel i) and
 * sigma_max(S - I/2) */
typedef struct loopctx {
    const pz_mat *Phi, *Gamma, *C;
    const dsn_controller *k;
    double T;
    int nu, ny;
    double complex *P, *K, *M, *S;
    lapack_int *ipiv;
} loopctx;

static int loop_eval(pz_ctx *c, loopctx *x, double f, double complex *l,
                     double *smax)
{
    int nu = x->nu, ny = x->ny, i, j, q, st;
    double th = 2.0 * M_PI * f * x->T;
    double complex z = cos(th) + sin(th) * _Complex_I;
    if ((st = dsn_tf_eval(c, x->Phi, x->Gamma, x->C, NULL, z, x->P))
        != PZ_OK)
        return st;
    st = dsn_tf_eval_quiet(c, x->k->Ac, x->k->Bc, x->k->Cc, x->k->Dc, z,
                           x->K);
    if (st == PZ_ERR_NUMERIC) {
        /* exactly on a controller pole (an internal-model tone): the loop
         * gain is infinite there */
        for (i = 0; i < nu; i++) l[i] = HUGE_VAL;
        if (smax) *smax = 0.5;
        return PZ_OK;
    }
    if (st != PZ_OK) return st;
    /* M = I + Lo = I - K P ; S = M^-1 */
    for (j = 0; j < nu; j++)
        for (i = 0; i < nu; i++) {
            double complex s = (i == j) ? 1.0 : 0.0;
            for (q = 0; q < ny; q++)
                s -= x->K[i + (size_t)q * nu] * x->P[q + (size_t)j * ny];
            x->M[i + (size_t)j * nu] = s;
            x->S[i + (size_t)j * nu] = (i == j) ? 1.0 : 0.0;
        }
    if (LAPACKE_zgesv(LAPACK_COL_MAJOR, nu, nu, x->M, nu, x->ipiv, x->S, nu)
        != 0) {
        /* I + Lo singular: a closed-loop pole on the unit circle here */
        for (i = 0; i < nu; i++) l[i] = -1.0;
        if (smax) *smax = HUGE_VAL;
        return PZ_OK;
    }
    for (i = 0; i < nu; i++) l[i] = 1.0 / x->S[i + (size_t)i * nu] - 1.0;
    if (smax) {
        for (i = 0; i < nu; i++) x->S[i + (size_t)i * nu] -= 0.5;
        if ((st = dsn_zsvd_minmax(c, nu, nu, x->S, smax, NULL)) != PZ_OK)
            return st;
    }
    return PZ_OK;
}

/* bisection on g(f) = sign change of Im l_ch (kind 0) or |l_ch| - 1
 * (kind 1) between fa and fb */
static int refine(pz_ctx *c, loopctx *x, int ch, int kind, double fa,
                  double fb, double *fz, double complex *lz,
                  double complex *lbuf)
{
    double ga, gm, fmid = fa;
    int it, st;
    if ((st = loop_eval(c, x, fa, lbuf, NULL)) != PZ_OK) return st;
    ga = kind == 0 ? cimag(lbuf[ch]) : cabs(lbuf[ch]) - 1.0;
    for (it = 0; it < 50; it++) {
        fmid = 0.5 * (fa + fb);
        if ((st = loop_eval(c, x, fmid, lbuf, NULL)) != PZ_OK) return st;
        gm = kind == 0 ? cimag(lbuf[ch]) : cabs(lbuf[ch]) - 1.0;
        if ((gm > 0.0) == (ga > 0.0)) { fa = fmid; ga = gm; }
        else fb = fmid;
    }
    *fz = fmid;
    *lz = lbuf[ch];
    return PZ_OK;
}

static int margins(pz_ctx *c, dsn_analysis *a, loopctx *x, const double *f,
                   int nf)
{
    int nu = x->nu, i, k, st = PZ_OK;
    double complex *lk = NULL, *lp = NULL, *lb = NULL;
    double smax;
    lk = (double complex *)pz_malloc(c, 3 * (size_t)nu,
                                     sizeof(double complex));
    if (lk == NULL) return PZ_ERR_NOMEM;
    lp = lk + nu;
    lb = lp + nu;
    for (i = 0; i < nu; i++) {
        dsn_margin *m = &a->margin[i];
        m->gm_up_db = HUGE_VAL;
        m->gm_low_db = -HUGE_VAL;
        m->pm_deg = HUGE_VAL;
        m->disk_alpha = HUGE_VAL;
        m->f_gm_up = m->f_gm_low = m->f_pm = m->f_disk = 0.0;
    }
    a->mimo_disk_alpha = HUGE_VAL;
    for (k = 0; k < nf; k++) {
        if ((st = loop_eval(c, x, f[k], lk, &smax)) != PZ_OK) goto done;
        if (smax > 0.0 && 1.0 / smax < a->mimo_disk_alpha)
            a->mimo_disk_alpha = 1.0 / smax;
        for (i = 0; i < nu; i++) {
            dsn_margin *m = &a->margin[i];
            double dm = 1.0 / cabs(1.0 / (1.0 + lk[i]) - 0.5);
            if (dm < m->disk_alpha) { m->disk_alpha = dm; m->f_disk = f[k]; }
            if (k == 0) continue;
            /* phase crossover: Im l changes sign with Re l < 0 */
            if ((cimag(lk[i]) > 0.0) != (cimag(lp[i]) > 0.0)
                && (creal(lk[i]) < 0.0 || creal(lp[i]) < 0.0)) {
                double fz;
                double complex lz;
                if ((st = refine(c, x, i, 0, f[k - 1], f[k], &fz, &lz, lb))
                    != PZ_OK)
                    goto done;
                if (isfinite(creal(lz)) && creal(lz) < 0.0
                    && cabs(lz) < 1e6 && cabs(lz) > 0.0) {
                    double g = -20.0 * log10(cabs(lz));
                    if (g > 0.0 && g < m->gm_up_db) {
                        m->gm_up_db = g; m->f_gm_up = fz;
                    }
                    if (g <= 0.0 && g > m->gm_low_db) {
                        m->gm_low_db = g; m->f_gm_low = fz;
                    }
                }
            }
            /* gain crossover: |l| = 1 */
            if ((cabs(lk[i]) > 1.0) != (cabs(lp[i]) > 1.0)) {
                double fz, pm;
                double complex lz;
                if ((st = refine(c, x, i, 1, f[k - 1], f[k], &fz, &lz, lb))
                    != PZ_OK)
                    goto done;
                pm = 180.0 / M_PI * carg(-lz);   /* angle to -1 */
                if (fabs(pm) < fabs(m->pm_deg)) { m->pm_deg = pm; m->f_pm = fz; }
            }
        }
        memcpy(lp, lk, sizeof(double complex) * (size_t)nu);
    }
    /* refine each disk-margin minimum between the neighbouring grid points
     * (golden section on max |1/(1 + l) - 1/2|) */
    for (i = 0; i < nu; i++) {
        dsn_margin *m = &a->margin[i];
        int kk;
        double lo = m->f_disk, hi = m->f_disk, x1, x2, g1, g2;
        const double gr = 0.5 * (sqrt(5.0) - 1.0);
        for (kk = 0; kk < nf; kk++)
            if (f[kk] == m->f_disk) {
                lo = f[kk > 0 ? kk - 1 : 0];
                hi = f[kk + 1 < nf ? kk + 1 : nf - 1];
            }
        x1 = hi - gr * (hi - lo);
        x2 = lo + gr * (hi - lo);
        if ((st = loop_eval(c, x, x1, lb, NULL)) != PZ_OK) goto done;
        g1 = cabs(1.0 / (1.0 + lb[i]) - 0.5);
        if ((st = loop_eval(c, x, x2, lb, NULL)) != PZ_OK) goto done;
        g2 = cabs(1.0 / (1.0 + lb[i]) - 0.5);
        for (kk = 0; kk < 80 && hi - lo > 1e-13 * hi; kk++) {
            if (g1 > g2) {
                hi = x2; x2 = x1; g2 = g1;
                x1 = hi - gr * (hi - lo);
                if ((st = loop_eval(c, x, x1, lb, NULL)) != PZ_OK) goto done;
                g1 = cabs(1.0 / (1.0 + lb[i]) - 0.5);
            } else {
                lo = x1; x1 = x2; g1 = g2;
                x2 = lo + gr * (hi - lo);
                if ((st = loop_eval(c, x, x2, lb, NULL)) != PZ_OK) goto done;
                g2 = cabs(1.0 / (1.0 + lb[i]) - 0.5);
            }
        }
        if (g1 > 0.0 && 1.0 / g1 < m->disk_alpha) {
            m->disk_alpha = 1.0 / g1;
            m->f_disk = x1;
        }
    }
    /* |S_ii - 1/2| <= sigma_max(S - I/2): the full-block margin is at most
     * each refined loop-at-a-time one */
    for (i = 0; i < nu; i++)
        if (a->margin[i].disk_alpha < a->mimo_disk_alpha)
            a->mimo_disk_alpha = a->margin[i].disk_alpha;
    for (i = 0; i < nu; i++) {
        dsn_margin *m = &a->margin[i];
        double al = m->disk_alpha;
        if (al < 2.0) {
            m->disk_gm_db = 20.0 * log10((1.0 + al / 2.0) / (1.0 - al / 2.0));
        } else {
            m->disk_gm_db = HUGE_VAL;
        }
        m->disk_pm_deg = 2.0 * atan(al / 2.0) * 180.0 / M_PI;
    }
done:
    pz_free(c, lk);
    return st;
}

/* points on either side of each tone on the sweep grid */
#define DSN_TONE_SIDE 4

static int cmp_double(const void *pa, const void *pb)
{
    double a = *(const double *)pa, b = *(const double *)pb;
    return (a > b) - (a < b);
}

/* greedy matching distance between two spectra of the same size */
static double spectra_distance(int n, const double *ar, const double *ai,
                               const double *br, const double *bi, int *used)
{
    int i, j;
    double worst = 0.0;
    for (j = 0; j < n; j++) used[j] = 0;
    for (i = 0; i < n; i++) {
        double best = HUGE_VAL;
        int jb = -1;
        for (j = 0; j < n; j++) {
            double d;
            if (used[j]) continue;
            d = hypot(ar[i] - br[j], ai[i] - bi[j]);
            if (d < best) { best = d; jb = j; }
        }
        if (jb >= 0) used[jb] = 1;
        if (best > worst) worst = best;
    }
    return worst;
}

int dsn_analysis_run(pz_ctx *c, const pz_mat *Phi, const pz_mat *Gamma,
                     const pz_mat *Eps, const pz_mat *C, const pz_mat *F,
                     const pz_mat *Phi_d, const pz_mat *Gamma_d,
                     const pz_mat *L, const pz_mat *Lest,
                     const dsn_controller *k, const double *freqs, int ntones,
                     double T, dsn_analysis **aout)
{
    dsn_analysis *a = NULL;
    pz_mat *Ad = NULL, *Acl = NULL, *Bw = NULL, *Cw = NULL, *Dw = NULL,
           *Ae = NULL, *IKC = NULL;
    loopctx lx;
    int st = PZ_OK, n = Phi->n, nd = Phi_d->n, ncl, ny = C->m, nw = Eps->n,
        nu = Gamma->n, i, j, q, *used = NULL;
    double *wr = NULL, *mag = NULL, fmin, fmax;
    memset(&lx, 0, sizeof(lx));
    *aout = NULL;
    a = (dsn_analysis *)pz_calloc(c, 1, sizeof(dsn_analysis));
    if (a == NULL) return PZ_ERR_NOMEM;
    a->T = T;
    /* design-model loop poles */
    if ((st = pz_mat_dup(c, Phi_d, &Ad)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 0, 0, -1.0, Gamma_d, L, 1.0, Ad)) != PZ_OK)
        goto done;
    a->nd = nd;
    a->dm_re = (double *)pz_malloc(c, 2 * (size_t)nd, sizeof(double));
    if (a->dm_re == NULL) { st = PZ_ERR_NOMEM; goto done; }
    a->dm_im = a->dm_re + nd;
    if ((st = dsn_eigvals(c, Ad, a->dm_re, a->dm_im)) != PZ_OK) goto done;
    for (i = 0; i < nd; i++) {
        double r = hypot(a->dm_re[i], a->dm_im[i]);
        if (r > a->rho_design) a->rho_design = r;
    }
    /* plant + controller */
    if ((st = dsn_closed_loop(c, Phi, Gamma, Eps, C, F, k, &Acl, &Bw, &Cw,
                              &Dw)) != PZ_OK)
        goto done;
    ncl = Acl->n;
    a->ncl = ncl;
    a->cl_re = (double *)pz_malloc(c, 2 * (size_t)ncl, sizeof(double));
    wr = (double *)pz_malloc(c, 4 * (size_t)ncl, sizeof(double));
    used = (int *)pz_malloc(c, (size_t)ncl, sizeof(int));
    if (a->cl_re == NULL || wr == NULL || used == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    a->cl_im = a->cl_re + ncl;
    if ((st = dsn_eigvals(c, Acl, a->cl_re, a->cl_im)) != PZ_OK) goto done;
    for (i = 0; i < ncl; i++) {
        double r = hypot(a->cl_re[i], a->cl_im[i]);
        if (r > a->rho_closed) a->rho_closed = r;
    }
    /* separation: eig(Acl) = eig(Phi_d - Gamma_d L) U eig(Phi (I - Lest C)) */
    if ((st = pz_mat_eye(c, n, &IKC)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 0, 0, -1.0, Lest, C, 1.0, IKC)) != PZ_OK)
        goto done;
    if ((st = pz_mat_mul(c, 0, 0, Phi, IKC, &Ae)) != PZ_OK) goto done;
    memcpy(wr, a->dm_re, sizeof(double) * (size_t)nd);
    memcpy(wr + ncl, a->dm_im, sizeof(double) * (size_t)nd);
    if (nd + n == ncl) {
        double *er = (double *)pz_malloc(c, 2 * (size_t)n + 1, sizeof(double));
        if (er == NULL) { st = PZ_ERR_NOMEM; goto done; }
        st = dsn_eigvals(c, Ae, er, er + n);
        if (st == PZ_OK) {
            for (i = 0; i < n; i++) {
                double r = hypot(er[i], er[n + i]);
                if (r > a->rho_estimator) a->rho_estimator = r;
                wr[nd + i] = er[i];
                wr[ncl + nd + i] = er[n + i];
            }
            a->separation_error = spectra_distance(ncl, a->cl_re, a->cl_im,
                                                   wr, wr + ncl, used);
        }
        pz_free(c, er);
        if (st != PZ_OK) goto done;
    }
    if (!(a->rho_closed < 1.0)) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "analysis: the closed loop of plant "
                      "and controller is not stable (spectral radius %.17g)",
                      a->rho_closed);
        goto done;
    }
    /* controller poles */
    {
        int ns = k->Ac->n;
        if ((st = dsn_eigvals(c, k->Ac, wr, wr + ns)) != PZ_OK) goto done;
        for (i = 0; i < ns; i++) {
            double r = hypot(wr[i], wr[ns + i]);
            if (r > a->rho_controller) a->rho_controller = r;
            if (r > 1.0 + 1e-9) a->ctrl_unstable++;
        }
    }
    /* sweep grid */
    fmin = 0.1;
    for (i = 0; i < ntones; i++)
        if (0.1 * freqs[i] < fmin) fmin = 0.1 * freqs[i];
    fmax = 0.98 * 0.5 / T;
    a->nf = 400 + ntones * (1 + 2 * DSN_TONE_SIDE);  /* log grid, tones */
    a->ny = ny;
    a->nw = nw;
    a->f = (double *)pz_malloc(c, (size_t)a->nf, sizeof(double));
    a->ol = (double *)pz_malloc(c, (size_t)a->nf * (size_t)(ny * nw),
                                sizeof(double));
    a->cl = (double *)pz_malloc(c, (size_t)a->nf * (size_t)(ny * nw),
                                sizeof(double));
    mag = (double *)pz_malloc(c, (size_t)(ny * nw) + 1, sizeof(double));
    if (a->f == NULL || a->ol == NULL || a->cl == NULL || mag == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (i = 0; i < 400; i++)
        a->f[i] = fmin * pow(fmax / fmin, (double)i / 399.0);
    /* each exact tone, and DSN_TONE_SIDE points on either side of it at
     * relative offsets 1e-3 .. 1e-2 (log spaced), so that the closed-loop
     * notch at the tone has its shape on the grid, not one point */
    q = 400;
    for (i = 0; i < ntones; i++) {
        a->f[q++] = freqs[i];
        for (j = 0; j < DSN_TONE_SIDE; j++) {
            double rel = 1e-3 * pow(10.0, (double)j / (DSN_TONE_SIDE - 1));
            a->f[q++] = freqs[i] * (1.0 - rel);
            if (freqs[i] * (1.0 + rel) < 0.5 / T)
                a->f[q++] = freqs[i] * (1.0 + rel);
        }
    }
    a->nf = q;
    qsort(a->f, (size_t)a->nf, sizeof(double), cmp_double);
    for (i = 0; i < a->nf; i++) {
        if ((st = dsn_freq_mag(c, Phi, Eps, C, F, T, a->f[i],
                               a->ol + (size_t)i * ny * nw)) != PZ_OK)
            goto done;
        if ((st = dsn_freq_mag(c, Acl, Bw, Cw, Dw, T, a->f[i],
                               a->cl + (size_t)i * ny * nw)) != PZ_OK)
            goto done;
    }
    /* tone attenuation */
    a->natt = ntones * ny * nw;
    a->att = (dsn_tone_att *)pz_calloc(c, (size_t)a->natt + 1,
                                       sizeof(dsn_tone_att));
    if (a->att == NULL) { st = PZ_ERR_NOMEM; goto done; }
    q = 0;
    pz_free(c, mag);
    mag = (double *)pz_malloc(c, 2 * (size_t)(ny * nw) + 1, sizeof(double));
    if (mag == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (i = 0; i < ntones; i++) {
        double *mo = mag, *mc = mag + ny * nw;
        if ((st = dsn_freq_mag(c, Phi, Eps, C, F, T, freqs[i], mo)) != PZ_OK)
            goto done;
        if ((st = dsn_freq_mag(c, Acl, Bw, Cw, Dw, T, freqs[i], mc)) != PZ_OK)
            goto done;
        for (j = 0; j < ny * nw; j++) {
            dsn_tone_att *t = &a->att[q++];
            t->freq_hz = freqs[i];
            t->sensor = j % ny;
            t->dist = j / ny;
            t->open_loop = mo[j];
            t->closed_loop = mc[j];
            t->ratio = mo[j] > 0.0 ? mc[j] / mo[j] : 0.0;
            if (t->ratio > a->max_ratio) a->max_ratio = t->ratio;
        }
    }
    a->natt = q;
    /* margins at the plant input */
    a->nu = nu;
    a->margin = (dsn_margin *)pz_calloc(c, (size_t)nu, sizeof(dsn_margin));
    lx.Phi = Phi; lx.Gamma = Gamma; lx.C = C; lx.k = k; lx.T = T;
    lx.nu = nu; lx.ny = ny;
    lx.P = (double complex *)pz_malloc(c, (size_t)(ny * nu + 2 * nu * nu
                                                   + nu * ny) + 1,
                                       sizeof(double complex));
    lx.ipiv = (lapack_int *)pz_malloc(c, (size_t)nu + 1, sizeof(lapack_int));
    if (a->margin == NULL || lx.P == NULL || lx.ipiv == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    lx.K = lx.P + ny * nu;
    lx.M = lx.K + nu * ny;
    lx.S = lx.M + nu * nu;
    if ((st = margins(c, a, &lx, a->f, a->nf)) != PZ_OK) goto done;
    *aout = a;
    a = NULL;
done:
    dsn_analysis_free(c, &a);
    pz_mat_free(c, &Ad); pz_mat_free(c, &Acl); pz_mat_free(c, &Bw);
    pz_mat_free(c, &Cw); pz_mat_free(c, &Dw); pz_mat_free(c, &Ae);
    pz_mat_free(c, &IKC);
    pz_free(c, wr); pz_free(c, used); pz_free(c, mag);
    pz_free(c, lx.P); pz_free(c, lx.ipiv);
    return st;
}

/* ---- YAML ------------------------------------------------------------- */

#define Y(expr) do { if ((st = (expr)) != PZ_OK) goto done; } while (0)

static int push_real(pz_ctx *c, pz_ynode *seq, double v)
{
    pz_ynode *x = isfinite(v) ? pz_ynode_new_real(c, v)
                              : pz_ynode_new_str(c, v > 0 ? ".inf" : "-.inf");
    if (x == NULL) return PZ_ERR_NOMEM;
    return pz_yseq_push(c, seq, x);
}

static int set_real(pz_ctx *c, pz_ynode *map, const char *key, double v)
{
    if (isfinite(v)) return pz_ymap_set_real(c, map, key, v);
    return pz_ymap_set_str(c, map, key, v > 0 ? ".inf" : "-.inf");
}

static int poles_node(pz_ctx *c, int n, const double *re, const double *im,
                      double T, pz_ynode **out)
{
    pz_ynode *seq = pz_ynode_new_seq(c), *p = NULL;
    int i, st = PZ_OK;
    *out = NULL;
    if (seq == NULL) return PZ_ERR_NOMEM;
    for (i = 0; i < n; i++) {
        double r = hypot(re[i], im[i]);
        p = pz_ynode_new_map(c);
        if (p == NULL) { st = PZ_ERR_NOMEM; goto done; }
        Y(pz_ymap_set_real(c, p, "re", re[i]));
        Y(pz_ymap_set_real(c, p, "im", im[i]));
        Y(pz_ymap_set_real(c, p, "abs", r));
        Y(pz_ymap_set_real(c, p, "freq_hz",
                           fabs(atan2(im[i], re[i])) / (2.0 * M_PI * T)));
        st = pz_yseq_push(c, seq, p);
        p = NULL;
        if (st != PZ_OK) goto done;
    }
    *out = seq;
    seq = NULL;
done:
    pz_ynode_free(c, p);
    pz_ynode_free(c, seq);
    return st;
}

int dsn_analysis_yaml(pz_ctx *c, const dsn_analysis *a, pz_ynode **out)
{
    pz_ynode *root = pz_ynode_new_map(c), *x = NULL, *s = NULL;
    int st = PZ_OK, i, j;
    *out = NULL;
    if (root == NULL) return PZ_ERR_NOMEM;
    Y(pz_ymap_set_real(c, root, "T", a->T));
    Y(pz_ymap_set_real(c, root, "closed_loop.spectral_radius_design_model",
                       a->rho_design));
    Y(pz_ymap_set_real(c, root, "closed_loop.spectral_radius", a->rho_closed));
    Y(pz_ymap_set_real(c, root, "closed_loop.spectral_radius_estimator",
                       a->rho_estimator));
    Y(pz_ymap_set_real(c, root, "closed_loop.separation_error",
                       a->separation_error));
    Y(pz_ymap_set_real(c, root, "closed_loop.controller_spectral_radius",
                       a->rho_controller));
    Y(pz_ymap_set_int(c, root, "closed_loop.controller_unstable_poles",
                      a->ctrl_unstable));
    Y(poles_node(c, a->nd, a->dm_re, a->dm_im, a->T, &x));
    Y(pz_ymap_set_at(c, root, "closed_loop.poles_design_model", x));
    x = NULL;
    Y(poles_node(c, a->ncl, a->cl_re, a->cl_im, a->T, &x));
    Y(pz_ymap_set_at(c, root, "closed_loop.poles", x));
    x = NULL;
    /* margins */
    s = pz_ynode_new_seq(c);
    if (s == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (i = 0; i < a->nu; i++) {
        const dsn_margin *m = &a->margin[i];
        x = pz_ynode_new_map(c);
        if (x == NULL) { st = PZ_ERR_NOMEM; goto done; }
        Y(pz_ymap_set_int(c, x, "input", i + 1));
        Y(set_real(c, x, "gain_margin_up_db", m->gm_up_db));
        Y(pz_ymap_set_real(c, x, "gain_margin_up_freq_hz", m->f_gm_up));
        Y(set_real(c, x, "gain_margin_down_db", m->gm_low_db));
        Y(pz_ymap_set_real(c, x, "gain_margin_down_freq_hz", m->f_gm_low));
        Y(set_real(c, x, "phase_margin_deg", m->pm_deg));
        Y(pz_ymap_set_real(c, x, "phase_margin_freq_hz", m->f_pm));
        Y(set_real(c, x, "disk_margin_alpha", m->disk_alpha));
        Y(set_real(c, x, "disk_margin_gain_db", m->disk_gm_db));
        Y(set_real(c, x, "disk_margin_phase_deg", m->disk_pm_deg));
        Y(pz_ymap_set_real(c, x, "disk_margin_freq_hz", m->f_disk));
        st = pz_yseq_push(c, s, x);
        x = NULL;
        if (st != PZ_OK) goto done;
    }
    Y(pz_ymap_set_at(c, root, "margins.plant_input", s));
    s = NULL;
    Y(set_real(c, root, "margins.multiloop_disk_alpha", a->mimo_disk_alpha));
    /* attenuation */
    s = pz_ynode_new_seq(c);
    if (s == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (i = 0; i < a->natt; i++) {
        const dsn_tone_att *t = &a->att[i];
        x = pz_ynode_new_map(c);
        if (x == NULL) { st = PZ_ERR_NOMEM; goto done; }
        Y(pz_ymap_set_real(c, x, "freq_hz", t->freq_hz));
        Y(pz_ymap_set_int(c, x, "sensor", t->sensor + 1));
        Y(pz_ymap_set_int(c, x, "disturbance", t->dist + 1));
        Y(pz_ymap_set_real(c, x, "open_loop", t->open_loop));
        Y(pz_ymap_set_real(c, x, "closed_loop", t->closed_loop));
        Y(pz_ymap_set_real(c, x, "ratio", t->ratio));
        st = pz_yseq_push(c, s, x);
        x = NULL;
        if (st != PZ_OK) goto done;
    }
    Y(pz_ymap_set_at(c, root, "attenuation", s));
    s = NULL;
    Y(pz_ymap_set_real(c, root, "attenuation_max_ratio", a->max_ratio));
    /* frequency responses: f, then |G| per (sensor, disturbance) */
    Y(pz_ymap_set_reals(c, root, "frequency_response.freq_hz", a->f, a->nf));
    for (j = 0; j < a->ny * a->nw; j++) {
        char key[96];
        pz_ynode *so = pz_ynode_new_seq(c), *sc = pz_ynode_new_seq(c);
        if (so == NULL || sc == NULL) {
            pz_ynode_free(c, so);
            pz_ynode_free(c, sc);
            st = PZ_ERR_NOMEM;
            goto done;
        }
        for (i = 0; i < a->nf && st == PZ_OK; i++) {
            st = push_real(c, so, a->ol[(size_t)i * a->ny * a->nw + j]);
            if (st == PZ_OK)
                st = push_real(c, sc, a->cl[(size_t)i * a->ny * a->nw + j]);
        }
        snprintf(key, sizeof(key), "frequency_response.y%d_w%d.open_loop",
                 j % a->ny + 1, j / a->ny + 1);
        if (st == PZ_OK) st = pz_ymap_set_at(c, root, key, so);
        else pz_ynode_free(c, so);
        snprintf(key, sizeof(key), "frequency_response.y%d_w%d.closed_loop",
                 j % a->ny + 1, j / a->ny + 1);
        if (st == PZ_OK) st = pz_ymap_set_at(c, root, key, sc);
        else pz_ynode_free(c, sc);
        if (st != PZ_OK) goto done;
    }
    *out = root;
    root = NULL;
done:
    pz_ynode_free(c, x);
    pz_ynode_free(c, s);
    pz_ynode_free(c, root);
    return st;
}
