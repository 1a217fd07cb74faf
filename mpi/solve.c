/* solve.c: the modes on PETSc/SLEPc (pzm.h), with the semantics and the
 * checks of reduce/modes.h:
 *   - SLEPc EPS, generalized Hermitian (GHEP), Krylov-Schur, shift and
 *     invert at sigma < 0 (ST sinvert, KSP preonly, PC Cholesky by MUMPS);
 *     the shift as reduce picks it (-(2 pi 1 Hz)^2, -0.01 (2 pi fmax)^2
 *     for a band below 10 Hz, never closer to 0 than 1e-10 max K_jj/M_jj);
 *   - Rayleigh-Ritz on the pairs found (dsygvd on Phi' K Phi, Phi' M Phi),
 *     one step of inverse iteration with the same factorization, and
 *     Rayleigh-Ritz again, as reduce polishes;
 *   - no mode missed: the inertia of K - s M (MUMPS LDL', INFOG(12) through
 *     MatGetInertia) at the band edge, or just above the highest mode wanted
 *     (s = lambda_r + 1e-6 (lambda_r - sigma)); when SLEPc found fewer, it
 *     runs again asking for that many (at most 3 re-runs);
 *   - every kept pair's relative residual, judged against max(tol, its
 *     rounding floor 16 eps || |K||phi| + |lambda| |M||phi| || / den), and
 *     max |Phi' M Phi - I|; signs: largest entry positive.
 * Failure modes: those of rd_modes_compute (same words).
 */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include <lapacke.h>

#include "core/mem.h"
#include "pzm.h"
#include "rd_internal.h"

#define PZM_COUNT_GAP 1e-6
#define PZM_FLOOR_FACTOR 16.0
#define PZM_EPS_TOL 1e-10

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void vecs_free(Vec **v, int k, pz_ctx *c)
{
    if (*v == NULL) return;
    for (int j = 0; j < k; j++) VecDestroy(&(*v)[j]);
    PZ_FREE(c, v);
}

static int vecs_new(pz_ctx *c, pzm_model *m, int k, Vec **v)
{
    int st = PZ_OK;
    *v = (Vec *)pz_calloc(c, (size_t)(k > 0 ? k : 1), sizeof(Vec));
    st = pzm_agree(c, *v ? PZ_OK : PZ_ERR_NOMEM);
    if (st < 0) return st;
    for (int j = 0; j < k; j++) PZM_CALL(c, st, MatCreateVecs(m->K, &(*v)[j], NULL));
done:
    return st;
}

/* A KSP that factors A (Cholesky, MUMPS); inertia: set MUMPS for counts */
static int chol_ksp(pz_ctx *c, Mat A, int inertia, KSP *ksp, Mat *F)
{
    int st = PZ_OK;
    PC pc;
    PZM_CALL(c, st, KSPCreate(PETSC_COMM_WORLD, ksp));
    PZM_CALL(c, st, KSPSetOperators(*ksp, A, A));
    PZM_CALL(c, st, KSPSetType(*ksp, KSPPREONLY));
    PZM_CALL(c, st, KSPGetPC(*ksp, &pc));
    PZM_CALL(c, st, PCSetType(pc, PCCHOLESKY));
    PZM_CALL(c, st, PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
    PZM_CALL(c, st, PCFactorSetUpMatSolverType(pc));
    PZM_CALL(c, st, PCFactorGetMatrix(pc, F));
    if (inertia) {
        /* MUMPS reports the inertia in parallel only with ICNTL(13) = 1 */
        PZM_CALL(c, st, MatMumpsSetIcntl(*F, 13, 1));
        PZM_CALL(c, st, MatMumpsSetIcntl(*F, 24, 1));
    }
    PZM_CALL(c, st, KSPSetUp(*ksp));
    {
        PCFailedReason why;
        PZM_CALL(c, st, PCGetFailedReason(pc, &why));
        if (why != PC_NOERROR)
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "MUMPS factorization failed "
                          "(PCFailedReason %d)", (int)why);
        st = pzm_agree(c, st);         /* the reason is this rank's */
    }
done:
    return st;
}

/* A = K - s M (new) */
static int shifted(pz_ctx *c, pzm_model *m, double s, Mat *A)
{
    int st = PZ_OK;
    PZM_CALL(c, st, MatDuplicate(m->K, MAT_COPY_VALUES, A));
    if (s != 0.0)
        PZM_CALL(c, st, MatAXPY(*A, -s, m->M, DIFFERENT_NONZERO_PATTERN));
done:
    return st;
}

int pzm_count_below(pz_ctx *c, pzm_model *m, double s, long *count)
{
    int st = PZ_OK;
    Mat A = NULL, F = NULL;
    KSP ksp = NULL;
    PetscInt nneg = 0, nzero = 0, npos = 0;
    st = shifted(c, m, s, &A);
    if (st == PZ_OK) st = chol_ksp(c, A, 1, &ksp, &F);
    if (st != PZ_OK) goto done;
    PZM_CALL(c, st, MatGetInertia(F, &nneg, &nzero, &npos));
    if (nzero > 0)
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "K - s M is singular at s = %g "
                      "rad^2/s^2 (an eigenvalue at the count point to "
                      "rounding): shift the count point", s);
    *count = (long)nneg;
done:
    KSPDestroy(&ksp);
    MatDestroy(&A);
    return st;
}

/* G = X' Y (k x l, column-major) */
static int gram(pz_ctx *c, Vec *X, int k, Vec *Y, int l, double *G)
{
    int st = PZ_OK;
    for (int j = 0; j < l; j++)
        PZM_CALL(c, st, VecMDot(Y[j], k, X, G + (size_t)j * (size_t)k));
done:
    return st;
}

/* Rayleigh-Ritz on X (k vectors, replaced): lam ascending, X M-orthonormal */
static int rayleigh_ritz(pz_ctx *c, pzm_model *m, Vec *X, int k, double *lam)
{
    int st = PZ_OK, info;
    double *A = NULL, *B = NULL, *y = NULL;
    Vec *T = NULL, *Y = NULL;
    A = (double *)pz_malloc(c, (size_t)k * (size_t)k, sizeof(double));
    B = (double *)pz_malloc(c, (size_t)k * (size_t)k, sizeof(double));
    y = (double *)pz_malloc(c, (size_t)k, sizeof(double));
    st = pzm_agree(c, A && B && y ? PZ_OK : PZ_ERR_NOMEM);
    if (st < 0) goto done;
    st = vecs_new(c, m, k, &T);
    if (st == PZ_OK) st = vecs_new(c, m, k, &Y);
    if (st != PZ_OK) goto done;
    for (int j = 0; j < k; j++) PZM_CALL(c, st, MatMult(m->K, X[j], T[j]));
    st = gram(c, X, k, T, k, A);
    for (int j = 0; st == PZ_OK && j < k; j++)
        PZM_CALL(c, st, MatMult(m->M, X[j], T[j]));
    if (st == PZ_OK) st = gram(c, X, k, T, k, B);
    if (st != PZ_OK) goto done;
    for (int i = 0; i < k; i++)           /* symmetrize */
        for (int j = 0; j < i; j++) {
            double a = 0.5 * (A[i + j * k] + A[j + i * k]);
            double b = 0.5 * (B[i + j * k] + B[j + i * k]);
            A[i + j * k] = A[j + i * k] = a;
            B[i + j * k] = B[j + i * k] = b;
        }
    info = LAPACKE_dsygvd(LAPACK_COL_MAJOR, 1, 'V', 'L', k, A, k, B, k, lam);
    if (info != 0)
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "Rayleigh-Ritz: dsygvd failed "
                      "(info %d): the vectors found are dependent in M", info);
    st = pzm_agree(c, st);           /* every rank's own dsygvd */
    if (st < 0) goto done;
    for (int j = 0; j < k; j++) {
        PZM_CALL(c, st, VecSet(Y[j], 0.0));
        PZM_CALL(c, st, VecMAXPY(Y[j], k, A + (size_t)j * (size_t)k, X));
    }
    for (int j = 0; j < k; j++) PZM_CALL(c, st, VecCopy(Y[j], X[j]));
done:
    vecs_free(&T, k, c);
    vecs_free(&Y, k, c);
    pz_free(c, A);
    pz_free(c, B);
    pz_free(c, y);
    return st;
}

/* |A| for the rounding floors (a copy with absolute values) */
static int mat_abs(pz_ctx *c, Mat A, Mat *B)
{
    int st = PZ_OK;
    PetscBool seq;
    Mat parts[2] = {NULL, NULL};
    PZM_CALL(c, st, MatDuplicate(A, MAT_COPY_VALUES, B));
    PZM_CALL(c, st, PetscObjectTypeCompare((PetscObject)*B, MATSEQAIJ, &seq));
    if (seq) parts[0] = *B;
    else PZM_CALL(c, st, MatMPIAIJGetSeqAIJ(*B, &parts[0], &parts[1], NULL));
    for (int k = 0; k < 2; k++) {
        PetscScalar *a;
        MatInfo info;
        if (parts[k] == NULL) continue;
        PZM_CALL(c, st, MatGetInfo(parts[k], MAT_LOCAL, &info));
        PZM_CALL(c, st, MatSeqAIJGetArray(parts[k], &a));
        for (PetscInt q = 0; q < (PetscInt)info.nz_used; q++) a[q] = fabs(a[q]);
        PZM_CALL(c, st, MatSeqAIJRestoreArray(parts[k], &a));
    }
done:
    return st;
}

/* One SLEPc run for nev pairs nearest sigma: X (nev new vectors), lam;
 * then Rayleigh-Ritz, one inverse-iteration step, Rayleigh-Ritz. */
static int eps_run(pz_ctx *c, pzm_model *m, double sigma, int nev,
                   Vec **Xout, double *lam, int *nconv_out, double *tsolve)
{
    int st = PZ_OK;
    EPS eps = NULL;
    ST stt;
    KSP ksp;
    PC pc;
    PetscInt nconv = 0;
    Vec *X = NULL, t = NULL;
    double t0 = now();
    *Xout = NULL;
    PZM_CALL(c, st, EPSCreate(PETSC_COMM_WORLD, &eps));
    PZM_CALL(c, st, EPSSetOperators(eps, m->K, m->M));
    PZM_CALL(c, st, EPSSetProblemType(eps, EPS_GHEP));
    PZM_CALL(c, st, EPSSetType(eps, EPSKRYLOVSCHUR));
    PZM_CALL(c, st, EPSSetWhichEigenpairs(eps, EPS_TARGET_MAGNITUDE));
    PZM_CALL(c, st, EPSSetTarget(eps, sigma));
    PZM_CALL(c, st, EPSSetDimensions(eps, nev, PETSC_DEFAULT, PETSC_DEFAULT));
    PZM_CALL(c, st, EPSSetTolerances(eps, PZM_EPS_TOL, 1000));
    PZM_CALL(c, st, EPSGetST(eps, &stt));
    PZM_CALL(c, st, STSetType(stt, STSINVERT));
    PZM_CALL(c, st, STGetKSP(stt, &ksp));
    PZM_CALL(c, st, KSPSetType(ksp, KSPPREONLY));
    PZM_CALL(c, st, KSPGetPC(ksp, &pc));
    PZM_CALL(c, st, PCSetType(pc, PCCHOLESKY));
    PZM_CALL(c, st, PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
    PZM_CALL(c, st, EPSSetFromOptions(eps));
    PZM_CALL(c, st, EPSSolve(eps));
    PZM_CALL(c, st, EPSGetConverged(eps, &nconv));
    *nconv_out = (int)nconv;
    if (nconv < nev) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "Lanczos converged %d of %d "
                      "eigenpairs (SLEPc Krylov-Schur, sigma = %g): move "
                      "sigma, or ask for fewer modes", (int)nconv, nev, sigma);
        goto done;
    }
    st = vecs_new(c, m, nev, &X);
    if (st != PZ_OK) goto done;
    for (int j = 0; j < nev; j++) {
        PetscScalar kr;
        PZM_CALL(c, st, EPSGetEigenpair(eps, j, &kr, NULL, X[j], NULL));
        lam[j] = kr;
    }
    st = rayleigh_ritz(c, m, X, nev, lam);
    if (st != PZ_OK) goto done;
    /* one step of inverse iteration with the factorization of K - sigma M */
    PZM_CALL(c, st, MatCreateVecs(m->K, &t, NULL));
    for (int j = 0; j < nev; j++) {
        PZM_CALL(c, st, MatMult(m->M, X[j], t));
        PZM_CALL(c, st, KSPSolve(ksp, t, X[j]));
    }
    st = rayleigh_ritz(c, m, X, nev, lam);
    if (st != PZ_OK) goto done;
    *Xout = X;
    X = NULL;
done:
    *tsolve += now() - t0;
    VecDestroy(&t);
    vecs_free(&X, nev, c);
    EPSDestroy(&eps);
    return st;
}

void pzm_modes_free(pz_ctx *c, pzm_modes **p)
{
    pzm_modes *q;
    if (p == NULL || *p == NULL) return;
    q = *p;
    vecs_free(&q->phi, q->r, c);
    rd_modes_free(c, &q->md);
    pz_mat_free(c, &q->Bu);
    pz_mat_free(c, &q->Ew);
    pz_mat_free(c, &q->Bp);
    pz_mat_free(c, &q->Cy);
    pz_mat_free(c, &q->Cm);
    pz_mat_free(c, &q->Cp);
    pz_mat_free(c, &q->PKP);
    pz_mat_free(c, &q->PMP);
    PZ_FREE(c, p);
}

/* P(i, j) = phi_i . v_j (r x k), or with rows = 1 P(j, i) (k x r) */
static int project(pz_ctx *c, Vec *phi, int r, Vec *v, int k, int rows,
                   pz_mat **P)
{
    int st = pzm_agree(c, pz_mat_new(c, rows ? k : r, rows ? r : k, P));
    if (st != PZ_OK) return st;
    for (int i = 0; i < r; i++)
        for (int j = 0; j < k; j++) {
            PetscScalar d;
            PZM_CALL(c, st, VecDot(phi[i], v[j], &d));
            if (rows) PZ_AT(*P, j, i) = d;
            else PZ_AT(*P, i, j) = d;
        }
done:
    return st;
}

int pzm_modes_compute(pz_ctx *c, pzm_model *m, const rd_modes_opts *o,
                      pzm_modes **out)
{
    int st = PZ_OK, n = m->n, want, need, nf = 0, r = 0, restarts = 0;
    int *keep = NULL;
    double rmax = 0.0, sigma, lam_b = 0.0, count_shift = 0.0, t;
    double *lam = NULL, knorm = 0.0, mnorm = 0.0;
    long nb = 0, cnt = 0;
    Vec *X = NULL, dk = NULL, dm = NULL, w = NULL, aw = NULL, ap = NULL;
    Mat Kabs = NULL, Mabs = NULL;
    pzm_modes *R = NULL;
    rd_modes *md = NULL;
    int nruns = 0;

    *out = NULL;
    R = (pzm_modes *)pz_calloc(c, 1, sizeof *R);
    md = (rd_modes *)pz_calloc(c, 1, sizeof *md);
    if (R == NULL || md == NULL) {
        pz_free(c, md);
        md = NULL;
        st = PZ_ERR_NOMEM;
    } else R->md = md;
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    /* diagonal quotients: bounds and scale */
    {
        PetscInt loc;
        PetscReal mmin, kmin;
        PZM_CALL(c, st, MatCreateVecs(m->K, &dk, NULL));
        PZM_CALL(c, st, MatCreateVecs(m->K, &dm, NULL));
        PZM_CALL(c, st, MatGetDiagonal(m->K, dk));
        PZM_CALL(c, st, MatGetDiagonal(m->M, dm));
        PZM_CALL(c, st, VecMin(dm, &loc, &mmin));
        if (!(mmin > 0.0)) {
            int d = m->iperm[loc];
            st = PZ_ERROR(c, PZ_ERR_INPUT, "M(%d,%d) = %g: the mass matrix is"
                          " not positive definite (a DOF without mass)", d + 1,
                          d + 1, mmin);
            goto done;
        }
        PZM_CALL(c, st, VecMin(dk, &loc, &kmin));
        if (kmin < 0.0) {
            int d = m->iperm[loc];
            st = PZ_ERROR(c, PZ_ERR_INPUT, "K(%d,%d) = %g < 0: the stiffness"
                          " matrix is not positive semi-definite", d + 1, d + 1,
                          kmin);
            goto done;
        }
        PZM_CALL(c, st, VecPointwiseDivide(dk, dk, dm));
        PZM_CALL(c, st, VecMax(dk, NULL, &rmax));
        if (!(rmax > 0.0)) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "K has a zero diagonal: no "
                          "stiffness");
            goto done;
        }
    }
    if (o->select == RD_SELECT_BAND) lam_b = pow(2.0 * M_PI * o->fmax_hz, 2.0);
    sigma = rd_modes_shift(o, rmax, lam_b);
    md->sigma = sigma;
    if (o->select == RD_SELECT_BAND) {
        t = now();
        st = pzm_count_below(c, m, lam_b, &nb);
        R->t_inertia += now() - t;
        if (st != PZ_OK) goto done;
        count_shift = lam_b;
        cnt = nb;
    }
    st = rd_modes_want(c, o, n, nb, &want);
    if (st != PZ_OK) goto done;
    need = want;
    for (;;) {
        int nconv = 0, below = 0;
        if (need > n - 1) need = n - 1;
        lam = (double *)pz_realloc(c, lam, (size_t)need + 1, sizeof(double));
        st = pzm_agree(c, lam ? PZ_OK : PZ_ERR_NOMEM);
        if (st < 0) goto done;
        vecs_free(&X, nf, c);
        st = eps_run(c, m, sigma, need, &X, lam, &nconv, &R->t_solve);
        nruns++;
        R->nconv_total += nconv;
        if (st != PZ_OK) goto done;
        nf = need;
        pz_log(c, 2, "piezoshell-mpi: SLEPc run %d: %d pairs (%d converged)",
               nruns, nf, nconv);
        if (o->select != RD_SELECT_BAND) {
            double lw = lam[want - 1];
            count_shift = lw + PZM_COUNT_GAP * (lw - sigma);
            t = now();
            st = pzm_count_below(c, m, count_shift, &cnt);
            R->t_inertia += now() - t;
            if (st != PZ_OK) goto done;
        }
        for (int k = 0; k < nf; k++) below += lam[k] < count_shift;
        if (cnt == below) break;
        if (cnt < below) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "Lanczos found %d eigenvalues "
                          "below %g rad^2/s^2, the inertia count only %ld: an"
                          " eigenvalue sits at the count point to rounding",
                          below, count_shift, cnt);
            goto done;
        }
        if (restarts >= 3) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "missed mode: the inertia count"
                          " gives %ld eigenvalues below %g rad^2/s^2 (%g Hz),"
                          " Lanczos found %d after %d run(s)", cnt,
                          count_shift, sqrt(fabs(count_shift)) / (2.0 * M_PI),
                          below, nruns);
            goto done;
        }
        restarts++;
        need = nf + (int)(cnt - below);
    }
    md->nfound = nf;
    md->count_shift = count_shift;
    md->count_below = cnt;
    md->nruns = nruns;
    keep = (int *)pz_malloc(c, (size_t)nf + 1, sizeof *keep);
    st = keep ? rd_modes_keep(c, o, lam, nf, cnt, rmax, keep, &r, &md->nrigid)
              : PZ_ERR_NOMEM;
    st = pzm_agree(c, st < 0 ? st : PZ_OK);
    if (st < 0) goto done;
    st = PZ_OK;
    /* the kept pairs: signed, checked */
    R->r = r;
    md->n = r;
    md->r = r;
    md->number = (int *)pz_malloc(c, (size_t)r + 1, sizeof(int));
    md->lambda = (double *)pz_malloc(c, (size_t)r + 1, sizeof(double));
    md->freq_hz = (double *)pz_malloc(c, (size_t)r + 1, sizeof(double));
    md->resid = (double *)pz_malloc(c, (size_t)r + 1, sizeof(double));
    md->resid_floor = (double *)pz_malloc(c, (size_t)r + 1, sizeof(double));
    R->phi = (Vec *)pz_calloc(c, (size_t)r + 1, sizeof(Vec));
    if (!md->number || !md->lambda || !md->freq_hz || !md->resid ||
        !md->resid_floor || !R->phi)
        st = PZ_ERR_NOMEM;
    if (st == PZ_OK) st = pz_mat_eye(c, r, &md->Phi);
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    st = mat_abs(c, m->K, &Kabs);
    if (st == PZ_OK) st = mat_abs(c, m->M, &Mabs);
    if (st != PZ_OK) goto done;
    PZM_CALL(c, st, MatNorm(m->K, NORM_1, &knorm));
    PZM_CALL(c, st, MatNorm(m->M, NORM_1, &mnorm));
    PZM_CALL(c, st, MatCreateVecs(m->K, &w, NULL));
    PZM_CALL(c, st, MatCreateVecs(m->K, &aw, NULL));
    PZM_CALL(c, st, MatCreateVecs(m->K, &ap, NULL));
    for (int k = 0; k < r; k++) {
        int j = keep[k];
        double l = rd_modes_rigid_zero(lam[j], rmax), nk, nm, nr, np, fl,
               den, amax, sg = 0.0, mine = 0.0;
        PetscInt imax, lo, hi;
        Vec phi;
        PZM_CALL(c, st, VecDuplicate(X[j], &R->phi[k]));
        phi = R->phi[k];
        PZM_CALL(c, st, VecCopy(X[j], phi));
        /* sign: largest-magnitude entry positive */
        PZM_CALL(c, st, VecCopy(phi, ap));
        PZM_CALL(c, st, VecAbs(ap));
        PZM_CALL(c, st, VecMax(ap, &imax, &amax));
        PZM_CALL(c, st, VecGetOwnershipRange(phi, &lo, &hi));
        if (imax >= lo && imax < hi) {
            const PetscScalar *a;
            PZM_CALL(c, st, VecGetArrayRead(phi, &a));
            mine = a[imax - lo] < 0 ? -1.0 : 1.0;
            PZM_CALL(c, st, VecRestoreArrayRead(phi, &a));
        }
        MPI_Allreduce(&mine, &sg, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
        if (sg < 0) PZM_CALL(c, st, VecScale(phi, -1.0));
        /* residual */
        PZM_CALL(c, st, MatMult(m->K, phi, w));
        PZM_CALL(c, st, VecNorm(w, NORM_2, &nk));
        PZM_CALL(c, st, MatMult(m->M, phi, ap));
        PZM_CALL(c, st, VecNorm(ap, NORM_2, &nm));
        PZM_CALL(c, st, VecAXPY(w, -l, ap));
        PZM_CALL(c, st, VecNorm(w, NORM_2, &nr));
        PZM_CALL(c, st, VecNorm(phi, NORM_2, &np));
        if (l == 0.0)                       /* rigid: backward error */
            den = (knorm + fabs(l) * mnorm) * np;
        else
            den = nk + fabs(l) * nm;
        if (!(den > 0)) den = 1.0;
        /* floor: 16 eps || |K||phi| + |l| |M||phi| || / den */
        PZM_CALL(c, st, VecCopy(phi, ap));
        PZM_CALL(c, st, VecAbs(ap));
        PZM_CALL(c, st, MatMult(Kabs, ap, aw));
        PZM_CALL(c, st, MatMult(Mabs, ap, w));
        PZM_CALL(c, st, VecAXPY(aw, fabs(l), w));
        PZM_CALL(c, st, VecNorm(aw, NORM_2, &fl));
        fl = PZM_FLOOR_FACTOR * DBL_EPSILON * fl / den;
        md->number[k] = j + 1;
        md->lambda[k] = l;
        md->freq_hz[k] = sqrt(l > 0 ? l : 0) / (2.0 * M_PI);
        md->resid[k] = nr / den;
        md->resid_floor[k] = fl;
        if (md->resid[k] > md->max_resid) md->max_resid = md->resid[k];
        if (fl > md->max_floor) md->max_floor = fl;
        if (md->resid[k] > fmax(o->tol, fl)) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "mode %d (%.6g Hz): relative "
                          "residual %.3g exceeds tol %.3g (rounding floor "
                          "%.3g)", j + 1, md->freq_hz[k], md->resid[k], o->tol,
                          fl);
            goto done;
        }
    }
    /* projections */
    st = project(c, R->phi, r, m->Bu, m->nu, 0, &R->Bu);
    if (st == PZ_OK) st = project(c, R->phi, r, m->Ew, m->nw, 0, &R->Ew);
    if (st == PZ_OK) st = project(c, R->phi, r, m->Bp, m->np, 0, &R->Bp);
    if (st == PZ_OK) st = project(c, R->phi, r, m->Cy, m->ny, 1, &R->Cy);
    if (st == PZ_OK) st = project(c, R->phi, r, m->Cm, m->nm, 1, &R->Cm);
    if (st == PZ_OK) st = project(c, R->phi, r, m->Cp, m->np, 1, &R->Cp);
    if (st == PZ_OK) st = pz_mat_new(c, r, r, &R->PKP);
    if (st == PZ_OK) st = pz_mat_new(c, r, r, &R->PMP);
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    for (int j = 0; j < r; j++) {
        PZM_CALL(c, st, MatMult(m->K, R->phi[j], w));
        PZM_CALL(c, st, VecMDot(w, r, R->phi, &PZ_AT(R->PKP, 0, j)));
        PZM_CALL(c, st, MatMult(m->M, R->phi[j], w));
        PZM_CALL(c, st, VecMDot(w, r, R->phi, &PZ_AT(R->PMP, 0, j)));
    }
    md->orth = 0.0;
    for (int j = 0; j < r; j++)
        for (int i = 0; i < r; i++) {
            double e = fabs(PZ_AT(R->PMP, i, j) - (i == j ? 1.0 : 0.0));
            if (e > md->orth) md->orth = e;
        }
    if (md->orth > o->tol) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "the modes are not M-orthonormal: "
                      "max |Phi' M Phi - I| = %.3g exceeds tol %.3g", md->orth,
                      o->tol);
        goto done;
    }
    md->t_lanczos = R->t_solve;
    md->t_inertia = R->t_inertia;
    *out = R;
    R = NULL;
done:
    st = pzm_agree(c, st);
    if (R != NULL) {
        R->r = R->phi ? R->r : 0;
        pzm_modes_free(c, &R);
    }
    vecs_free(&X, nf, c);
    VecDestroy(&dk);
    VecDestroy(&dm);
    VecDestroy(&w);
    VecDestroy(&aw);
    VecDestroy(&ap);
    MatDestroy(&Kabs);
    MatDestroy(&Mabs);
    pz_free(c, lam);
    pz_free(c, keep);
    return st;
}

int pzm_static(pz_ctx *c, pzm_model *m, double s, pz_mat **D0, pz_mat **F0)
{
    int st = PZ_OK;
    Mat A = NULL, F = NULL;
    KSP ksp = NULL;
    Vec x = NULL;
    *D0 = *F0 = NULL;
    st = pz_mat_new(c, m->ny, m->nu, D0);
    if (st == PZ_OK) st = pz_mat_new(c, m->ny, m->nw, F0);
    st = pzm_agree(c, st);
    if (st == PZ_OK) st = shifted(c, m, s, &A);
    if (st == PZ_OK) st = chol_ksp(c, A, 0, &ksp, &F);
    if (st != PZ_OK) goto done;
    PZM_CALL(c, st, MatCreateVecs(m->K, &x, NULL));
    for (int t = 0; t < 2; t++) {
        Vec *b = t ? m->Ew : m->Bu;
        int k = t ? m->nw : m->nu;
        pz_mat *O = t ? *F0 : *D0;
        for (int j = 0; j < k; j++) {
            PZM_CALL(c, st, KSPSolve(ksp, b[j], x));
            for (int i = 0; i < m->ny; i++) {
                PetscScalar d;
                PZM_CALL(c, st, VecDot(m->Cy[i], x, &d));
                PZ_AT(O, i, j) = d;
            }
        }
    }
done:
    st = pzm_agree(c, st);
    VecDestroy(&x);
    KSPDestroy(&ksp);
    MatDestroy(&A);
    if (st < 0) {
        pz_mat_free(c, D0);
        pz_mat_free(c, F0);
    }
    return st;
}

int pzm_write_shapes(pz_ctx *c, pzm_model *m, const pzm_modes *p,
                     const int *cols, int ncols, const char *path)
{
    int st = PZ_OK;
    Vec nat = NULL;
    IS from = NULL, to = NULL;
    VecScatter sc = NULL;
    PetscViewer v = NULL;
    PetscInt *idx = NULL, nloc = m->rend - m->rstart;
    /* rank 0 writes the file (PETSc's binary viewer): whether it can is
     * agreed on first, as PETSc's open would fail on rank 0 alone */
    if (pzm_rank == 0) {
        FILE *f = fopen(path, "wb");
        if (f == NULL || fclose(f) != 0)
            st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot write: %s", path,
                          strerror(errno));
    }
    PZM_TRY(c, st, PetscMalloc1(nloc + 1, &idx));
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    PZM_CALL(c, st, VecCreateMPI(PETSC_COMM_WORLD, PETSC_DECIDE, m->n, &nat));
    for (PetscInt i = 0; i < nloc; i++) idx[i] = m->iperm[m->rstart + i];
    PZM_CALL(c, st, ISCreateStride(PETSC_COMM_WORLD, nloc, m->rstart, 1, &from));
    PZM_CALL(c, st, ISCreateGeneral(PETSC_COMM_WORLD, nloc, idx,
                                    PETSC_COPY_VALUES, &to));
    PZM_CALL(c, st, VecScatterCreate(p->phi[0], from, nat, to, &sc));
    PZM_CALL(c, st, PetscViewerBinaryOpen(PETSC_COMM_WORLD, path,
                                          FILE_MODE_WRITE, &v));
    PZM_CALL(c, st, PetscViewerBinarySetSkipInfo(v, PETSC_TRUE));
    for (int k = 0; k < ncols; k++) {
        PZM_CALL(c, st, VecScatterBegin(sc, p->phi[cols[k]], nat,
                                        INSERT_VALUES, SCATTER_FORWARD));
        PZM_CALL(c, st, VecScatterEnd(sc, p->phi[cols[k]], nat,
                                      INSERT_VALUES, SCATTER_FORWARD));
        PZM_CALL(c, st, VecView(nat, v));
    }
done:
    st = pzm_agree(c, st);
    PetscViewerDestroy(&v);
    VecScatterDestroy(&sc);
    ISDestroy(&from);
    ISDestroy(&to);
    VecDestroy(&nat);
    if (idx) PetscFree(idx);
    return st;
}
