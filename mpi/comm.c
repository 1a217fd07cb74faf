/* comm.c: one status for all ranks, PETSc errors as piezoshell errors. */
#include <stdio.h>
#include <string.h>

#include "pzm.h"

int pzm_rank = 0, pzm_size = 1;

int pzm_agree(pz_ctx *c, int st)
{
    int worst = st, who, me;
    char msg[PZ_MSG_LEN];
    MPI_Allreduce(&st, &worst, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
    if (worst >= 0) return st < 0 ? worst : st;
    me = st == worst ? pzm_rank : pzm_size;
    MPI_Allreduce(&me, &who, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
    if (pzm_rank == who) memcpy(msg, c->msg, PZ_MSG_LEN);
    MPI_Bcast(msg, PZ_MSG_LEN, MPI_CHAR, who, PETSC_COMM_WORLD);
    msg[PZ_MSG_LEN - 1] = '\0';
    if (pzm_rank != who) {
        memcpy(c->msg, msg, PZ_MSG_LEN);
        c->status = worst;
    }
    return worst;
}

int pzm_petsc_error(pz_ctx *c, PetscErrorCode ierr, const char *call,
                    int line)
{
    const char *text = NULL;
    PetscErrorMessage(ierr, &text, NULL);
    if (ierr == PETSC_ERR_MEM)
        return PZ_ERROR(c, PZ_ERR_NOMEM, "PETSc: out of memory in %s", call);
    return PZ_ERROR(c, PZ_ERR_NUMERIC, "PETSc error %d (%s) in %s (mpi/%d)",
                    (int)ierr, text ? text : "?", call, line);
}
