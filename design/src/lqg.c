/* lqg.c: LQ gain of the design model (2.8-2.9) and the Kalman estimator
 * (2.10-2.12): steady state through the filter DARE (the dual problem
 * (Phi', C', Eps Qw Eps', Rv)), and the time-varying recursion in Joseph
 * form.  See lqg.h for the estimator forms.
 */
#include "design/lqg.h"

#include <math.h>
#include <string.h>

#include "dsn_internal.h"

int dsn_lq_gain(pz_ctx *c, const pz_mat *Phi_d, const pz_mat *Gamma_d,
                const pz_mat *Q, const pz_mat *R, int n,
                const dsn_dare_opts *oin, pz_mat **P, pz_mat **L, pz_mat **L1,
                pz_mat **L2, dsn_dare_info *info)
{
    dsn_dare_opts o;
    pz_mat *Pl = NULL;
    int st, st2, nd = Phi_d->n;
    *L = NULL;
    if (P) *P = NULL;
    if (L1) *L1 = NULL;
    if (L2) *L2 = NULL;
    if (oin) o = *oin; else dsn_dare_opts_init(&o);
    if (o.what == NULL) o.what = "LQ Riccati equation (2.8)";
    if (o.what_Q == NULL) o.what_Q = "design.Q";
    if (o.what_R == NULL) o.what_R = "design.R";
    if (n < 0 || n > nd)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "plant order %d of %d", n, nd);
    st = dsn_dare_solve(c, Phi_d, Gamma_d, Q, R, &o, &Pl, L, info);
    if (st < 0) return st;
    if (L1 && (st2 = pz_mat_sub(c, *L, 0, 0, (*L)->m, n, L1)) != PZ_OK)
        goto fail;
    if (L2 && (st2 = pz_mat_sub(c, *L, 0, n, (*L)->m, nd - n, L2)) != PZ_OK)
        goto fail;
    if (P) *P = Pl; else pz_mat_free(c, &Pl);
    return st;
fail:
    pz_mat_free(c, &Pl);
    pz_mat_free(c, L);
    if (L1) pz_mat_free(c, L1);
    if (L2) pz_mat_free(c, L2);
    return st2;
}

/* K = M C' (C M C' + Rv)^-1 */
static int kgain(pz_ctx *c, const pz_mat *M, const pz_mat *C,
                 const pz_mat *Rv, pz_mat **K)
{
    pz_mat *MCt = NULL, *S = NULL;
    int st;
    *K = NULL;
    if ((st = pz_mat_mul(c, 0, 1, M, C, &MCt)) != PZ_OK) goto done;
    if ((st = pz_mat_dup(c, Rv, &S)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 0, 0, 1.0, C, MCt, 1.0, S)) != PZ_OK) goto done;
    dsn_symmetrize(S);
    st = dsn_solve_right(c, S, MCt, "C M C' + Rv", K, NULL);
done:
    pz_mat_free(c, &MCt);
    pz_mat_free(c, &S);
    return st;
}

/* P = (I - K C) M (I - K C)' + K Rv K' (Joseph form) */
static int joseph(pz_ctx *c, const pz_mat *M, const pz_mat *K,
                  const pz_mat *C, const pz_mat *Rv, pz_mat **P)
{
    pz_mat *IKC = NULL, *T = NULL, *KR = NULL;
    int st, n = M->n;
    *P = NULL;
    if ((st = pz_mat_eye(c, n, &IKC)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 0, 0, -1.0, K, C, 1.0, IKC)) != PZ_OK) goto done;
    if ((st = dsn_mat_mul3(c, 0, IKC, 0, M, 1, IKC, P)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 0, 0, K, Rv, &KR)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 0, 1, 1.0, KR, K, 1.0, *P)) != PZ_OK) goto done;
    dsn_symmetrize(*P);
done:
    pz_mat_free(c, &IKC);
    pz_mat_free(c, &T);
    pz_mat_free(c, &KR);
    if (st != PZ_OK) pz_mat_free(c, P);
    return st;
}

static int eqe(pz_ctx *c, const pz_mat *Eps, const pz_mat *Qw, pz_mat **W)
{
    int st = dsn_mat_mul3(c, 0, Eps, 0, Qw, 1, Eps, W);
    if (st == PZ_OK) dsn_symmetrize(*W);
    return st;
}

int dsn_kalman_steady(pz_ctx *c, const pz_mat *Phi, const pz_mat *C,
                      const pz_mat *Eps, const pz_mat *Qw, const pz_mat *Rv,
                      const dsn_dare_opts *oin, pz_mat **Lest, pz_mat **Mout,
                      pz_mat **Pout, dsn_dare_info *info)
{
    dsn_dare_opts o;
    pz_mat *PhiT = NULL, *Ct = NULL, *W = NULL, *M = NULL, *Kd = NULL;
    int st, st0;
    *Lest = NULL;
    if (Mout) *Mout = NULL;
    if (Pout) *Pout = NULL;
    if (oin) o = *oin; else dsn_dare_opts_init(&o);
    if (o.what == NULL) o.what = "Kalman filter Riccati equation (2.12)";
    if (o.what_Q == NULL) o.what_Q = "design.Qw (as Eps Qw Eps')";
    if (o.what_R == NULL) o.what_R = "design.Rv";
    if (Eps->m != Phi->n || Qw->m != Eps->n || Qw->n != Eps->n)
        return PZ_ERROR(c, PZ_ERR_INPUT, "design.Qw: %dx%d does not match the"
                        " %d disturbance inputs", Qw->m, Qw->n, Eps->n);
    if (!pz_mat_all_finite(Qw) || pz_mat_asymmetry(Qw) > 1e-12)
        return PZ_ERROR(c, PZ_ERR_INPUT, "design.Qw is not a finite "
                        "symmetric matrix");
    {
        double *w = (double *)pz_malloc(c, (size_t)Qw->n + 1, sizeof(double));
        int k, bad = -1;
        if (w == NULL) return PZ_ERR_NOMEM;
        if ((st = dsn_sym_eigvals(c, Qw, w)) != PZ_OK) {
            pz_free(c, w);
            return st;
        }
        for (k = 0; k < Qw->n; k++)
            if (w[k] < -1e-12 * fabs(w[Qw->n - 1])) bad = k;
        if (bad >= 0) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "design.Qw is not positive "
                          "semi-definite (eigenvalue %.3g)", w[bad]);
            pz_free(c, w);
            return st;
        }
        pz_free(c, w);
    }
    if ((st = pz_mat_transpose(c, Phi, &PhiT)) != PZ_OK) goto done;
    if ((st = pz_mat_transpose(c, C, &Ct)) != PZ_OK) goto done;
    if ((st = eqe(c, Eps, Qw, &W)) != PZ_OK) goto done;
    st0 = dsn_dare_solve(c, PhiT, Ct, W, Rv, &o, &M, &Kd, info);
    if (st0 < 0) { st = st0; goto done; }
    if ((st = kgain(c, M, C, Rv, Lest)) != PZ_OK) goto done;
    if (Pout) {
        /* P = (I - Lest C) M (a-posteriori; Joseph form for symmetry) */
        if ((st = joseph(c, M, *Lest, C, Rv, Pout)) != PZ_OK) goto done;
    }
    if (Mout) { *Mout = M; M = NULL; }
    st = st0;
done:
    pz_mat_free(c, &PhiT);
    pz_mat_free(c, &Ct);
    pz_mat_free(c, &W);
    pz_mat_free(c, &M);
    pz_mat_free(c, &Kd);
    if (st < 0) {
        pz_mat_free(c, Lest);
        if (Mout) pz_mat_free(c, Mout);
        if (Pout) pz_mat_free(c, Pout);
    }
    return st;
}

int dsn_kalman_predictor_gain(pz_ctx *c, const pz_mat *Phi,
                              const pz_mat *Lest, pz_mat **Lp)
{
    return pz_mat_mul(c, 0, 0, Phi, Lest, Lp);
}

int dsn_kalman_recursion(pz_ctx *c, const pz_mat *Phi, const pz_mat *C,
                         const pz_mat *Eps, const pz_mat *Qw,
                         const pz_mat *Rv, const pz_mat *M0, int nsteps,
                         pz_mat **Lest, pz_mat **Mout, pz_mat **Pout)
{
    pz_mat *M = NULL, *W = NULL, *K = NULL, *P = NULL;
    int st, k;
    *Lest = NULL;
    *Mout = NULL;
    if (Pout) *Pout = NULL;
    if (nsteps < 1)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "Kalman recursion: %d steps",
                        nsteps);
    if ((st = eqe(c, Eps, Qw, &W)) != PZ_OK) goto done;
    if ((st = pz_mat_dup(c, M0, &M)) != PZ_OK) goto done;
    for (k = 0; k < nsteps; k++) {
        pz_mat_free(c, &K);
        pz_mat_free(c, &P);
        /* Lest[k] = M C' (C M C' + Rv)^-1 = P C' Rv^-1  (2.11) */
        if ((st = kgain(c, M, C, Rv, &K)) != PZ_OK) goto done;
        /* P[k] (2.12), Joseph form */
        if ((st = joseph(c, M, K, C, Rv, &P)) != PZ_OK) goto done;
        /* M[k+1] = Phi P Phi' + Eps Qw Eps'  (2.12) */
        pz_mat_free(c, &M);
        if ((st = dsn_mat_mul3(c, 0, Phi, 0, P, 1, Phi, &M)) != PZ_OK)
            goto done;
        if ((st = pz_mat_axpy(c, 1.0, W, M)) != PZ_OK) goto done;
        dsn_symmetrize(M);
    }
    if (!pz_mat_all_finite(M)) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "Kalman recursion diverged");
        goto done;
    }
    *Lest = K;
    K = NULL;
    *Mout = M;
    M = NULL;
    if (Pout) { *Pout = P; P = NULL; }
done:
    pz_mat_free(c, &M);
    pz_mat_free(c, &W);
    pz_mat_free(c, &K);
    pz_mat_free(c, &P);
    return st;
}
