/* modes.c: mode selection, inertia check, Rayleigh-Ritz and the checks of
 * every eigenpair (see reduce/modes.h for the contract).
 *
 * Method (eq. 1.3-1.4 of the paper: Phi_m' M Phi_m = I, Phi_m' K Phi_m =
 * Omega):
 *   - A = K - sigma M, sigma < 0, is factored once (factor.c, CHOLMOD LL');
 *   - shift-invert Lanczos (lanczos.cpp, Spectra) finds nev pairs;
 *   - the number of eigenvalues below the count point s (the band edge, or
 *     just above the highest mode wanted) is the number of negative pivots
 *     of K - s M (inertia.c, MUMPS); when Lanczos found fewer, it runs again
 *     on the operator with the found vectors deflated, for the difference;
 *   - after each run one step of inverse iteration on all vectors found
 *     and a Rayleigh-Ritz step (LAPACKE dsygvd on Phi' K Phi, Phi' M Phi)
 *     make the set M-orthonormal and sort it (see the comment there);
 *   - every kept pair is checked (relative residual from fresh products
 *     with K and M, M-orthonormality).
 * Workspace: M Phi and its stand-in for K Phi (2 n k doubles), the k x k
 * projections, the factor of A, and the Lanczos basis (n x ncv).
 * Failure modes: see rd_modes_compute in the header.
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include <time.h>
#include <stdio.h>
#include <stdint.h>

#include <cblas.h>
#include <lapacke.h>

#include "reduce/modes.h"
#include "rd_internal.h"
#include "core/mem.h"

#define RD_RIGID_RTOL 1e-12   /* |lambda| below this * max K_jj/M_jj: rigid */
#define RD_SIGMA_FLOOR 1e-10  /* |sigma| at least this * max K_jj/M_jj       */
#define RD_SIGMA_AUTO 39.47841760435743 /* (2 pi 1 Hz)^2, rad^2/s^2         */
#define RD_COUNT_GAP 1e-6     /* count point above the highest mode wanted  */
#define RD_FLOOR_FACTOR 16.0  /* rounding floor of a residual: this * eps * ... */

static double rd_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void rd_modes_opts_init(rd_modes_opts *o)
{
    memset(o, 0, sizeof *o);
    o->select = RD_SELECT_COUNT;
    o->count = 1;
    o->tol = 1e-6;
    o->lanczos_tol = 1e-10;
    o->maxit = 1000;
    o->block = RD_BLOCK_AUTO;
    o->max_restarts = 3;
}

void rd_modes_free(pz_ctx *c, rd_modes **modes)
{
    if (modes == NULL || *modes == NULL) return;
    pz_free(c, (*modes)->number);
    pz_free(c, (*modes)->lambda);
    pz_free(c, (*modes)->freq_hz);
    pz_free(c, (*modes)->resid);
    pz_free(c, (*modes)->resid_floor);
    pz_mat_free(c, &(*modes)->Phi);
    PZ_FREE(c, modes);
}

/* Diagonal of a symmetric lower CSC (its first entry per column when that
 * is the diagonal; rows are sorted). */
static double rd_diag(const pz_sparse *A, int j)
{
    int64_t p = A->p[j];
    return (p < A->p[j + 1] && A->i[p] == j) ? A->x[p] : 0.0;
}

/* Y = A X (A symmetric lower CSC), all columns in passes over A of
 * RD_MM_CHUNK columns each (shifted.c) */
static int rd_mat_mm(pz_ctx *c, const pz_sparse *A, const pz_mat *X, pz_mat *Y)
{
    return rd_sparse_mm(c, A, X->n, X->x, NULL, Y->x, NULL);
}


/* 1-norm of a symmetric lower CSC (max column sum of |a_ij| over the full
 * matrix). */
static double rd_sparse_norm1(pz_ctx *c, const pz_sparse *A)
{
    double *s = (double *)pz_calloc(c, (size_t)A->n, sizeof *s), m = 0.0;
    if (s == NULL) return -1.0;
    for (int j = 0; j < A->n; j++)
        for (int64_t p = A->p[j]; p < A->p[j + 1]; p++) {
            s[j] += fabs(A->x[p]);
            if (A->i[p] != j) s[A->i[p]] += fabs(A->x[p]);
        }
    for (int j = 0; j < A->n; j++) m = s[j] > m ? s[j] : m;
    pz_free(c, s);
    return m;
}

int rd_modes_count_below(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                         double lambda_s, long *count)
{
    int st;
    pz_sparse *A = NULL;
    int64_t neg = -1;

    *count = -1;
    st = rd_shifted_new(c, K, M, lambda_s, &A);
    if (st != PZ_OK) goto done;
    st = rd_inertia_count(c, A, &neg);
    if (st != PZ_OK) goto done;
    *count = (long)neg;
done:
    rd_sparse_free(c, &A);
    return st;
}

/* Rayleigh-Ritz on the columns of Phi (n x k), given the projections Kr
 * = Phi' K Phi and Mr = Phi' M Phi (k x k, overwritten): with Kr Q = Mr Q
 * diag(lam), Q' Mr Q = I (dsygvd), Phi <- Phi Q and MPhi <- MPhi Q, in
 * place by rows.  lam ascending (k). */
static int rd_rayleigh_ritz(pz_ctx *c, pz_mat *Phi, pz_mat *MPhi, pz_mat *Kr,
                            pz_mat *Mr, double *lam)
{
    int st = PZ_OK, k = Phi->n;
    double *chunk = NULL;
    lapack_int info;

    if (k == 0) return PZ_OK;
    for (int j = 0; j < k; j++)                      /* symmetrize         */
        for (int i = j + 1; i < k; i++) {
            double a = 0.5 * (PZ_AT(Kr, i, j) + PZ_AT(Kr, j, i));
            double b = 0.5 * (PZ_AT(Mr, i, j) + PZ_AT(Mr, j, i));
            PZ_AT(Kr, i, j) = PZ_AT(Kr, j, i) = a;
            PZ_AT(Mr, i, j) = PZ_AT(Mr, j, i) = b;
        }
    info = LAPACKE_dsygvd(LAPACK_COL_MAJOR, 1, 'V', 'L', k, Kr->x, k, Mr->x,
                          k, lam);
    if (info != 0) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "Rayleigh-Ritz on %d Lanczos vectors"
                      " failed (dsygvd info %d): the vectors are linearly"
                      " dependent", k, (int)info);
        goto done;
    }
    chunk = (double *)pz_malloc(c, (size_t)RD_BLOCK_ROWS * (size_t)k,
                                sizeof *chunk);
    if (chunk == NULL) { st = PZ_ERR_NOMEM; goto done; }
    rd_block_rotate(Phi->m, k, k, Phi->x, Kr->x, chunk);
    rd_block_rotate(MPhi->m, k, k, MPhi->x, Kr->x, chunk);
done:
    pz_free(c, chunk);
    return st;
}

/* New n x (a->n + b->n) matrix [a b]. */
static int rd_hcat(pz_ctx *c, const pz_mat *a, const pz_mat *b, pz_mat **out)
{
    int st = pz_mat_new(c, b->m, a->n + b->n, out);
    if (st != PZ_OK) return st;
    memcpy((*out)->x, a->x, (size_t)a->m * (size_t)a->n * sizeof(double));
    memcpy((*out)->x + (size_t)b->m * (size_t)a->n, b->x,
           (size_t)b->m * (size_t)b->n * sizeof(double));
    return PZ_OK;
}

/* Number of entries of lam[0..k) below s. */
static int rd_below(const double *lam, int k, double s)
{
    int m = 0;
    for (int i = 0; i < k; i++) m += lam[i] < s;
    return m;
}

static int rd_check_opts(pz_ctx *c, const rd_modes_opts *o)
{
    if (o->select == RD_SELECT_COUNT && o->count < 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "modes = %d: at least one mode is"
                        " needed", o->count);
    if (o->select == RD_SELECT_BAND && !(o->fmax_hz > 0.0 &&
                                         isfinite(o->fmax_hz)))
        return PZ_ERROR(c, PZ_ERR_INPUT, "fmax = %g Hz: the band edge must be"
                        " positive", o->fmax_hz);
    if (o->select == RD_SELECT_LIST) {
        if (o->nlist < 1 || o->list == NULL)
            return PZ_ERROR(c, PZ_ERR_INPUT, "mode_list is empty");
        for (int k = 0; k < o->nlist; k++) {
            if (o->list[k] < 1)
                return PZ_ERROR(c, PZ_ERR_INPUT, "mode_list[%d] = %d: mode"
                                " numbers start at 1", k, o->list[k]);
            if (k > 0 && o->list[k] <= o->list[k - 1])
                return PZ_ERROR(c, PZ_ERR_INPUT, "mode_list[%d] = %d: mode"
                                " numbers must be strictly ascending", k,
                                o->list[k]);
        }
    }
    if (o->select != RD_SELECT_COUNT && o->select != RD_SELECT_BAND &&
        o->select != RD_SELECT_LIST)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "unknown selection %d",
                        (int)o->select);
    if (!(o->sigma <= 0.0) || !isfinite(o->sigma))
        return PZ_ERROR(c, PZ_ERR_INPUT, "sigma = %g: the shift must be"
                        " negative (K - sigma M positive definite), or 0 for"
                        " automatic", o->sigma);
    if (!(o->tol > 0.0 && o->tol < 1.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "tol = %g: must be in (0, 1)",
                        o->tol);
    if (!(o->lanczos_tol > 0.0 && o->lanczos_tol < 1.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "lanczos_tol = %g: must be in (0, 1)",
                        o->lanczos_tol);
    if ((o->block < 0 && o->block != RD_BLOCK_AUTO) || o->block > RD_BLOCK_MAX)
        return PZ_ERROR(c, PZ_ERR_INPUT, "block = %d: the block size must be"
                        " 0 (single-vector Lanczos) to %d, or automatic (%d)",
                        o->block, RD_BLOCK_MAX, RD_BLOCK_AUTO);
    if (o->maxit < 1 || o->max_restarts < 0 || o->ncv < 0)
        return PZ_ERROR(c, PZ_ERR_INPUT, "maxit = %d, max_restarts = %d,"
                        " ncv = %d: out of range", o->maxit, o->max_restarts,
                        o->ncv);
    return PZ_OK;
}

/* F = L L' of K - sigma M (CHOLMOD), timed into R; the user-facing message
 * when it is not positive definite. */
static int rd_factor_shifted(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                             double sigma, rd_factor **F, rd_modes *R)
{
    int st;
    int64_t bad_col = -1;
    pz_sparse *A = NULL;
    double t = rd_now();

    st = rd_shifted_new(c, K, M, sigma, &A);
    if (st == PZ_OK) st = rd_factor_new(c, A, F, &bad_col);
    rd_sparse_free(c, &A);
    R->t_factor += rd_now() - t;
    if (st == PZ_ERR_NUMERIC)
        st = PZ_ERROR(c, PZ_ERR_INPUT, "K - sigma M (sigma = %g rad^2/s^2) is"
                      " not positive definite at DOF %lld: a DOF with neither"
                      " stiffness nor mass coupling, K not positive"
                      " semi-definite, or sigma not below the lowest"
                      " eigenvalue", sigma, (long long)bad_col + 1);
    if (st == PZ_OK) {
        R->factor_nnz = rd_factor_nnz(*F);
        pz_log(c, 2, "reduce: K - sigma M = L L' (sigma = %g): %.3g entries"
               " in L, %.2f s", sigma, R->factor_nnz, rd_now() - t);
    }
    return st;
}

double rd_modes_shift(const rd_modes_opts *o, double rmax, double lam_b)
{
    double sigma = o->sigma;
    if (sigma == 0.0) {
        sigma = -RD_SIGMA_AUTO;
        if (o->select == RD_SELECT_BAND && 0.01 * lam_b < RD_SIGMA_AUTO)
            sigma = -0.01 * lam_b;
        if (-sigma < RD_SIGMA_FLOOR * rmax) sigma = -RD_SIGMA_FLOOR * rmax;
    }
    return sigma;
}

int rd_modes_want(pz_ctx *c, const rd_modes_opts *o, int n, long nb,
                  int *want)
{
    if (o->select == RD_SELECT_COUNT) *want = o->count;
    else if (o->select == RD_SELECT_LIST) *want = o->list[o->nlist - 1];
    else {
        if (nb == 0)
            return PZ_ERROR(c, PZ_ERR_INPUT, "the band f < %g Hz holds no mode"
                            " (inertia count 0): raise fmax", o->fmax_hz);
        *want = nb > n ? n : (int)nb;
    }
    if (*want > n - 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s %d modes, but the model has %d"
                        " DOFs (the Lanczos solver gives at most %d)",
                        o->select == RD_SELECT_BAND ? "the band holds"
                                                    : "asks for",
                        o->select == RD_SELECT_BAND ? (int)nb : *want, n,
                        n - 1);
    return PZ_OK;
}

int rd_modes_keep(pz_ctx *c, const rd_modes_opts *o, const double *lam,
                  int nf, long cnt, double rmax, int *keep, int *r,
                  int *nrigid)
{
    int st = PZ_OK;
    *r = 0;
    *nrigid = 0;
    if (o->select == RD_SELECT_LIST) {
        for (int k = 0; k < o->nlist; k++) keep[(*r)++] = o->list[k] - 1;
    } else {
        *r = (int)cnt;                /* all below the count point         */
        if (o->select == RD_SELECT_COUNT && *r > o->count)
            st = PZ_WARN(c, "modes = %d: mode %d has %d degenerate partner(s)"
                         " at %.9g Hz, kept too (%d modes)", o->count,
                         o->count, *r - o->count,
                         sqrt(fabs(lam[o->count - 1])) / (2 * M_PI), *r);
        for (int k = 0; k < *r; k++) keep[k] = k;
    }
    /* rigid-body modes, and K that is not positive semi-definite */
    for (int k = 0; k < nf; k++) {
        if (lam[k] < -RD_RIGID_RTOL * rmax)
            return PZ_ERROR(c, PZ_ERR_INPUT, "eigenvalue %d is %g < 0: K is"
                            " not positive semi-definite", k + 1, lam[k]);
        if (fabs(lam[k]) <= RD_RIGID_RTOL * rmax) (*nrigid)++;
    }
    if (*nrigid > 0 && !o->free)
        return PZ_ERROR(c, PZ_ERR_INPUT, "the model has %d rigid-body mode(s)"
                        " (|omega^2| <= %g) but is not declared free: add"
                        " supports, or declare it free", *nrigid,
                        RD_RIGID_RTOL * rmax);
    return st;
}

double rd_modes_rigid_zero(double lambda, double rmax)
{
    return fabs(lambda) <= RD_RIGID_RTOL * rmax ? 0.0 : lambda;
}

int rd_modes_compute(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                     const rd_modes_opts *o, rd_modes **modes)
{
    int st = PZ_OK, n, want = 0, need, nf = 0, r = 0, restarts = 0;
    int warned = PZ_OK;
    double t0 = rd_now(), t, rmax = 0.0, sigma, lam_b = 0.0;
    double count_shift = 0.0, knorm, mnorm;
    long nb = 0, cnt = 0;
    rd_factor *F = NULL;
    pz_mat *Phi = NULL, *MPhi = NULL, *V = NULL, *T = NULL;
    pz_mat *Kr = NULL, *Mr = NULL;
    rd_block_next next = {NULL, NULL, NULL};
    double *lam = NULL, *lrun = NULL, *ak = NULL, *am = NULL, *sgn = NULL;
    double *kc = NULL, *mc = NULL;
    rd_modes *R = NULL;
    int *keep = NULL;

    *modes = NULL;
    st = rd_sparse_check(c, K, "K");
    if (st == PZ_OK) st = rd_sparse_check(c, M, "M");
    if (st == PZ_OK && K->n != M->n)
        st = PZ_ERROR(c, PZ_ERR_INPUT, "K is %d x %d but M is %d x %d", K->n,
                      K->n, M->n, M->n);
    if (st == PZ_OK) st = rd_check_opts(c, o);
    if (st != PZ_OK) goto done;
    n = K->n;
    R = (rd_modes *)pz_calloc(c, 1, sizeof *R);
    if (R == NULL) { st = PZ_ERR_NOMEM; goto done; }
    R->n = n;

    /* Diagonal Rayleigh quotients e_j' K e_j / e_j' M e_j: bounds and scale */
    for (int j = 0; j < n; j++) {
        double kj = rd_diag(K, j), mj = rd_diag(M, j);
        if (!(mj > 0.0)) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "M(%d,%d) = %g: the mass matrix is"
                          " not positive definite (a DOF without mass)",
                          j + 1, j + 1, mj);
            goto done;
        }
        if (kj < 0.0) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "K(%d,%d) = %g < 0: the stiffness"
                          " matrix is not positive semi-definite", j + 1,
                          j + 1, kj);
            goto done;
        }
        if (kj / mj > rmax) rmax = kj / mj;
    }
    if (!(rmax > 0.0)) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "K has a zero diagonal: no stiffness");
        goto done;
    }

    /* The shift, and how many modes */
    if (o->select == RD_SELECT_BAND) lam_b = pow(2.0 * M_PI * o->fmax_hz, 2.0);
    sigma = rd_modes_shift(o, rmax, lam_b);
    R->sigma = sigma;
    if (o->select == RD_SELECT_BAND) {
        t = rd_now();
        st = rd_modes_count_below(c, K, M, lam_b, &nb);
        R->t_inertia += rd_now() - t;
        if (st != PZ_OK) goto done;
        count_shift = lam_b;
        cnt = nb;
    }
    st = rd_modes_want(c, o, n, nb, &want);
    if (st != PZ_OK) goto done;

    lrun = (double *)pz_malloc(c, (size_t)n, sizeof *lrun);
    lam = (double *)pz_malloc(c, (size_t)n, sizeof *lam);
    if (lrun == NULL || lam == NULL) { st = PZ_ERR_NOMEM; goto done; }

    need = want;
    for (;;) {
        rd_lanczos_in in;
        int nconv = 0, nev = need, below;
        long nops = 0;
        double tsol = 0.0;

        if (F == NULL) {                 /* first run, or freed for MUMPS */
            st = rd_factor_shifted(c, K, M, sigma, &F, R);
            if (st != PZ_OK) goto done;
        }
        if (nev > n - 1 - nf) nev = n - 1 - nf;
        if (nev < 1) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "missed mode: %ld eigenvalues"
                          " below %g rad^2/s^2 by the inertia count, but no"
                          " room is left in the %d-DOF model after %d found",
                          cnt, count_shift, n, nf);
            goto done;
        }
        memset(&in, 0, sizeof in);
        in.F = F;
        in.M = M;
        in.sigma = sigma;
        in.nev = nev;
        in.ncv = o->ncv > 0 ? o->ncv : (2 * nev + 1 > nev + 20 ? 2 * nev + 1
                                                                : nev + 20);
        in.block = o->block == RD_BLOCK_AUTO ? RD_BLOCK_SIZE(nev) : o->block;
        /* blocks need room: the basis and its residual block within the
         * n - nf dimensions left by the deflated vectors */
        if (in.block > 0 && n - nf < nev + 3 * in.block) in.block = 0;
        if (in.block > 0 && o->ncv == 0) {
            /* a wider basis, up to 3.5 nev, while it stays within 0.45 of
             * the bytes of K, M (16 per stored entry) and L: at 4.1e5 DOF,
             * 50 pairs, 160 columns instead of 152 take 216 vectors
             * instead of 232 (176: 208), Lanczos 16.3 s against 17.8;
             * at 1e5 DOF the limit keeps 152, where peak memory is
             * already 1.95x of K, M and L */
            const int p = in.block;
            double kml = 16.0 * (double)(K->p[n] + M->p[n]) +
                         8.0 * rd_factor_nnz(F);
            int wide = (7 * nev / 2 + p - 1) / p * p;
            int fit = (int)(0.45 * kml / (8.0 * (double)n)) / p * p;
            in.ncv = RD_BLOCK_NCV(nev, p);
            if (wide > fit) wide = fit;
            if (wide > in.ncv) in.ncv = wide;
        }
        if (in.block > 0) {
            in.ncv = (in.ncv + in.block - 1) / in.block * in.block;
            if (in.ncv < nev + 2 * in.block) in.ncv = nev + 2 * in.block;
            while (in.ncv + in.block > n - nf) in.ncv -= in.block;
        }
        if (in.ncv > n) in.ncv = n;
        if (in.ncv <= nev) in.ncv = nev + 1;
        in.tol = o->lanczos_tol;
        in.maxit = o->maxit;
        if (nf > 0) {
            in.defl = Phi;
            in.Mdefl = MPhi;
        }
        {
            /* memory budget (core/mem.h): Spectra's basis and work (two
             * n x ncv; the block path its three n x p blocks and Z), the
             * new pairs and Phi, K Phi, M Phi and their
             * concatenation (four n x (nf + nev)) */
            char what[200];
            snprintf(what, sizeof what, "reduce: the Lanczos basis (n = %d,"
                     " ncv = %d, %d + %d modes)", n, in.ncv, nf, nev);
            st = pz_mem_require(c, 8u * (uint64_t)n *
                                (2u * (uint64_t)in.ncv +
                                 4u * (uint64_t)in.block +
                                 4u * (uint64_t)(nf + nev)), what,
                                RD_MEM_HINT);
            if (st != PZ_OK) goto done;
        }
        t = rd_now();
        if (R->nruns == 0) R->block = in.block;
        if (in.block > 0)
            st = rd_block_run(c, &in, lrun, &V, &nconv, &nops, &tsol,
                              Phi == NULL ? &next : NULL);
        else
            st = rd_lanczos_run(c, &in, lrun, &V, &nconv, &nops, &tsol);
        R->t_lanczos += rd_now() - t;
        R->t_solve += tsol;
        R->nops += nops;
        R->nruns++;
        pz_log(c, 2, "reduce: Lanczos run %d: %d of %d pairs, %ld solves,"
               " %.2f s (factor %.2f s, %.3g entries)", R->nruns, nconv, nev,
               nops, rd_now() - t, R->t_factor, R->factor_nnz);
        if (st != PZ_OK) goto done;
        if (nconv < nev) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "Lanczos converged %d of %d"
                          " eigenpairs in %d restarts (sigma = %g, ncv = %d):"
                          " raise maxit or ncv, or move sigma", nconv, nev,
                          o->maxit, sigma, in.ncv);
            goto done;
        }
        /* Phi <- [Phi V] (the first run's V is Phi: no copy) */
        if (Phi == NULL) {
            Phi = V;
            V = NULL;
        } else {
            st = rd_hcat(c, Phi, V, &T);
            if (st != PZ_OK) goto done;
            pz_mat_free(c, &Phi);
            pz_mat_free(c, &V);
            Phi = T;
            T = NULL;
        }
        nf = Phi->n;
        pz_mat_free(c, &MPhi);
        st = pz_mat_new(c, n, nf, &MPhi);
        if (st == PZ_OK) st = rd_mat_mm(c, M, Phi, MPhi);
        if (st != PZ_OK) goto done;

        /* One step of inverse iteration on every vector found, Phi <- (K -
         * sigma M)^{-1} M Phi (one block solve, or after a first block
         * run without one: Phi diag(theta) + Z B from the Krylov relation,
         * rd_block_next; 20 full solves replaced by 8 back-solves for 20
         * modes in blocks of 8), then Rayleigh-Ritz on the lot (the step
         * acts column by column, so no Rayleigh-Ritz is needed before it).
         * Spectra's test bounds the residual of the shift-inverted
         * operator; in K phi - lambda M phi the vector's remaining
         * components along high modes are amplified by up to omega_max^2 /
         * omega^2.  One solve damps them by (lambda - sigma) /
         * (lambda_high - sigma).
         * The projections need no product with K: with Phi0 the vectors
         * before the solve, (K - sigma M) Phi = M Phi0, so K Phi = M Phi0
         * + sigma M Phi, to the solve's backward error (the same order as
         * the rounding of a product with K).  The residuals below are of
         * products with K and M made afresh from the final vectors. */
        if (next.Z != NULL && next.B->n == nf) {
            for (int j = 0; j < nf; j++)
                cblas_dscal(n, next.theta[j], &PZ_AT(Phi, 0, j), 1);
            cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, nf,
                        next.Z->n, 1.0, next.Z->x, n, next.B->x, next.B->m,
                        1.0, Phi->x, n);
        } else {
            st = rd_factor_solve(F, MPhi->x, Phi->x, nf);
            if (st != PZ_OK) goto done;
            R->nops += nf;
        }
        rd_block_next_free(c, &next);
        st = pz_mat_mul(c, 1, 0, Phi, MPhi, &Kr);    /* Phi' M Phi0     */
        if (st == PZ_OK) st = rd_mat_mm(c, M, Phi, MPhi);   /* M Phi  */
        if (st == PZ_OK) st = pz_mat_mul(c, 1, 0, Phi, MPhi, &Mr);
        if (st != PZ_OK) goto done;
        for (size_t q = 0; q < (size_t)nf * (size_t)nf; q++)
            Kr->x[q] += sigma * Mr->x[q];              /* Phi' K Phi      */
        st = rd_rayleigh_ritz(c, Phi, MPhi, Kr, Mr, lam);
        pz_mat_free(c, &Kr);
        pz_mat_free(c, &Mr);
        if (st != PZ_OK) goto done;

        /* Count what should be there (the Cholesky factor is freed first:
         * MUMPS's LDL' then does not add to the peak memory; a re-run
         * factors again) */
        if (o->select != RD_SELECT_BAND) {
            double lw = lam[want - 1];
            rd_factor_free(c, &F);
            count_shift = lw + RD_COUNT_GAP * (lw - sigma);
            t = rd_now();
            st = rd_modes_count_below(c, K, M, count_shift, &cnt);
            R->t_inertia += rd_now() - t;
            if (st != PZ_OK) goto done;
        }
        below = rd_below(lam, nf, count_shift);
        pz_log(c, 2, "reduce: inertia count %ld below %.6g Hz, Lanczos found"
               " %d", cnt, sqrt(fabs(count_shift)) / (2.0 * M_PI), below);
        if (cnt == below) break;
        if (cnt < below) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "Lanczos found %d eigenvalues below"
                          " %g rad^2/s^2, the inertia count only %ld: an"
                          " eigenvalue sits at the count point to rounding",
                          below, count_shift, cnt);
            goto done;
        }
        if (restarts >= o->max_restarts) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "missed mode: the inertia count"
                          " gives %ld eigenvalues below %g rad^2/s^2 (%g Hz),"
                          " Lanczos found %d after %d run(s)", cnt,
                          count_shift,
                          sqrt(fabs(count_shift)) / (2.0 * M_PI), below,
                          R->nruns);
            goto done;
        }
        restarts++;
        need = (int)(cnt - below);
    }
    R->nfound = nf;
    R->count_shift = count_shift;
    R->count_below = cnt;

    /* Which of the found pairs are kept (indices into lam / Phi) */
    keep = (int *)pz_malloc(c, (size_t)nf, sizeof *keep);
    if (keep == NULL) { st = PZ_ERR_NOMEM; goto done; }
    st = rd_modes_keep(c, o, lam, nf, cnt, rmax, keep, &r, &R->nrigid);
    if (st < 0) goto done;
    warned = st;
    st = PZ_OK;

    /* The kept pairs, signed, checked */
    R->r = r;
    R->number = (int *)pz_malloc(c, (size_t)r, sizeof(int));
    R->lambda = (double *)pz_malloc(c, (size_t)r, sizeof(double));
    R->freq_hz = (double *)pz_malloc(c, (size_t)r, sizeof(double));
    R->resid = (double *)pz_malloc(c, (size_t)r, sizeof(double));
    if (R->number == NULL || R->lambda == NULL || R->freq_hz == NULL ||
        R->resid == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    R->resid_floor = (double *)pz_malloc(c, (size_t)r, sizeof(double));
    sgn = (double *)pz_malloc(c, (size_t)r + 1, sizeof *sgn);
    ak = (double *)pz_malloc(c, (size_t)n * (size_t)(r < RD_MM_CHUNK ? r : RD_MM_CHUNK) + 1,
                             sizeof *ak);
    am = (double *)pz_malloc(c, (size_t)n * (size_t)(r < RD_MM_CHUNK ? r : RD_MM_CHUNK) + 1,
                             sizeof *am);
    kc = (double *)pz_malloc(c, (size_t)n * (size_t)(r < RD_MM_CHUNK ? r : RD_MM_CHUNK) + 1,
                             sizeof *kc);
    mc = (double *)pz_malloc(c, (size_t)n * (size_t)(r < RD_MM_CHUNK ? r : RD_MM_CHUNK) + 1,
                             sizeof *mc);
    if (R->resid_floor == NULL || ak == NULL || am == NULL || kc == NULL ||
        mc == NULL || sgn == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    knorm = rd_sparse_norm1(c, K);
    mnorm = rd_sparse_norm1(c, M);
    if (knorm < 0.0 || mnorm < 0.0) { st = PZ_ERR_NOMEM; goto done; }
    for (int k = 0; k < r; k++) {
        int j = keep[k], imax = 0;
        double l = lam[j], amax = 0.0, sg, rr = 0.0, nk = 0.0, nm = 0.0, np = 0.0;
        /* the kept vectors, signed, move to the front of Phi in place
         * (keep is ascending, j >= k: the columns still to be read lie
         * behind) and Phi becomes R->Phi: no copy of the modes */
        double *phi = &PZ_AT(Phi, 0, k);
        const double *src = &PZ_AT(Phi, 0, j), *kp, *mp;
        double fl = 0.0, den;
        const double *akv, *amv;
        /* a rigid-body mode's eigenvalue is 0: what the solver returns is
         * rounding noise of either sign (about 1e-16 max K_jj/M_jj), and
         * its sign would decide whether the mode gets damping (ss.c) */
        l = rd_modes_rigid_zero(l, rmax);
        for (int i = 0; i < n; i++)
            if (fabs(src[i]) > amax) { amax = fabs(src[i]); imax = i; }
        sg = src[imax] < 0.0 ? -1.0 : 1.0;
        sgn[k] = sg;
        if (k % RD_MM_CHUNK == 0) {
            /* K phi, |K| |phi|, M phi, |M| |phi| for this and the next
             * kept vectors (one pass over K and one over M per
             * RD_MM_CHUNK of them) */
            int b = r - k < RD_MM_CHUNK ? r - k : RD_MM_CHUNK;
            st = rd_sparse_mm(c, K, b, Phi->x, keep + k, kc, ak);
            if (st == PZ_OK) st = rd_sparse_mm(c, M, b, Phi->x, keep + k, mc, am);
            if (st != PZ_OK) goto done;
        }
        kp = kc + (size_t)(k % RD_MM_CHUNK) * (size_t)n;
        mp = mc + (size_t)(k % RD_MM_CHUNK) * (size_t)n;
        akv = ak + (size_t)(k % RD_MM_CHUNK) * (size_t)n;
        amv = am + (size_t)(k % RD_MM_CHUNK) * (size_t)n;
        for (int i = 0; i < n; i++) {
            double d = kp[i] - l * mp[i];          /* K phi - lambda M phi */
            double e = akv[i] + fabs(l) * amv[i];  /* its rounding scale   */
            phi[i] = sg * src[i];
            rr += d * d;
            fl += e * e;
            nk += kp[i] * kp[i];
            nm += mp[i] * mp[i];
            np += src[i] * src[i];
        }
        if (fabs(l) <= RD_RIGID_RTOL * rmax)     /* backward error         */
            den = (knorm + fabs(l) * mnorm) * sqrt(np);
        else
            den = sqrt(nk) + fabs(l) * sqrt(nm);
        R->resid[k] = sqrt(rr) / den;
        /* the residual cannot be resolved below the rounding error of
         * computing it, about eps || |K| |phi| + |lambda| |M| |phi| || */
        R->resid_floor[k] = RD_FLOOR_FACTOR * DBL_EPSILON * sqrt(fl) / den;
        R->number[k] = j + 1;
        R->lambda[k] = l;
        R->freq_hz[k] = sqrt(l > 0.0 ? l : 0.0) / (2.0 * M_PI);
        if (R->resid[k] > R->max_resid) R->max_resid = R->resid[k];
    }
    Phi->n = r;                               /* the kept, signed modes  */
    R->Phi = Phi;
    Phi = NULL;
    /* M-orthonormality of the kept set: max |Phi' M Phi - I|, with M phi_k
     * = s_k M Phi(:, keep[k]) (s_k the sign given to phi_k above): no new
     * product with M and no copy */
    {
        pz_mat *G = NULL;
        st = pz_mat_mul(c, 1, 0, R->Phi, MPhi, &G);         /* r x nf */
        if (st == PZ_OK)
            for (int j = 0; j < r; j++)
                for (int i = 0; i < r; i++) {
                    double e = fabs(sgn[j] * PZ_AT(G, i, keep[j]) -
                                    (i == j ? 1.0 : 0.0));
                    if (e > R->orth) R->orth = e;
                }
        pz_mat_free(c, &G);
        if (st != PZ_OK) goto done;
    }
    for (int k = 0; k < r; k++) {
        double lim = o->tol > R->resid_floor[k] ? o->tol : R->resid_floor[k];
        if (R->resid_floor[k] > R->max_floor) R->max_floor = R->resid_floor[k];
        if (!(R->resid[k] <= lim)) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "mode %d (%g Hz): relative"
                          " residual %.3g exceeds tol %.3g (and its rounding"
                          " floor %.3g)", R->number[k], R->freq_hz[k],
                          R->resid[k], o->tol, R->resid_floor[k]);
            goto done;
        }
    }
    if (!(R->orth <= o->tol)) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "the modes are not M-orthonormal:"
                      " max |Phi' M Phi - I| = %.3g exceeds tol %.3g", R->orth,
                      o->tol);
        goto done;
    }
    R->t_total = rd_now() - t0;
    pz_log(c, 2, "reduce: %d modes of %d DOFs in %.2f s: factor %.2f s,"
           " Lanczos %.2f s (solves %.2f s), inertia %.2f s, Rayleigh-Ritz,"
           " polish and checks %.2f s", r, n, R->t_total, R->t_factor,
           R->t_lanczos, R->t_solve, R->t_inertia,
           R->t_total - R->t_factor - R->t_lanczos - R->t_inertia);
    *modes = R;
    R = NULL;
    st = warned;
done:
    rd_block_next_free(c, &next);
    rd_factor_free(c, &F);
    pz_mat_free(c, &Phi);
    pz_mat_free(c, &Kr);
    pz_mat_free(c, &Mr);
    pz_mat_free(c, &MPhi);
    pz_mat_free(c, &V);
    pz_mat_free(c, &T);
    pz_free(c, lam);
    pz_free(c, lrun);
    pz_free(c, keep);
    pz_free(c, ak);
    pz_free(c, am);
    pz_free(c, kc);
    pz_free(c, mc);
    pz_free(c, sgn);
    rd_modes_free(c, &R);
    return st;
}

int rd_modes_check_band(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                        const rd_modes *modes, double fmax_hz)
{
    int st, found = 0;
    long cnt = 0;
    double lam_b;

    if (!(fmax_hz > 0.0 && isfinite(fmax_hz)))
        return PZ_ERROR(c, PZ_ERR_INPUT, "fmax = %g Hz: the band edge must be"
                        " positive", fmax_hz);
    lam_b = pow(2.0 * M_PI * fmax_hz, 2.0);
    st = rd_modes_count_below(c, K, M, lam_b, &cnt);
    if (st != PZ_OK) return st;
    for (int k = 0; k < modes->r; k++) found += modes->lambda[k] < lam_b;
    if (cnt > found)
        return PZ_ERROR(c, PZ_ERR_NUMERIC, "missed mode: the inertia count"
                        " gives %ld eigenvalues below %g Hz, the modes hold %d",
                        cnt, fmax_hz, found);
    return PZ_OK;
}

int rd_modes_subset(pz_ctx *c, const rd_modes *all, const rd_modes_opts *o,
                    rd_modes **sub)
{
    int st = PZ_OK, r = 0, n = all->n;
    int *keep = NULL;
    rd_modes *R = NULL;

    *sub = NULL;
    st = rd_check_opts(c, o);
    if (st != PZ_OK) return st;
    keep = (int *)pz_malloc(c, (size_t)(all->r > 0 ? all->r : 1), sizeof *keep);
    if (keep == NULL) return PZ_ERR_NOMEM;
    /* 'all' is complete below count_shift: only modes below it qualify */
    if (o->select == RD_SELECT_COUNT) {
        int k = o->count;
        if (k > all->r) { st = PZ_WARNING; goto done; }
        while (k < all->r && all->lambda[k] - all->lambda[k - 1] <=
               RD_COUNT_GAP * (all->lambda[k - 1] - all->sigma))
            k++;                                /* degenerate partners */
        if (k == all->r && all->lambda[k - 1] + RD_COUNT_GAP *
            (all->lambda[k - 1] - all->sigma) >= all->count_shift) {
            st = PZ_WARNING;                     /* a partner may lie beyond */
            goto done;
        }
        for (r = 0; r < k; r++) keep[r] = r;
    } else if (o->select == RD_SELECT_LIST) {
        if (o->list[o->nlist - 1] > all->r) { st = PZ_WARNING; goto done; }
        for (r = 0; r < o->nlist; r++) keep[r] = o->list[r] - 1;
    } else {
        double lam_b = pow(2.0 * M_PI * o->fmax_hz, 2.0);
        if (lam_b > all->count_shift) { st = PZ_WARNING; goto done; }
        for (int k = 0; k < all->r; k++)
            if (all->lambda[k] < lam_b) keep[r++] = k;
        if (r == 0) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "the band f < %g Hz holds no mode"
                          " (inertia count 0): raise fmax", o->fmax_hz);
            goto done;
        }
    }
    if (o->select == RD_SELECT_COUNT && r > o->count)
        PZ_WARN(c, "modes = %d: mode %d has %d degenerate partner(s), kept too"
                " (%d modes)", o->count, o->count, r - o->count, r);
    R = (rd_modes *)pz_calloc(c, 1, sizeof *R);
    if (R == NULL) { st = PZ_ERR_NOMEM; goto done; }
    *R = *all;                                  /* scalars; arrays below */
    R->r = r;
    R->number = (int *)pz_malloc(c, (size_t)r, sizeof(int));
    R->lambda = (double *)pz_malloc(c, (size_t)r, sizeof(double));
    R->freq_hz = (double *)pz_malloc(c, (size_t)r, sizeof(double));
    R->resid = (double *)pz_malloc(c, (size_t)r, sizeof(double));
    R->resid_floor = (double *)pz_malloc(c, (size_t)r, sizeof(double));
    R->Phi = NULL;
    R->nfound = r;
    if (R->number == NULL || R->lambda == NULL || R->freq_hz == NULL ||
        R->resid == NULL || R->resid_floor == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    st = pz_mat_new(c, n, r, &R->Phi);
    if (st != PZ_OK) goto done;
    R->max_resid = 0.0;
    R->nrigid = 0;
    for (int k = 0; k < r; k++) {
        int j = keep[k];
        R->nrigid += all->number[j] <= all->nrigid; /* rigid ones come first */
        R->number[k] = all->number[j];
        R->lambda[k] = all->lambda[j];
        R->freq_hz[k] = all->freq_hz[j];
        R->resid[k] = all->resid[j];
        R->resid_floor[k] = all->resid_floor ? all->resid_floor[j] : 0.0;
        if (R->resid[k] > R->max_resid) R->max_resid = R->resid[k];
        memcpy(&PZ_AT(R->Phi, 0, k), &PZ_AT(all->Phi, 0, j),
               (size_t)n * sizeof(double));
    }
    /* a subset of an M-orthonormal set: orth <= all->orth, kept as is */
    *sub = R;
    R = NULL;
    st = PZ_OK;
done:
    if (R != NULL) {                            /* error path */
        pz_free(c, R->number);
        pz_free(c, R->lambda);
        pz_free(c, R->freq_hz);
        pz_free(c, R->resid);
        pz_free(c, R->resid_floor);
        pz_mat_free(c, &R->Phi);
        pz_free(c, R);
    }
    pz_free(c, keep);
    return st;
}
