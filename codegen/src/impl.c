/* impl.c: normalized tables, fixed-point quantization, word-length checks,
 * and the host emulation of the generated arithmetic.
 *
 * Normalized signals (docs/codegen.md "Q formats"): y as a fraction of the
 * ADC full scale y_fs, u as a fraction of the DAC full scale u_fs (the
 * amplifier gain Ku = amp_gain u_fs patch volts per unit is folded in), the
 * state z_i as a fraction of its power-of-two scale S_i.  Delta form per
 * block (FIXEDPOINT.md step 3): z_i <- z_i + a_i . zsrc + b_i . y + g_i . du.
 *
 * Fixed point, row i, groups A (states), B (y), G (du = u_app - u_lin):
 *   q = round(coef 2^f_g), |q| <= 2^(coef_bits-1) - 1,
 *   f_g = min(floor(log2((2^(cb-1)-1) / max|coef_g|)), F_cap),
 *   F_cap = floor(log2(2^62 / sum_g sum_j |coef_gj| X_g)),
 *   X_A = X_B = 2^(sb-1) (|x|, |y| <= 2^(sb-1)), X_G = 2^sb (du clipped),
 *   acc_g = sum_j q_gj x_j (int64), tot = sum_g acc_g 2^(F - f_g),
 *   F = max_g f_g, d = (tot + 2^(F-1)) >> F (round half up, one rounding),
 *   x_i = sat(x_i + d, +-(2^(sb-1) - 1)).
 * Scaling and overflow: every partial sum of a row is bounded by
 * sum_g sum_j |q_gj| X_g 2^(F-f_g) + 2^(F-1) <= 2^62.5 < 2^63 (checked
 * here, stated in the generated header; the emulator checks every partial
 * sum with overflow builtins).
 */
#include <math.h>
#include <string.h>

#include "codegen/cg.h"
#include "cg_internal.h"

void cg_impl_free(pz_ctx *c, cg_impl **pim)
{
    cg_impl *im;
    if (!pim || !*pim)
        return;
    im = *pim;
    pz_free(c, im->bstart);
    pz_free(c, im->bkind);
    pz_free(c, im->bunstable);
    pz_free(c, im->S);
    pz_free(c, im->a);
    pz_free(c, im->b);
    pz_free(c, im->bs);
    pz_free(c, im->qs);
    pz_free(c, im->fs);
    pz_free(c, im->g);
    pz_free(c, im->cm);
    pz_free(c, im->dm);
    pz_free(c, im->qa);
    pz_free(c, im->qb);
    pz_free(c, im->qg);
    pz_free(c, im->qc);
    pz_free(c, im->qd);
    pz_free(c, im->fa);
    pz_free(c, im->fb);
    pz_free(c, im->fg);
    pz_free(c, im->F);
    pz_free(c, im->fc);
    pz_free(c, im->fd);
    pz_free(c, im->Fu);
    pz_free(c, im->ynoise);
    pz_free(c, im->yround);
    pz_free(c, im->theta_q);
    PZ_FREE(c, pim);
}

/* Quantize one row of up to three groups (coefficient arrays co[g] of
 * length len[g], input bounds X[g]) to coef_bits; exponents f[g], row F.
 * Returns the partial-sum bound through *bound, or PZ_ERR_INPUT when a
 * coefficient does not fit. */
static int quant_row(pz_ctx *c, int cb, int ngrp, const double *const *co,
                     const int *len, const double *X, const double *qmaxg,
                     int64_t *const *q, int *f, int *F, double *bound,
                     const char *what, int row)
{
    double L = 0.0, qmax = ldexp(1.0, cb - 1) - 1.0;
    int g, j, fcap, Fr = 0, present = 0;
    for (g = 0; g < ngrp; g++)
        for (j = 0; j < len[g]; j++)
            L += fabs(co[g][j]) * X[g];
    fcap = L > 0.0 ? (int)floor(log2(ldexp(1.0, 62) / L)) : 62;
    if (fcap > 62)
        fcap = 62;
    for (;;) {
        double bnd = 0.0;
        Fr = 0;
        present = 0;
        for (g = 0; g < ngrp; g++) {
            double M = 0.0;
            for (j = 0; j < len[g]; j++)
                if (fabs(co[g][j]) > M)
                    M = fabs(co[g][j]);
            if (M == 0.0) {
                f[g] = 0;
                for (j = 0; j < len[g]; j++)
                    q[g][j] = 0;
                continue;
            }
            qmax = qmaxg && qmaxg[g] > 0.0 ? qmaxg[g] : ldexp(1.0, cb - 1) - 1.0;
            f[g] = (int)floor(log2(qmax / M));
            while (ldexp(M, f[g]) > qmax)
                f[g]--;
            if (f[g] > fcap)
                f[g] = fcap;
            if (f[g] < 0)
                return PZ_ERROR(c, PZ_ERR_INPUT, "codegen.coef_bits = %d is "
                                "too short: %s row %d has a coefficient %.6g"
                                " (in Q units) that does not fit", cb, what,
                                row + 1, M);
            for (j = 0; j < len[g]; j++)
                q[g][j] = (int64_t)llround(ldexp(co[g][j], f[g]));
            if (!present || f[g] > Fr)
                Fr = f[g];
            present = 1;
        }
        if (ngrp == 4) {
            /* groups 1 (b) and 3 (bs) share one exponent, so that the step
             * selects a coefficient row and nothing else (the hold) */
            int p1 = 0, p3 = 0;
            for (j = 0; j < len[1]; j++)
                p1 = p1 || co[1][j] != 0.0;
            for (j = 0; j < len[3]; j++)
                p3 = p3 || co[3][j] != 0.0;
            if (p1 && p3 && f[1] != f[3]) {
                int fm = f[1] < f[3] ? f[1] : f[3];
                f[1] = f[3] = fm;
                for (j = 0; j < len[1]; j++)
                    q[1][j] = (int64_t)llround(ldexp(co[1][j], fm));
                for (j = 0; j < len[3]; j++)
                    q[3][j] = (int64_t)llround(ldexp(co[3][j], fm));
                Fr = 0;
                for (g = 0; g < ngrp; g++) {
                    int pg = 0;
                    for (j = 0; j < len[g]; j++)
                        pg = pg || co[g][j] != 0.0;
                    if (pg && f[g] > Fr)
                        Fr = f[g];
                }
            } else if (p1 && !p3)
                f[3] = f[1];
            else if (p3 && !p1)
                f[1] = f[3];
        }
        if (!present) {
            *F = 1;
            *bound = 0.0;
            return PZ_OK;
        }
        if (Fr < 1)
            Fr = 1;
        for (g = 0; g < ngrp; g++)
            for (j = 0; j < len[g]; j++)
                bnd += fabs((double)q[g][j]) * X[g] * ldexp(1.0, Fr - f[g]);
        bnd += ldexp(1.0, Fr - 1);
        if (bnd <= ldexp(1.0, 62) * 1.41) {
            *F = Fr;
            *bound = bnd;
            return PZ_OK;
        }
        fcap--;
        if (fcap < 0)
            return PZ_ERR_INTERNAL;
    }
}

/* The effective normalized controller in standard form from the tables
 * (quantized when qz): zn+ = Ae zn + Be yn + Ge dun, un = Ce zn + De yn;
 * the magic-circle row 2 uses the new z1. */
static int effective(pz_ctx *c, const cg_impl *im, int qz, pz_mat **Ae,
                     pz_mat **Be, pz_mat **Ce, pz_mat **De)
{
    int nz = im->nz, ny = im->ny, nu = im->nu, k, i, j, st;
    if ((st = pz_mat_new(c, nz, nz, Ae)) || (st = pz_mat_new(c, nz, ny, Be))
        || (st = pz_mat_new(c, nu, nz, Ce)) || (st = pz_mat_new(c, nu, ny, De)))
        return st;
#define COEF(arr, qarr, f, idx, row) \
    (qz ? ldexp((double)im->qarr[idx], -im->f[row]) : im->arr[idx])
    for (k = 0; k < im->nblk; k++) {
        int i0 = im->bstart[k], sz = im->bstart[k + 1] - i0, r, am = im->amax;
        double ar[CG_MAX_BLOCK][CG_MAX_BLOCK];
        for (r = 0; r < sz; r++) {
            i = i0 + r;
            for (j = 0; j < sz; j++)
                ar[r][j] = COEF(a, qa, fa, (size_t)i * am + j, i);
        }
        for (r = 0; r < sz; r++) {
            i = i0 + r;
            PZ_AT(*Ae, i, i) = 1.0;
            for (j = 0; j < sz; j++)
                PZ_AT(*Ae, i, i0 + j) += ar[r][j];
            for (j = 0; j < ny; j++)
                PZ_AT(*Be, i, j) = COEF(b, qb, fb, (size_t)i * ny + j, i);
        }
        if (im->bkind[k] == CG_BLK_RESONATOR) {
            /* row 2: z2 + a21 z1' with z1' = row 1's new value */
            double a21 = ar[1][0];
            for (j = 0; j < nz; j++)
                PZ_AT(*Ae, i0 + 1, j) += a21 * (PZ_AT(*Ae, i0, j)
                                                - (j == i0 ? 1.0 : 0.0));
            for (j = 0; j < ny; j++)
                PZ_AT(*Be, i0 + 1, j) += a21 * PZ_AT(*Be, i0, j);
        }
    }
    for (i = 0; i < nu; i++) {
        for (j = 0; j < nz; j++)
            PZ_AT(*Ce, i, j) = COEF(cm, qc, fc, (size_t)i * nz + j, i);
        for (j = 0; j < ny; j++)
            PZ_AT(*De, i, j) = COEF(dm, qd, fd, (size_t)i * ny + j, i);
    }
#undef COEF
    return PZ_OK;
}

int cg_impl_build(pz_ctx *c, const cg_real *r, const cg_scale *s,
                  const cg_plant *p, const cg_hw *hw, int numeric,
                  int coef_bits, int state_bits, cg_impl **out)
{
    return cg_impl_build_ex(c, r, s, p, hw, numeric, coef_bits, state_bits,
                            0, out);
}

int cg_impl_build_ex(pz_ctx *c, const cg_real *r, const cg_scale *s,
                     const cg_plant *p, const cg_hw *hw, int numeric,
                     int coef_bits, int state_bits, int force,
                     cg_impl **out)
{
    cg_impl *im = NULL;
    pz_mat *Ae = NULL, *Be = NULL, *Ce = NULL, *De = NULL, *Acl = NULL;
    pz_mat *Q = NULL, *P = NULL;
    int st, nz = r->nz, ny = r->ny, nu = r->nu, k, i, j, m;
    double Ku, big = 0.0;

    *out = NULL;
    if (numeric != CG_NUM_DOUBLE && numeric != CG_NUM_FLOAT
        && numeric != CG_NUM_FIXED)
        return PZ_ERROR(c, PZ_ERR_INPUT, "codegen.numeric: unknown value %d",
                        numeric);
    if (numeric == CG_NUM_FIXED && ((coef_bits != 16 && coef_bits != 32)
                                    || (state_bits != 16 && state_bits != 32)))
        return PZ_ERROR(c, PZ_ERR_INPUT, "codegen.coef_bits = %d, "
                        "codegen.state_bits = %d: each must be 16 or 32",
                        coef_bits, state_bits);
    if (!(hw->u_fs > 0.0) || !(hw->amp_gain > 0.0) || !(hw->amp_limit > 0.0)
        || !(hw->y_fs > 0.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "hardware: dac.range %g, "
                        "amplifier.gain %g, amplifier.limit %g, adc.range %g"
                        " must be positive", hw->u_fs, hw->amp_gain,
                        hw->amp_limit, hw->y_fs);
    if (s->nz != nz)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "scale does not fit");
    im = pz_calloc(c, 1, sizeof *im);
    if (!im)
        return PZ_ERR_NOMEM;
    im->numeric = numeric;
    im->coef_bits = numeric == CG_NUM_FIXED ? coef_bits : 0;
    im->state_bits = numeric == CG_NUM_FIXED ? state_bits : 0;
    im->nz = nz;
    im->ny = ny;
    im->nu = nu;
    im->nblk = r->nblk;
    st = PZ_ERR_NOMEM;
#define ALLOC(f, n, T) if (!(im->f = pz_calloc(c, (size_t)(n) + 1, sizeof(T)))) goto done
    ALLOC(bstart, r->nblk + 1, int);
    ALLOC(bkind, r->nblk, int);
    ALLOC(bunstable, r->nblk, int);
    ALLOC(S, nz, double);
    ALLOC(a, CG_MAX_BLOCK * nz, double);
    ALLOC(b, nz * ny, double);
    ALLOC(bs, nz * ny, double);
    ALLOC(qs, nz * ny, int64_t);
    ALLOC(fs, nz, int);
    ALLOC(g, nz * nu, double);
    ALLOC(cm, nu * nz, double);
    ALLOC(dm, nu * ny, double);
    ALLOC(qa, CG_MAX_BLOCK * nz, int64_t);
    ALLOC(qb, nz * ny, int64_t);
    ALLOC(qg, nz * nu, int64_t);
    ALLOC(qc, nu * nz, int64_t);
    ALLOC(qd, nu * ny, int64_t);
    ALLOC(fa, nz, int);
    ALLOC(fb, nz, int);
    ALLOC(fg, nz, int);
    ALLOC(F, nz, int);
    ALLOC(fc, nu, int);
    ALLOC(fd, nu, int);
    ALLOC(Fu, nu, int);
    ALLOC(ynoise, ny, double);
    ALLOC(yround, ny, double);
    ALLOC(theta_q, r->nblk, double);
#undef ALLOC
    memcpy(im->bstart, r->bstart, (size_t)(r->nblk + 1) * sizeof(int));
    memcpy(im->bkind, r->bkind, (size_t)r->nblk * sizeof(int));
    memcpy(im->bunstable, r->bunstable, (size_t)r->nblk * sizeof(int));
    memcpy(im->S, s->S, (size_t)nz * sizeof(double));
    im->amax = 2;
    for (k = 0; k < r->nblk; k++)
        if (r->bstart[k + 1] - r->bstart[k] > im->amax)
            im->amax = r->bstart[k + 1] - r->bstart[k];
    Ku = hw->amp_gain * hw->u_fs;
    im->ulim = hw->amp_limit / Ku < 1.0 ? hw->amp_limit / Ku : 1.0;

    /* normalized tables */
    for (k = 0; k < r->nblk; k++) {
        int i0 = r->bstart[k], sz = r->bstart[k + 1] - i0, am = im->amax, rr, jj;
        if (r->bkind[k] != CG_BLK_RESONATOR) {
            /* delta form: A_blk - I, scaled by S_j / S_i */
            for (rr = 0; rr < sz; rr++)
                for (jj = 0; jj < sz; jj++)
                    im->a[(size_t)(i0 + rr) * am + jj] =
                        (PZ_AT(r->A, i0 + rr, i0 + jj) - (rr == jj ? 1.0 : 0.0))
                        * s->S[i0 + jj] / s->S[i0 + rr];
        } else {
            im->a[(size_t)i0 * am + 1] = r->e[k];
            im->a[(size_t)(i0 + 1) * am] = -r->e[k];
        }
        for (i = i0; i < r->bstart[k + 1]; i++) {
            for (j = 0; j < ny; j++) {
                im->b[(size_t)i * ny + j] = PZ_AT(r->B, i, j) * hw->y_fs / s->S[i];
                im->bs[(size_t)i * ny + j] = PZ_AT(r->Bsat, i, j) * hw->y_fs / s->S[i];
            }
            for (j = 0; j < nu; j++)
                im->g[(size_t)i * nu + j] = PZ_AT(r->G, i, j) * Ku / s->S[i];
        }
        if (r->bkind[k] == CG_BLK_RESONATOR) {
            /* effective B row 2 = p2 - e p1, so p2 = beta2 + e beta1 */
            for (j = 0; j < ny; j++) {
                im->b[(size_t)(i0 + 1) * ny + j] += r->e[k] * im->b[(size_t)i0 * ny + j];
                im->bs[(size_t)(i0 + 1) * ny + j] += r->e[k] * im->bs[(size_t)i0 * ny + j];
            }
            for (j = 0; j < nu; j++)
                im->g[(size_t)(i0 + 1) * nu + j] += r->e[k] * im->g[(size_t)i0 * nu + j];
        }
    }
    for (m = 0; m < nu; m++) {
        for (j = 0; j < nz; j++)
            im->cm[(size_t)m * nz + j] = PZ_AT(r->C, m, j) * s->S[j] / Ku;
        for (j = 0; j < ny; j++)
            im->dm[(size_t)m * ny + j] = PZ_AT(r->D, m, j) * hw->y_fs / Ku;
    }

    if (numeric == CG_NUM_FIXED) {
        int sb = state_bits;
        double XA = ldexp(1.0, sb - 1), XG = ldexp(1.0, sb);
        int *rkind = pz_calloc(c, (size_t)nz + 1, sizeof(int));
        if (!rkind) {
            st = PZ_ERR_NOMEM;
            goto done;
        }
        for (k = 0; k < r->nblk; k++)
            for (i = r->bstart[k]; i < r->bstart[k + 1]; i++)
                rkind[i] = r->bkind[k];
        im->esplit = coef_bits == 16 ? 15 : 0;
        im->xmax = ((int64_t)1 << (sb - 1)) - 1;
        im->ulimq = (int64_t)floor(im->ulim * (double)im->xmax);
        for (i = 0; i < nz; i++) {
            const double *co[4];
            int len[4], f[4];
            double X[4], bnd;
            int64_t *q[4];
            co[0] = im->a + (size_t)i * im->amax; len[0] = im->amax; X[0] = XA;
            q[0] = im->qa + (size_t)i * im->amax;
            co[1] = im->b + (size_t)i * ny; len[1] = ny; X[1] = XA;
            q[1] = im->qb + (size_t)i * ny;
            co[2] = im->g + (size_t)i * nu; len[2] = nu; X[2] = XG;
            q[2] = im->qg + (size_t)i * nu;
            co[3] = im->bs + (size_t)i * ny; len[3] = ny; X[3] = XA;
            q[3] = im->qs + (size_t)i * ny;
            {
                /* a resonator's e is stored split, e_hi 2^esplit + e_lo */
                double qm[4] = {0.0, 0.0, 0.0, 0.0};
                if (rkind[i] == CG_BLK_RESONATOR)
                    qm[0] = ldexp(1.0, coef_bits - 1 + im->esplit) - 1.0;
                if ((st = quant_row(c, coef_bits, 4, co, len, X, qm, q, f,
                                    &im->F[i], &bnd, "state", i))) {
                    pz_free(c, rkind);
                    goto done;
                }
            }
            im->fa[i] = f[0];
            im->fb[i] = f[1];
            im->fg[i] = f[2];
            im->fs[i] = f[3];
            if (bnd > big)
                big = bnd;
        }
        for (m = 0; m < nu; m++) {
            const double *co[2];
            int len[2], f[2];
            double X[2], bnd;
            int64_t *q[2];
            co[0] = im->cm + (size_t)m * nz; len[0] = nz; X[0] = XA;
            q[0] = im->qc + (size_t)m * nz;
            co[1] = im->dm + (size_t)m * ny; len[1] = ny; X[1] = XA;
            q[1] = im->qd + (size_t)m * ny;
            if ((st = quant_row(c, coef_bits, 2, co, len, X, NULL, q, f,
                                &im->Fu[m], &bnd, "output", m))) {
                pz_free(c, rkind);
                goto done;
            }
            im->fc[m] = f[0];
            im->fd[m] = f[1];
            if (bnd > big)
                big = bnd;
        }
        im->acc_bound = big;
        pz_free(c, rkind);
        /* resonators: one exponent for both rows, so that q21 = -q12 and
         * the determinant of the quantized block is exactly 1 */
        for (k = 0; k < r->nblk; k++) {
            int i0 = r->bstart[k], f0, rr, jj;
            int64_t qe;
            if (r->bkind[k] != CG_BLK_RESONATOR)
                continue;
            f0 = im->fa[i0] < im->fa[i0 + 1] ? im->fa[i0] : im->fa[i0 + 1];
            qe = (int64_t)llround(ldexp(r->e[k], f0));
            for (rr = 0; rr < 2; rr++) {
                int ii = i0 + rr, Fr = f0;
                double mb = 0.0, mg = 0.0;
                im->fa[ii] = f0;
                for (jj = 0; jj < ny; jj++)
                    mb = fmax(mb, fabs(im->b[(size_t)ii * ny + jj]));
                for (jj = 0; jj < nu; jj++)
                    mg = fmax(mg, fabs(im->g[(size_t)ii * nu + jj]));
                if (mb > 0.0 && im->fb[ii] > Fr)
                    Fr = im->fb[ii];
                if (mg > 0.0 && im->fg[ii] > Fr)
                    Fr = im->fg[ii];
                {
                    double ms = 0.0;
                    for (jj = 0; jj < ny; jj++)
                        ms = fmax(ms, fabs(im->bs[(size_t)ii * ny + jj]));
                    if (ms > 0.0 && im->fs[ii] > Fr)
                        Fr = im->fs[ii];
                }
                im->F[ii] = Fr < 1 ? 1 : Fr;
            }
            for (jj = 0; jj < im->amax; jj++)
                im->qa[(size_t)i0 * im->amax + jj] = im->qa[(size_t)(i0 + 1) * im->amax + jj] = 0;
            im->qa[(size_t)i0 * im->amax + 1] = qe;
            im->qa[(size_t)(i0 + 1) * im->amax] = -qe;
            im->theta_q[k] = 2.0 * asin(0.5 * ldexp((double)qe, -f0));
        }
    } else {
        for (k = 0; k < r->nblk; k++)
            if (r->bkind[k] == CG_BLK_RESONATOR) {
                double e = r->e[k];
                if (numeric == CG_NUM_FLOAT)
                    e = (double)(float)e;
                im->theta_q[k] = 2.0 * asin(0.5 * e);
            }
    }

    /* stability margin: exact tables vs quantized ones */
    if (p) {
        if ((st = effective(c, im, 0, &Ae, &Be, &Ce, &De))
            || (st = cg_cl_build(c, p, Ku, hw->y_fs, Ae, Be, Ce, De, &Acl))
            || (st = cg_spectral_radius(c, Acl, &im->rho_d)))
            goto done;
        pz_mat_free(c, &Ae);
        pz_mat_free(c, &Be);
        pz_mat_free(c, &Ce);
        pz_mat_free(c, &De);
        pz_mat_free(c, &Acl);
        if ((st = effective(c, im, numeric == CG_NUM_FIXED, &Ae, &Be, &Ce, &De))
            || (st = cg_cl_build(c, p, Ku, hw->y_fs, Ae, Be, Ce, De, &Acl))
            || (st = cg_spectral_radius(c, Acl, &im->rho_q)))
            goto done;
        if (!force && !(1.0 - im->rho_q >= 0.5 * (1.0 - im->rho_d))) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "codegen.coef_bits = %d is too "
                          "short: the quantized closed loop has "
                          "spectral radius %.9f against %.9f exact (less than"
                          " half the stability margin left)", coef_bits,
                          im->rho_q, im->rho_d);
            goto done;
        }
        if (numeric == CG_NUM_FIXED) {
            /* rounding noise: one rounding per state row (uniform, LSB^2/12
             * in state fractions) and on each output */
            int np = p->Phi->m, ncl = np + nz, l;
            double var = ldexp(1.0, -2 * (state_bits - 1)) / 12.0, floor_v;
            pz_mat *Bn = NULL;
            if ((st = pz_mat_new(c, ncl, nz + nu, &Bn))
                || (st = pz_mat_new(c, ncl, ncl, &Q))) {
                pz_mat_free(c, &Bn);
                goto done;
            }
            for (k = 0; k < im->nblk; k++) {
                int i0 = im->bstart[k];
                for (i = i0; i < im->bstart[k + 1]; i++)
                    PZ_AT(Bn, np + i, i) = 1.0;
                if (im->bkind[k] == CG_BLK_RESONATOR)
                    PZ_AT(Bn, np + i0 + 1, i0) =
                        ldexp((double)im->qa[(size_t)(i0 + 1) * im->amax],
                              -im->fa[i0 + 1]);
            }
            for (m = 0; m < nu; m++)
                for (i = 0; i < np; i++)
                    PZ_AT(Bn, i, nz + m) = Ku * PZ_AT(p->Gamma, i, m);
            pz_mat_gemm(c, 0, 1, var, Bn, Bn, 0.0, Q);
            if ((st = cg_gramian(c, Acl, Q, &P))) {
                pz_mat_free(c, &Bn);
                goto done;
            }
            floor_v = hw->noise_rms;
            if (hw->adc_bits > 0 && floor_v < hw->y_fs / ldexp(1.0, hw->adc_bits - 1)
                                                  / sqrt(12.0))
                floor_v = hw->y_fs / ldexp(1.0, hw->adc_bits - 1) / sqrt(12.0);
            im->noise_floor = floor_v;
            {
                /* worst case: half an LSB per injection, L1 to y */
                pz_mat *Co = NULL;
                double *L1 = pz_calloc(c, (size_t)ny * (nz + nu) + 1, sizeof(double));
                long steps = 0;
                if (!L1 || (st = pz_mat_new(c, ny, ncl, &Co))) {
                    pz_free(c, L1);
                    pz_mat_free(c, &Bn);
                    if (!st)
                        st = PZ_ERR_NOMEM;
                    goto done;
                }
                for (l = 0; l < ny; l++)
                    for (i = 0; i < np; i++)
                        PZ_AT(Co, l, i) = PZ_AT(p->C, l, i);
                pz_mat_scale(Bn, 0.5 * ldexp(1.0, -(state_bits - 1)));
                st = cg_l1_gain(c, Acl, Bn, Co, L1, &steps);
                for (l = 0; !st && l < ny; l++) {
                    im->yround[l] = 0.0;
                    for (j = 0; j < nz + nu; j++)
                        im->yround[l] += L1[l + (size_t)j * ny];
                }
                pz_free(c, L1);
                pz_mat_free(c, &Co);
                pz_mat_free(c, &Bn);
                if (st)
                    goto done;
            }
            for (l = 0; l < ny; l++) {
                double v = 0.0;
                for (i = 0; i < np; i++)
                    for (j = 0; j < np; j++)
                        v += PZ_AT(p->C, l, i) * PZ_AT(P, i, j) * PZ_AT(p->C, l, j);
                im->ynoise[l] = sqrt(v > 0.0 ? v : 0.0);
                if (!force && im->yround[l] > floor_v) {
                    st = PZ_ERROR(c, PZ_ERR_INPUT, "codegen.state_bits = %d "
                                  "is too short: the fixed-point rounding can"
                                  " move sensor %d by up to %.3g V (worst "
                                  "case; %.3g V RMS), more than the ADC noise"
                                  " %.3g V RMS (hardware.adc.noise_rms)",
                                  state_bits, l + 1, im->yround[l],
                                  im->ynoise[l], floor_v);
                    goto done;
                }
            }
        }
    }
    st = PZ_OK;
done:
    pz_mat_free(c, &Ae);
    pz_mat_free(c, &Be);
    pz_mat_free(c, &Ce);
    pz_mat_free(c, &De);
    pz_mat_free(c, &Acl);
    pz_mat_free(c, &Q);
    pz_mat_free(c, &P);
    if (st)
        cg_impl_free(c, &im);
    *out = im;
    return st;
}

/* ---- emulation -------------------------------------------------------- */

int cg_emu_new(pz_ctx *c, const cg_impl *im, cg_emu **out)
{
    cg_emu *e = pz_calloc(c, 1, sizeof *e);
    *out = NULL;
    if (!e)
        return PZ_ERR_NOMEM;
    e->im = im;
    e->x = pz_calloc(c, (size_t)im->nz + 1, sizeof(double));
    e->ulin = pz_calloc(c, (size_t)im->nu + 1, sizeof(double));
    e->xq = pz_calloc(c, (size_t)im->nz + 1, sizeof(int64_t));
    e->ulinq = pz_calloc(c, (size_t)im->nu + 1, sizeof(int64_t));
    if (!e->x || !e->ulin || !e->xq || !e->ulinq) {
        cg_emu_free(c, &e);
        return PZ_ERR_NOMEM;
    }
    *out = e;
    return PZ_OK;
}

void cg_emu_free(pz_ctx *c, cg_emu **e)
{
    if (!e || !*e)
        return;
    pz_free(c, (*e)->x);
    pz_free(c, (*e)->ulin);
    pz_free(c, (*e)->xq);
    pz_free(c, (*e)->ulinq);
    PZ_FREE(c, e);
}

void cg_emu_reset(cg_emu *e)
{
    memset(e->x, 0, (size_t)e->im->nz * sizeof(double));
    memset(e->ulin, 0, (size_t)e->im->nu * sizeof(double));
    memset(e->xq, 0, (size_t)e->im->nz * sizeof(int64_t));
    memset(e->ulinq, 0, (size_t)e->im->nu * sizeof(int64_t));
    e->status = 0;
    e->max_partial = 0.0;
}

void cg_emu_output(cg_emu *e, const double *y, double *u)
{
    const cg_impl *im = e->im;
    int m, j;
    e->status &= ~(unsigned)CG_ST_SAT_U;
    for (m = 0; m < im->nu; m++) {
        double v = 0.0;
        for (j = 0; j < im->nz; j++)
            v += im->cm[(size_t)m * im->nz + j] * e->x[j];
        for (j = 0; j < im->ny; j++)
            v += im->dm[(size_t)m * im->ny + j] * y[j];
        e->ulin[m] = v;
        if (v > im->ulim || v < -im->ulim) {
            v = v > 0 ? im->ulim : -im->ulim;
            e->status |= CG_ST_SAT_U | CG_ST_SAT_U_ANY;
        }
        u[m] = v;
    }
}

void cg_emu_update(cg_emu *e, const double *y, const double *u_app)
{
    const cg_impl *im = e->im;
    int k, r, j, ny = im->ny, nu = im->nu, hold = 0;
    double du[64], d[CG_MAX_BLOCK];
    const double *bt;
    for (j = 0; j < nu && j < 64; j++) {
        du[j] = u_app[j] - e->ulin[j];
        if (du[j] > 2.0 || du[j] < -2.0) {
            du[j] = du[j] > 0 ? 2.0 : -2.0;
            e->status |= CG_ST_SAT_DU;
        }
        if (du[j] > 1.0 / 256.0 || du[j] < -1.0 / 256.0)
            hold = 1;
    }
    e->status = hold ? e->status | CG_ST_HOLD : e->status & ~(unsigned)CG_ST_HOLD;
    bt = hold ? im->bs : im->b;
    for (k = 0; k < im->nblk; k++) {
        int i0 = im->bstart[k], sz = im->bstart[k + 1] - i0;
        for (r = 0; r < sz; r++) {
            int i = i0 + r;
            double v = 0.0;
            int jj;
            if (im->bkind[k] == CG_BLK_RESONATOR && r == 1)
                v = im->a[(size_t)i * im->amax] * e->x[i0];   /* new x1 */
            else
                for (jj = 0; jj < sz; jj++)
                    v += im->a[(size_t)i * im->amax + jj] * e->x[i0 + jj];
            for (j = 0; j < ny; j++)
                v += bt[(size_t)i * ny + j] * y[j];
            for (j = 0; j < nu; j++)
                v += im->g[(size_t)i * nu + j] * du[j];
            if (im->bkind[k] == CG_BLK_RESONATOR) {
                v += e->x[i];
                if (v > 1.0 || v < -1.0) {
                    v = v > 0 ? 1.0 : -1.0;
                    e->status |= CG_ST_SAT_X;
                }
                e->x[i] = v;                 /* sequential */
            } else
                d[r] = v;
        }
        if (im->bkind[k] != CG_BLK_RESONATOR)
            for (r = 0; r < sz; r++) {
                double v = e->x[i0 + r] + d[r];
                if (v > 1.0 || v < -1.0) {
                    v = v > 0 ? 1.0 : -1.0;
                    e->status |= CG_ST_SAT_X;
                }
                e->x[i0 + r] = v;
            }
    }
}

/* acc += a * b with an overflow check; returns 1 on overflow. */
static int mac(int64_t *acc, int64_t a, int64_t b, double *maxp)
{
    int64_t pr;
    if (__builtin_mul_overflow(a, b, &pr) || __builtin_add_overflow(*acc, pr, acc))
        return 1;
    if (fabs((double)*acc) > *maxp)
        *maxp = fabs((double)*acc);
    return 0;
}

/* tot = sum_g acc_g 2^(F - f_g), rounded: (tot + 2^(F-1)) >> F. */
static int combine(int64_t *d, int ng, const int64_t *acc, const int *f,
                   int F, double *maxp)
{
    int64_t tot = 0;
    int g;
    for (g = 0; g < ng; g++)
        if (mac(&tot, acc[g], (int64_t)1 << (F - f[g]), maxp))
            return 1;
    if (__builtin_add_overflow(tot, (int64_t)1 << (F - 1), &tot))
        return 1;
    *d = tot >> F;          /* arithmetic shift on the host (gcc, clang) */
    return 0;
}

static int64_t sat64(int64_t v, int64_t lim, unsigned *st, unsigned flag)
{
    if (v > lim) {
        *st |= flag;
        return lim;
    }
    if (v < -lim) {
        *st |= flag;
        return -lim;
    }
    return v;
}

int cg_emu_output_q(cg_emu *e, const int64_t *y, int64_t *u)
{
    const cg_impl *im = e->im;
    int m, j, nz = im->nz, ny = im->ny;
    int64_t wide = (int64_t)1 << im->state_bits;
    e->status &= ~(unsigned)CG_ST_SAT_U;
    for (m = 0; m < im->nu; m++) {
        int64_t acc[2] = {0, 0}, d;
        int f[2];
        unsigned dummy = 0;
        f[0] = im->fc[m];
        f[1] = im->fd[m];
        for (j = 0; j < nz; j++)
            if (mac(&acc[0], im->qc[(size_t)m * nz + j], e->xq[j], &e->max_partial))
                return PZ_ERR_INTERNAL;
        for (j = 0; j < ny; j++)
            if (mac(&acc[1], im->qd[(size_t)m * ny + j], y[j], &e->max_partial))
                return PZ_ERR_INTERNAL;
        if (combine(&d, 2, acc, f, im->Fu[m], &e->max_partial))
            return PZ_ERR_INTERNAL;
        d = sat64(d, wide, &dummy, 0);
        e->ulinq[m] = d;
        u[m] = sat64(d, im->ulimq, &e->status, CG_ST_SAT_U | CG_ST_SAT_U_ANY);
    }
    return PZ_OK;
}

int cg_emu_update_q(cg_emu *e, const int64_t *y, const int64_t *u_app)
{
    const cg_impl *im = e->im;
    int k, r, j, ny = im->ny, nu = im->nu, hold = 0;
    int64_t du[64], dd[CG_MAX_BLOCK], wide = (int64_t)1 << im->state_bits;
    int64_t thr = (int64_t)1 << (im->state_bits - 9);   /* 1/256 of FS */
    const int64_t *qbt;
    const int *fbt;
    for (j = 0; j < nu && j < 64; j++) {
        du[j] = sat64(u_app[j] - e->ulinq[j], wide, &e->status, CG_ST_SAT_DU);
        if (du[j] > thr || du[j] < -thr)
            hold = 1;
    }
    e->status = hold ? e->status | CG_ST_HOLD : e->status & ~(unsigned)CG_ST_HOLD;
    qbt = hold ? im->qs : im->qb;
    fbt = hold ? im->fs : im->fb;
    for (k = 0; k < im->nblk; k++) {
        int i0 = im->bstart[k], sz = im->bstart[k + 1] - i0;
        for (r = 0; r < sz; r++) {
            int i = i0 + r, f[3];
            int64_t acc[3] = {0, 0, 0}, d;
            f[0] = im->fa[i];
            f[1] = fbt[i];
            f[2] = im->fg[i];
            if (mac(&acc[0], im->qa[(size_t)i * im->amax], e->xq[i0], &e->max_partial))
                return PZ_ERR_INTERNAL;
            if (!(im->bkind[k] == CG_BLK_RESONATOR && r == 1)) {
                int jj;
                for (jj = 1; jj < sz; jj++)
                    if (mac(&acc[0], im->qa[(size_t)i * im->amax + jj],
                            e->xq[i0 + jj], &e->max_partial))
                        return PZ_ERR_INTERNAL;
            }
            for (j = 0; j < ny; j++)
                if (mac(&acc[1], qbt[(size_t)i * ny + j], y[j], &e->max_partial))
                    return PZ_ERR_INTERNAL;
            for (j = 0; j < nu; j++)
                if (mac(&acc[2], im->qg[(size_t)i * nu + j], du[j], &e->max_partial))
                    return PZ_ERR_INTERNAL;
            if (combine(&d, 3, acc, f, im->F[i], &e->max_partial))
                return PZ_ERR_INTERNAL;
            if (im->bkind[k] == CG_BLK_RESONATOR)
                e->xq[i] = sat64(e->xq[i] + d, im->xmax, &e->status, CG_ST_SAT_X);
            else
                dd[r] = d;
        }
        if (im->bkind[k] != CG_BLK_RESONATOR)
            for (r = 0; r < sz; r++)
                e->xq[i0 + r] = sat64(e->xq[i0 + r] + dd[r], im->xmax,
                                      &e->status, CG_ST_SAT_X);
    }
    return PZ_OK;
}
