/* scale.c: closed-loop worst-case bounds and the power-of-two state scaling.
 *
 * Method (FIXEDPOINT.md recipe step 5; docs/codegen.md "Scaling").
 * The plant of the design's channels (eq. 2.2) in closed loop with the
 * realization (unsaturated):
 *   [x; z]+ = Acl [x; z] + [Eps; 0] w + [Gamma D; B] v,   y = C x + v,
 *   u = D C x + Cz z + D v.
 * The worst-case (peak-to-peak, L1) gain from input j to output i is
 * sum_k |e_i' Acl^k b_j| (+ the direct term); with |w_j| <= w_max and
 * |v_l| <= v_peak (4 noise_rms + half an ADC LSB) the bound of output i is
 * sum_j L1_ij amp_j.  The sum is run until the impulse response has decayed
 * to 1e-10 of its start (tail below 1e-10 / (1 - rho) relative).
 * Each block gets the scale S = 2^ceil(log2(h max bound)), headroom h = 2,
 * or 4 when the bound of u exceeds the actuator's range (the loop then
 * saturates on its worst-case input; an empirical margin, see below).
 * Workspace O((np + nz)^2).  Fails (PZ_ERR_NUMERIC) when the closed loop is
 * not stable or the sum does not converge in 5e7 steps.
 */
#include <math.h>
#include <string.h>

#include <cblas.h>
#include <lapacke.h>

#include "codegen/cg.h"
#include "cg_internal.h"

int cg_cl_build(pz_ctx *c, const cg_plant *p, double ku, double ky,
                const pz_mat *A, const pz_mat *B, const pz_mat *Cz,
                const pz_mat *D, pz_mat **Acl)
{
    int np = p->Phi->m, nz = A->m, ny = p->C->m, nu = p->Gamma->n;
    int i, j, k, l, st;
    *Acl = NULL;
    if (p->Phi->n != np || p->Gamma->m != np || p->C->n != np || B->n != ny
        || Cz->m != nu || D->m != nu || D->n != ny || B->m != nz
        || Cz->n != nz)
        return PZ_ERROR(c, PZ_ERR_INPUT, "plant (%d states, %d inputs, %d "
                        "outputs) does not fit the controller (%d inputs, %d"
                        " outputs, %d states)", np, nu, ny, B->n, Cz->m, nz);
    if ((st = pz_mat_new(c, np + nz, np + nz, Acl)))
        return st;
    for (j = 0; j < np; j++)
        for (i = 0; i < np; i++) {
            double s = PZ_AT(p->Phi, i, j);
            for (k = 0; k < nu; k++)
                for (l = 0; l < ny; l++)
                    s += ku * PZ_AT(p->Gamma, i, k) * PZ_AT(D, k, l)
                         * PZ_AT(p->C, l, j) / ky;
            PZ_AT(*Acl, i, j) = s;
        }
    for (j = 0; j < nz; j++)
        for (i = 0; i < np; i++) {
            double s = 0.0;
            for (k = 0; k < nu; k++)
                s += ku * PZ_AT(p->Gamma, i, k) * PZ_AT(Cz, k, j);
            PZ_AT(*Acl, i, np + j) = s;
        }
    for (j = 0; j < np; j++)
        for (i = 0; i < nz; i++) {
            double s = 0.0;
            for (l = 0; l < ny; l++)
                s += PZ_AT(B, i, l) * PZ_AT(p->C, l, j) / ky;
            PZ_AT(*Acl, np + i, j) = s;
        }
    for (j = 0; j < nz; j++)
        for (i = 0; i < nz; i++)
            PZ_AT(*Acl, np + i, np + j) = PZ_AT(A, i, j);
    return PZ_OK;
}

int cg_spectral_radius(pz_ctx *c, const pz_mat *A, double *rho)
{
    int n = A->m, i, st = PZ_OK;
    double *M = pz_malloc(c, (size_t)n * n + 1, sizeof(double));
    double *wr = pz_malloc(c, (size_t)n + 1, sizeof(double));
    double *wi = pz_malloc(c, (size_t)n + 1, sizeof(double));
    lapack_int info;
    *rho = HUGE_VAL;
    if (!M || !wr || !wi) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    memcpy(M, A->x, (size_t)n * n * sizeof(double));
    info = LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', n, M, n, wr, wi, NULL,
                         1, NULL, 1);
    if (info != 0) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "eigenvalues of the closed loop "
                      "failed (dgeev info %d)", (int)info);
        goto done;
    }
    *rho = 0.0;
    for (i = 0; i < n; i++)
        if (hypot(wr[i], wi[i]) > *rho)
            *rho = hypot(wr[i], wi[i]);
done:
    pz_free(c, M);
    pz_free(c, wr);
    pz_free(c, wi);
    return st;
}

int cg_gramian(pz_ctx *c, const pz_mat *A, const pz_mat *Q, pz_mat **P)
{
    pz_mat *Ak = NULL, *T1 = NULL, *T2 = NULL;
    int st, it, n = A->m;
    *P = NULL;
    if ((st = pz_mat_dup(c, Q, P)) || (st = pz_mat_dup(c, A, &Ak))
        || (st = pz_mat_new(c, n, n, &T1)) || (st = pz_mat_new(c, n, n, &T2)))
        goto done;
    for (it = 0; it < 40; it++) {
        /* P += Ak P Ak',  Ak = Ak^2 */
        pz_mat_gemm(c, 0, 0, 1.0, Ak, *P, 0.0, T1);
        pz_mat_gemm(c, 0, 1, 1.0, T1, Ak, 1.0, *P);
        pz_mat_gemm(c, 0, 0, 1.0, Ak, Ak, 0.0, T2);
        pz_mat_copy(c, T2, Ak);
        if (pz_mat_norm_max(Ak) < 1e-20)
            break;
    }
    if (!pz_mat_all_finite(*P) || pz_mat_norm_max(Ak) > 1e-6) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "noise Gramian did not converge: "
                      "the closed loop is not stable");
        goto done;
    }
    st = PZ_OK;
done:
    pz_mat_free(c, &Ak);
    pz_mat_free(c, &T1);
    pz_mat_free(c, &T2);
    if (st)
        pz_mat_free(c, P);
    return st;
}

int cg_l1_gain(pz_ctx *c, const pz_mat *Acl, const pz_mat *X0,
               const pz_mat *Co, double *L1, long *steps)
{
    pz_mat *X = NULL, *Xn = NULL, *Y = NULL;
    int ncl = Acl->m, ni = X0->n, no = Co->m, i, st;
    long step;
    double x0, xk;
    if ((st = pz_mat_dup(c, X0, &X)) || (st = pz_mat_new(c, ncl, ni, &Xn))
        || (st = pz_mat_new(c, no, ni, &Y)))
        goto done;
    x0 = pz_mat_norm_max(X);
    for (step = 0;; step++) {
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, no, ni, ncl,
                    1.0, Co->x, no, X->x, ncl, 0.0, Y->x, no);
        for (i = 0; i < no * ni; i++)
            L1[i] += fabs(Y->x[i]);
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, ncl, ni, ncl,
                    1.0, Acl->x, ncl, X->x, ncl, 0.0, Xn->x, ncl);
        memcpy(X->x, Xn->x, (size_t)ncl * ni * sizeof(double));
        if ((step & 255) == 255) {
            xk = pz_mat_norm_max(X);
            if (xk <= 1e-10 * x0)
                break;
            if (step > 50000000L || !(xk < HUGE_VAL)) {
                st = PZ_ERROR(c, PZ_ERR_NUMERIC, "worst-case bounds did not "
                              "converge in %ld steps (closed loop not stable "
                              "enough)", step);
                goto done;
            }
        }
    }
    *steps = step + 1;
    st = PZ_OK;
done:
    pz_mat_free(c, &X);
    pz_mat_free(c, &Xn);
    pz_mat_free(c, &Y);
    return st;
}

void cg_scale_free(pz_ctx *c, cg_scale **s)
{
    if (!s || !*s)
        return;
    pz_free(c, (*s)->bound);
    pz_free(c, (*s)->S);
    pz_free(c, (*s)->ybound);
    pz_free(c, (*s)->ubound);
    PZ_FREE(c, s);
}

void cg_scale_rescale(const cg_real *r, cg_scale *s, double headroom)
{
    int k, i;
    s->headroom = headroom;
    for (k = 0; k < r->nblk; k++) {
        double b = 0.0, S;
        for (i = r->bstart[k]; i < r->bstart[k + 1]; i++)
            if (s->bound[i] > b)
                b = s->bound[i];
        S = b > 0.0 ? ldexp(1.0, (int)ceil(log2(headroom * b))) : 1.0;
        for (i = r->bstart[k]; i < r->bstart[k + 1]; i++)
            s->S[i] = S;
    }
}

int cg_scale_compute(pz_ctx *c, const cg_real *r, const cg_plant *p,
                     const cg_hw *hw, cg_scale **out)
{
    cg_scale *s = NULL;
    pz_mat *Acl = NULL, *X = NULL, *Co = NULL;
    double *L1 = NULL, *amp = NULL;
    int st, np, nz = r->nz, ny = r->ny, nu = r->nu, nw, ncl, ni, no, i, j,
        k, l;

    *out = NULL;
    if (!p || !p->Phi || !p->Gamma || !p->Eps || !p->C || !hw)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "missing plant or hardware");
    np = p->Phi->m;
    nw = p->Eps->n;
    if (p->Eps->m != np)
        return PZ_ERROR(c, PZ_ERR_INPUT, "plant: Eps has %d rows, Phi %d",
                        p->Eps->m, np);
    if (!(hw->y_fs > 0.0) || !(hw->noise_rms >= 0.0) || !(hw->w_max >= 0.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "hardware: ADC full scale %g, noise"
                        " %g, disturbance %g must be positive", hw->y_fs,
                        hw->noise_rms, hw->w_max);
    ncl = np + nz;
    ni = nw + ny;
    no = nz + ny + nu;
    s = pz_calloc(c, 1, sizeof *s);
    if (!s)
        return PZ_ERR_NOMEM;
    s->nz = nz;
    s->ny = ny;
    s->nu = nu;
    st = PZ_ERR_NOMEM;
    s->bound = pz_calloc(c, (size_t)nz, sizeof(double));
    s->S = pz_calloc(c, (size_t)nz, sizeof(double));
    s->ybound = pz_calloc(c, (size_t)ny, sizeof(double));
    s->ubound = pz_calloc(c, (size_t)nu, sizeof(double));
    L1 = pz_calloc(c, (size_t)no * ni, sizeof(double));
    amp = pz_calloc(c, (size_t)ni, sizeof(double));
    if (!s->bound || !s->S || !s->ybound || !s->ubound || !L1 || !amp)
        goto done;
    if ((st = cg_cl_build(c, p, 1.0, 1.0, r->A, r->B, r->C, r->D, &Acl)))
        goto done;
    if ((st = cg_spectral_radius(c, Acl, &s->rho)))
        goto done;
    if (!(s->rho < 1.0)) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "the closed loop of the plant and "
                      "the realized controller is not stable (spectral "
                      "radius %.9f)", s->rho);
        goto done;
    }
    s->v_peak = 4.0 * hw->noise_rms
                + (hw->adc_bits > 0 ? hw->y_fs / ldexp(1.0, hw->adc_bits) : 0.0);
    for (j = 0; j < nw; j++)
        amp[j] = hw->w_max;
    for (j = 0; j < ny; j++)
        amp[nw + j] = s->v_peak;
    /* X0 = [Eps 0; 0 ...] columns: w inputs, then v inputs */
    if ((st = pz_mat_new(c, ncl, ni, &X)) || (st = pz_mat_new(c, no, ncl, &Co)))
        goto done;
    for (j = 0; j < nw; j++)
        for (i = 0; i < np; i++)
            PZ_AT(X, i, j) = PZ_AT(p->Eps, i, j);
    for (l = 0; l < ny; l++) {
        for (i = 0; i < np; i++) {
            double v = 0.0;
            for (k = 0; k < nu; k++)
                v += PZ_AT(p->Gamma, i, k) * PZ_AT(r->D, k, l);
            PZ_AT(X, i, nw + l) = v;
        }
        for (i = 0; i < nz; i++)
            PZ_AT(X, np + i, nw + l) = PZ_AT(r->B, i, l);
    }
    /* outputs: z, y = C x, u = D C x + Cz z */
    for (i = 0; i < nz; i++)
        PZ_AT(Co, i, np + i) = 1.0;
    for (i = 0; i < ny; i++)
        for (j = 0; j < np; j++)
            PZ_AT(Co, nz + i, j) = PZ_AT(p->C, i, j);
    for (i = 0; i < nu; i++) {
        for (j = 0; j < np; j++) {
            double v = 0.0;
            for (l = 0; l < ny; l++)
                v += PZ_AT(r->D, i, l) * PZ_AT(p->C, l, j);
            PZ_AT(Co, nz + ny + i, j) = v;
        }
        for (j = 0; j < nz; j++)
            PZ_AT(Co, nz + ny + i, np + j) = PZ_AT(r->C, i, j);
    }
    /* direct terms of v: y gets v, u gets D v */
    for (l = 0; l < ny; l++) {
        L1[(nz + l) + (size_t)(nw + l) * no] += 1.0;
        for (i = 0; i < nu; i++)
            L1[(nz + ny + i) + (size_t)(nw + l) * no] += fabs(PZ_AT(r->D, i, l));
    }
    if ((st = cg_l1_gain(c, Acl, X, Co, L1, &s->steps)))
        goto done;
    for (i = 0; i < no; i++) {
        double b = 0.0;
        for (j = 0; j < ni; j++)
            b += L1[i + (size_t)j * no] * amp[j];
        if (i < nz)
            s->bound[i] = b;
        else if (i < nz + ny)
            s->ybound[i - nz] = b;
        else
            s->ubound[i - nz - ny] = b;
    }
    /* headroom: x2; x4 when the linear loop's u can exceed the actuator's
     * range (min(limit, gain u_fs) patch V): then the output clamps, the
     * internal model is held and the loop leaves the linear regime the
     * L1 bound is for (measured on the funnel, tests/codegen/
     * test_funnel.c: on the linear worst-case sequences at
     * amplitude_max, states reach up to 2.3x their bound) */
    s->headroom = 2.0;
    {
        double urange = fmin(hw->amp_limit, hw->amp_gain * hw->u_fs);
        for (i = 0; i < nu; i++)
            if (s->ubound[i] > urange)
                s->headroom = 4.0;
    }
    cg_scale_rescale(r, s, s->headroom);
    st = PZ_OK;
done:
    pz_mat_free(c, &Acl);
    pz_mat_free(c, &X);
    pz_mat_free(c, &Co);
    pz_free(c, L1);
    pz_free(c, amp);
    if (st)
        cg_scale_free(c, &s);
    *out = s;
    return st;
}
