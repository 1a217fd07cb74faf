/* inertia.c: the number of eigenvalues below a shift, from the inertia of
 * K - s M.
 *
 * Method: by Sylvester's law of inertia, the number of negative pivots of
 * an LDL' factorization of the symmetric A = K - s M equals the number of
 * eigenvalues of K phi = lambda M phi below s (M positive definite).  A is
 * indefinite, which CHOLMOD's LL' cannot factor; sequential MUMPS (Debian
 * libmumps-seq-dev) factors it with SYM = 2 (general symmetric, 1x1 and 2x2
 * pivots) and reports the count in INFOG(12).  A zero pivot means s is an
 * eigenvalue (to rounding): the caller moves s.
 *
 * Workspace: the lower triangle as 1-based int triplets (irn, jcn: 8 bytes
 * per entry) plus MUMPS's own factor.  MUMPS allocates through Fortran, not
 * through the context, so its memory is not counted there; only the triplet
 * arrays are.  The MPI build of MUMPS must not share a process with this
 * one (see cmake/FindMUMPS_seq.cmake).
 */
#include <limits.h>
#include <string.h>

#include <dmumps_c.h>

#include "rd_internal.h"

#define RD_MUMPS_JOB_INIT (-1)
#define RD_MUMPS_JOB_END (-2)
#define RD_MUMPS_COMM_WORLD (-987654)
#define ICNTL(k) icntl[(k) - 1]
#define INFOG(k) infog[(k) - 1]

int rd_inertia_count(pz_ctx *c, const pz_sparse *A, int64_t *neg)
{
    int st = PZ_OK, inited = 0;
    int64_t nnz = A->p[A->n], q = 0;
    MUMPS_INT *irn = NULL, *jcn = NULL;
    double *a = NULL;
    DMUMPS_STRUC_C id;

    *neg = -1;
    if (A->n > INT_MAX - 1) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "order %d too large for MUMPS", A->n);
        goto done;
    }
    irn = (MUMPS_INT *)pz_malloc(c, (size_t)nnz, sizeof *irn);
    jcn = (MUMPS_INT *)pz_malloc(c, (size_t)nnz, sizeof *jcn);
    a = (double *)pz_malloc(c, (size_t)nnz, sizeof *a);
    if (irn == NULL || jcn == NULL || a == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (int j = 0; j < A->n; j++)
        for (int64_t p = A->p[j]; p < A->p[j + 1]; p++, q++) {
            irn[q] = (MUMPS_INT)(A->i[p] + 1);   /* 1-based, lower triangle */
            jcn[q] = (MUMPS_INT)(j + 1);
            a[q] = A->x[p];
        }

    memset(&id, 0, sizeof id);
    id.comm_fortran = RD_MUMPS_COMM_WORLD;
    id.par = 1;                          /* the host works (sequential)     */
    id.sym = 2;                          /* general symmetric: LDL', 2x2    */
    id.job = RD_MUMPS_JOB_INIT;
    dmumps_c(&id);
    if (id.INFOG(1) < 0) {
        st = PZ_ERROR(c, PZ_ERR_INTERNAL, "MUMPS initialization failed"
                      " (INFOG(1) = %d)", (int)id.INFOG(1));
        goto done;
    }
    inited = 1;
    id.ICNTL(1) = -1;                    /* no output at all                */
    id.ICNTL(2) = -1;
    id.ICNTL(3) = -1;
    id.ICNTL(4) = 0;
    id.ICNTL(13) = 1;                    /* no ScaLAPACK root: exact count  */
    id.ICNTL(24) = 0;                    /* no null-pivot detection         */
    id.ICNTL(31) = 1;                    /* discard the factors as they are
                                            made: only the inertia is read
                                            (MUMPS 5 user's guide, ICNTL(31)),
                                            so the peak memory is the active
                                            fronts, not the whole factor    */
    id.ICNTL(7) = 2;                     /* AMF ordering: measured on the
                                            1e5-DOF shell panel, 0.6 s against
                                            6.9 s for the automatic choice
                                            (QAMD 0.7, AMD 2.2)             */
    id.n = (MUMPS_INT)A->n;
    id.nnz = (MUMPS_INT8)nnz;
    id.irn = irn;
    id.jcn = jcn;
    id.a = a;
    id.job = 4;                          /* analysis + factorization        */
    dmumps_c(&id);
    if (id.INFOG(1) == -9 || id.INFOG(1) == -8 || id.INFOG(1) == -13 ||
        id.INFOG(1) == -19) {
        st = PZ_ERROR(c, PZ_ERR_NOMEM, "MUMPS ran out of memory (INFOG(1) ="
                      " %d)", (int)id.INFOG(1));
        goto done;
    }
    if (id.INFOG(1) == -10) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "the shifted matrix is singular: the"
                      " count point is an eigenvalue");
        goto done;
    }
    if (id.INFOG(1) < 0) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "MUMPS factorization failed"
                      " (INFOG(1) = %d, INFOG(2) = %d)", (int)id.INFOG(1),
                      (int)id.INFOG(2));
        goto done;
    }
    *neg = (int64_t)id.INFOG(12);        /* negative pivots = inertia       */
done:
    if (inited) {
        id.job = RD_MUMPS_JOB_END;
        dmumps_c(&id);
    }
    pz_free(c, irn);
    pz_free(c, jcn);
    pz_free(c, a);
    return st;
}
