/* factor.c: the shift-invert operator's factorization, A = K - sigma M =
 * L L', by CHOLMOD's supernodal Cholesky with int64 indices (cholmod_l_*).
 *
 * A is positive definite whenever sigma < 0 and K is positive
 * semi-definite and M positive definite (free-free structures included), so
 * LL' suffices; it is several times faster than the general sparse LU that
 * Spectra's stock operator uses.  After cholmod_l_factorize the status is
 * ALWAYS read: CHOLMOD returns TRUE on a matrix that is not positive
 * definite, setting Common->status = CHOLMOD_NOT_POSDEF and L->minor < n.
 * Solves use cholmod_l_solve2 with the workspace (X, Y, E) kept in the
 * factor, so the Lanczos iteration allocates nothing per solve; blocks of
 * 8 or 16 right-hand sides of A x = b go to supersolve.c's kernels on the
 * same L where the CPU has them (1.4-1.5x faster there; see that file).
 * Allocation: SuiteSparse is routed through the context with
 * pz_suitesparse_install, so CHOLMOD's memory is counted and can be made to
 * fail in tests.
 */
#include <string.h>

#include <cblas.h>
#include <cholmod.h>

#include "rd_internal.h"
#include "core/mem.h"

#include <stdio.h>
#include <stdint.h>

struct rd_factor {
    pz_ctx *c;                /* context that owns the CHOLMOD memory       */
    cholmod_common cm;        /* CHOLMOD's options, status and workspace    */
    int started;              /* cholmod_l_start was called                 */
    cholmod_factor *L;        /* supernodal L, A(p,p) = L L'                */
    cholmod_dense *X, *Y, *E; /* solve2 result and workspace (reused)       */
    int64_t n;                /* order of A                                 */
    int kernel;               /* rd_factor_set_kernel: -1 auto, 0 CHOLMOD   */
    double *W;                /* row-major block for supersolve.c (n x Wp)  */
    int Wp;                   /* its width                                  */
    rd_super S;               /* L for supersolve.c, split for two threads  */
};

static int rd_cm_status(pz_ctx *c, const cholmod_common *cm, const char *what)
{
    if (cm->status == CHOLMOD_OUT_OF_MEMORY)
        return PZ_ERROR(c, PZ_ERR_NOMEM, "%s: CHOLMOD ran out of memory", what);
    return PZ_ERROR(c, PZ_ERR_INTERNAL, "%s: CHOLMOD status %d", what,
                    cm->status);
}

static int rd_factor_super_setup(rd_factor *F);

static void rd_wrap(const pz_sparse *A, cholmod_sparse *S)
{
    memset(S, 0, sizeof *S);
    S->nrow = (size_t)A->m;
    S->ncol = (size_t)A->n;
    S->nzmax = (size_t)A->p[A->n];
    S->p = A->p;
    S->i = A->i;
    S->x = A->x;
    S->stype = -1;                      /* lower triangle of a symmetric A  */
    S->itype = CHOLMOD_LONG;
    S->xtype = CHOLMOD_REAL;
    S->dtype = CHOLMOD_DOUBLE;
    S->sorted = 1;
    S->packed = 1;
}

/* X, Y (n x nrhs) and E (nrhs x maxesize) as cholmod_l_solve2 wants them
 * for a supernodal L (cholmod_solve.c: ensure_dense of each), so that a
 * solve allocates nothing. */
static int rd_factor_reserve(rd_factor *F, int nrhs)
{
    size_t n = (size_t)F->n, k = (size_t)nrhs, me = F->L->maxesize;
    if (F->X != NULL && F->X->ncol == k) return PZ_OK;
    pz_suitesparse_install(F->c);
    cholmod_l_free_dense(&F->X, &F->cm);
    cholmod_l_free_dense(&F->Y, &F->cm);
    cholmod_l_free_dense(&F->E, &F->cm);
    F->X = cholmod_l_allocate_dense(n, k, n, CHOLMOD_REAL, &F->cm);
    F->Y = cholmod_l_allocate_dense(n, k, n, CHOLMOD_REAL, &F->cm);
    F->E = cholmod_l_allocate_dense(k, me, k, CHOLMOD_REAL,
                                    &F->cm);
    if (F->X == NULL || F->Y == NULL || F->E == NULL) {
        cholmod_l_free_dense(&F->X, &F->cm);
        cholmod_l_free_dense(&F->Y, &F->cm);
        cholmod_l_free_dense(&F->E, &F->cm);
        return rd_cm_status(F->c, &F->cm, "cholmod_l_allocate_dense");
    }
    return PZ_OK;
}

int rd_factor_new(pz_ctx *c, const pz_sparse *A, rd_factor **Fout,
                  int64_t *bad_col)
{
    int st = PZ_OK, st0 = c->status;
    rd_factor *F = NULL;
    cholmod_sparse S;

    *Fout = NULL;
    if (bad_col != NULL) *bad_col = -1;
    F = (rd_factor *)pz_calloc(c, 1, sizeof *F);
    if (F == NULL) { st = PZ_ERR_NOMEM; goto done; }
    F->c = c;
    F->n = A->n;
    F->kernel = -1;
    pz_suitesparse_install(c);
    if (!cholmod_l_start(&F->cm)) {
        st = rd_cm_status(c, &F->cm, "cholmod_l_start");
        goto done;
    }
    F->started = 1;
    F->cm.print = 0;
    F->cm.error_handler = NULL;
    F->cm.supernodal = CHOLMOD_SUPERNODAL;
    F->cm.quick_return_if_not_posdef = 1;
    /* Ordering: CHOLMOD's default (AMD; METIS when AMD fills badly).
     * Measured on the 1e5-DOF shell panel: METIS alone halves nnz(L)
     * (11.6e6 against 22.5e6) and peak memory drops 362 -> 305 MB, but its
     * ordering costs 0.5-1.5 s more than the solves save at k = 20; to
     * revisit at 4e5 DOF and for block solves. */
    rd_wrap(A, &S);
    F->L = cholmod_l_analyze(&S, &F->cm);
    if (F->L != NULL && c->status == PZ_ERR_NOMEM && st0 != PZ_ERR_NOMEM) {
        /* CHOLMOD recovered from a failed allocation (another ordering):
         * under memory pressure we stop, as the allocator test expects */
        st = PZ_ERR_NOMEM;
        goto done;
    }
    if (F->L == NULL) {
        st = rd_cm_status(c, &F->cm, "cholmod_l_analyze");
        goto done;
    }
    {
        /* memory budget (core/mem.h), from the symbolic analysis: the
         * supernodal values and row indices of L, and CHOLMOD's workspace
         * (a dense block of the largest supernode, ~ 2 n) */
        char what[200];
        uint64_t need = 8u * ((uint64_t)F->L->xsize + (uint64_t)F->L->ssize
                              + 2u * (uint64_t)A->n +
                              (uint64_t)F->L->maxcsize);
        snprintf(what, sizeof what, "reduce: the Cholesky factor (n = %lld, "
                 "nnz(L) = %.3g by CHOLMOD's analysis)", (long long)A->n,
                 F->cm.lnz);
        st = pz_mem_require(c, need, what, RD_MEM_HINT);
        if (st != PZ_OK) goto done;
    }
    cholmod_l_factorize(&S, F->L, &F->cm);
    /* TRUE is returned on a matrix that is not positive definite: the
     * status and L->minor say so. */
    if (F->cm.status == CHOLMOD_NOT_POSDEF || F->L->minor < (size_t)A->n) {
        int64_t k = (int64_t)F->L->minor, j = k;
        if (F->L->Perm != NULL && k < A->n) j = ((int64_t *)F->L->Perm)[k];
        if (bad_col != NULL) *bad_col = j;
        st = PZ_ERR_NUMERIC;             /* the caller words the message    */
        goto done;
    }
    if (F->cm.status < CHOLMOD_OK) {
        st = rd_cm_status(c, &F->cm, "cholmod_l_factorize");
        goto done;
    }
    /* The solve workspace, allocated here (cholmod_l_solve2 reuses X, Y, E
     * of exactly these sizes): CHOLMOD 3.0's solve2 does not survive a
     * failed allocation of its own workspace. */
    st = rd_factor_reserve(F, 1);
    if (st == PZ_OK) st = rd_factor_super_setup(F);
    if (st != PZ_OK) goto done;
    if (!cholmod_l_allocate_work(0, 0, 0, &F->cm)) {
        st = rd_cm_status(c, &F->cm, "cholmod_l_allocate_work");
        goto done;
    }
    if (c->status == PZ_ERR_NOMEM && st0 != PZ_ERR_NOMEM) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    *Fout = F;
    F = NULL;
done:
    rd_factor_free(c, &F);
    return st;
}

int rd_factor_solve(rd_factor *F, const double *b, double *x, int nrhs)
{
    return rd_factor_solve_sys(F, RD_SOLVE_A, b, x, nrhs);
}

const int64_t *rd_factor_perm(const rd_factor *F)
{
    return (const int64_t *)F->L->Perm;
}

/* Right-hand sides per call of cholmod_l_solve2: its X and Y are n x nrhs
 * each, so wider blocks are solved in slices of this many columns (per
 * vector, 16 columns cost within 10 % of wider slices on the 3.6e5-DOF
 * funnel, and 50 at once would hold 2 x 146 MB of workspace there). */
#define RD_SOLVE_CHUNK 16

int rd_factor_set_kernel(rd_factor *F, int kernel)
{
    int old = F->kernel;
    F->kernel = kernel;
    return old;
}

static int rd_factor_kernel(const rd_factor *F, int p)
{
    if (F->kernel == 0 || !F->L->is_super || (p != 8 && p != 16)) return 0;
    if (F->kernel > 0) return rd_simd_supported(F->kernel) ? F->kernel : 0;
    return rd_super_kernel(p);
}

int rd_factor_rm_served(const rd_factor *F, int p)
{
    return rd_factor_kernel(F, p) > 0;
}

int rd_factor_solve_rm(rd_factor *F, int sys, double *X, int p)
{
    int k = rd_factor_kernel(F, p);
    if (k <= 0 || rd_super_solve(&F->S, k, sys, p, X) != 0)
        return PZ_ERROR(F->c, PZ_ERR_INTERNAL, "supersolve: no kernel serves"
                        " %d right-hand sides here", p);
    return PZ_OK;
}

/* supersolve.c's view of L, and its split for two threads when OpenBLAS
 * runs more than one (the user's OPENBLAS_NUM_THREADS holds for both) */
static int rd_factor_super_setup(rd_factor *F)
{
    const cholmod_factor *L = F->L;
    rd_super *S = &F->S;
    int st;
    memset(S, 0, sizeof *S);
    if (!L->is_super) return PZ_OK;
    S->nsuper = (int64_t)L->nsuper;
    S->super = (const int64_t *)L->super;
    S->pi = (const int64_t *)L->pi;
    S->px = (const int64_t *)L->px;
    S->s = (const int64_t *)L->s;
    S->x = (const double *)L->x;
    S->top = S->nsuper;
    S->threads = openblas_get_num_threads() >= 2 ? 2 : 1;
    if (rd_super_kernel(8) == 0) return PZ_OK;
    st = rd_super_plan(F->c, S, F->n);
    if (st != PZ_OK || S->split == 0) return st;
    S->Tp = 16;
    S->T = (double *)pz_malloc(F->c, (size_t)(F->n - S->super[S->top]) *
                               (size_t)S->Tp, sizeof *S->T);
    if (S->T == NULL) return PZ_ERR_NOMEM;
    {
        double below = 0.0, first = 0.0, all = 0.0;
        for (int64_t s = 0; s < S->nsuper; s++) {
            double e = rd_super_entries(S, s);
            all += e;
            if (s < S->top) below += e;
            if (s < S->split) first += e;
        }
        pz_log(F->c, 2, "reduce: block solves on %d thread(s); the"
               " supernodal tree splits %.0f%% / %.0f%% of L below a top"
               " of %.0f%%", S->threads, 100.0 * first / all,
               100.0 * (below - first) / all, 100.0 * (all - below) / all);
    }
    return PZ_OK;
}

int rd_factor_set_threads(rd_factor *F, int threads)
{
    int old = F->S.threads;
    F->S.threads = threads;
    return old;
}

int rd_factor_threads(const rd_factor *F)
{
    return F->S.threads >= 2 && F->S.split > 0 && F->S.T != NULL ? 2 : 1;
}

/* x = A^{-1} b by supersolve.c: b gathered into L's order and row-major,
 * both passes, scattered back (the two transposes cost 0.02 s of the 0.22
 * s for 8 right-hand sides at 4.1e5 DOF). */
static int rd_factor_solve_super(rd_factor *F, const double *b, double *x,
                                 int p)
{
    const int64_t n = F->n, *perm = (const int64_t *)F->L->Perm;
    double *W;
    int st;

    if (F->Wp < p) {
        pz_free(F->c, F->W);
        F->Wp = 0;
        F->W = (double *)pz_malloc(F->c, (size_t)n * (size_t)p, sizeof *W);
        if (F->W == NULL) return PZ_ERR_NOMEM;
        F->Wp = p;
    }
    W = F->W;
    for (int64_t i = 0; i < n; i++) {
        const int64_t pi = perm != NULL ? perm[i] : i;
        for (int r = 0; r < p; r++) W[i * p + r] = b[(int64_t)r * n + pi];
    }
    st = rd_factor_solve_rm(F, RD_SOLVE_A, W, p);
    if (st != PZ_OK) return st;
    for (int64_t i = 0; i < n; i++) {
        const int64_t pi = perm != NULL ? perm[i] : i;
        for (int r = 0; r < p; r++) x[(int64_t)r * n + pi] = W[i * p + r];
    }
    return PZ_OK;
}

int rd_factor_solve_sys(rd_factor *F, int sys, const double *b, double *x,
                        int nrhs)
{
    cholmod_dense B;
    if (nrhs > RD_SOLVE_CHUNK) {
        /* slices of equal width: a pass over L costs nearly as much for
         * 2 columns as for 16 (at 4e5 DOF 0.22 s against 0.57 s), so 50
         * go as 13 + 13 + 12 + 12, not 16 + 16 + 16 + 2 */
        const int ns = (nrhs + RD_SOLVE_CHUNK - 1) / RD_SOLVE_CHUNK;
        const int wd = (nrhs + ns - 1) / ns;
        for (int j0 = 0; j0 < nrhs; j0 += wd) {
            int k = nrhs - j0 < wd ? nrhs - j0 : wd;
            size_t off = (size_t)j0 * (size_t)F->n;
            int st = rd_factor_solve_sys(F, sys, b + off, x + off, k);
            if (st != PZ_OK) return st;
        }
        return PZ_OK;
    }
    if (sys == RD_SOLVE_A && rd_factor_rm_served(F, nrhs))
        return rd_factor_solve_super(F, b, x, nrhs);
    size_t nn = (size_t)F->n * (size_t)nrhs;
    int st = rd_factor_reserve(F, nrhs);

    if (st != PZ_OK) return st;
    memset(&B, 0, sizeof B);
    B.nrow = (size_t)F->n;
    B.ncol = (size_t)nrhs;
    B.nzmax = nn;
    B.d = (size_t)F->n;
    B.x = (void *)(uintptr_t)b;          /* CHOLMOD only reads B            */
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    pz_suitesparse_install(F->c);
    if (!cholmod_l_solve2(sys == RD_SOLVE_L ? CHOLMOD_L
                          : sys == RD_SOLVE_LT ? CHOLMOD_Lt : CHOLMOD_A,
                          F->L, &B, NULL, &F->X, NULL, &F->Y, &F->E, &F->cm))
        return rd_cm_status(F->c, &F->cm, "cholmod_l_solve2");
    memcpy(x, F->X->x, nn * sizeof *x);
    return PZ_OK;
}

double rd_factor_nnz(const rd_factor *F)
{
    if (F == NULL || F->L == NULL) return 0.0;
    if (F->L->is_super) {
        /* supernodal L stores xsize values (dense supernode blocks) */
        return (double)F->L->xsize;
    }
    return (double)F->L->nzmax;
}

int64_t rd_factor_n(const rd_factor *F) { return F->n; }

void rd_factor_free(pz_ctx *c, rd_factor **F)
{
    if (F == NULL || *F == NULL) return;
    if ((*F)->started) {
        pz_suitesparse_install(c);
        cholmod_l_free_dense(&(*F)->X, &(*F)->cm);
        cholmod_l_free_dense(&(*F)->Y, &(*F)->cm);
        cholmod_l_free_dense(&(*F)->E, &(*F)->cm);
        pz_free(c, (*F)->W);
        pz_free(c, (*F)->S.T);
        cholmod_l_free_factor(&(*F)->L, &(*F)->cm);
        cholmod_l_finish(&(*F)->cm);
    }
    PZ_FREE(c, F);
}
