/* rd_seq_stubs.c: piezoshell-mpi compiles reduce's selection, state-space
 * and participation code (modes.c, ss.c, participation.c, stage.c for its
 * key table, block.c for the block Lanczos modes.c references) but must
 * not load sequential MUMPS (its symbols clash with the MPI MUMPS of
 * PETSc) nor needs Spectra: the two entry points of inertia.c
 * and lanczos.cpp that modes.c references are replaced by these, which the
 * program never reaches (its solves are in mpi/solve.c).  A call is an
 * internal error, never a silent result. */
#include "rd_internal.h"

int rd_inertia_count(pz_ctx *c, const pz_sparse *A, int64_t *neg)
{
    (void)A;
    *neg = 0;
    return PZ_ERROR(c, PZ_ERR_INTERNAL, "piezoshell-mpi has no sequential "
                    "MUMPS: the inertia count is mpi/solve.c's");
}

int rd_lanczos_run(pz_ctx *c, const rd_lanczos_in *in, double *lambda,
                   pz_mat **V, int *nconv, long *nops, double *t_solve)
{
    (void)in;
    (void)lambda;
    *V = NULL;
    *nconv = 0;
    *nops = 0;
    *t_solve = 0;
    return PZ_ERROR(c, PZ_ERR_INTERNAL, "piezoshell-mpi has no Spectra "
                    "Lanczos: the eigen-solve is mpi/solve.c's");
}
