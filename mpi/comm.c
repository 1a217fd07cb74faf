/* comm.c: one status for all ranks, PETSc errors as piezoshell errors. */
#include <stdio.h>
#include <string.h>

#include "core/stage.h"
#include "pzm.h"

int pzm_rank = 0, pzm_size = 1;
char pzm_tmpdir[4096] = "";

int pzm_agree(pz_ctx *c, int st)
{
    int worst = st, who, me, bad = st < 0, nbad = 0;
    char msg[PZ_MSG_LEN];
    MPI_Allreduce(&st, &worst, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
    if (worst >= 0) return st < 0 ? worst : st;
    me = st == worst ? pzm_rank : pzm_size;
    MPI_Allreduce(&me, &who, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
    MPI_Allreduce(&bad, &nbad, 1, MPI_INT, MPI_SUM, PETSC_COMM_WORLD);
    if (pzm_rank == who) {
        memcpy(msg, c->msg, PZ_MSG_LEN);
        msg[PZ_MSG_LEN - 1] = '\0';
        if (nbad < pzm_size) {          /* say which rank failed */
            size_t len = strlen(msg);
            snprintf(msg + len, PZ_MSG_LEN - len, " (rank %d of %d)", who,
                     pzm_size);
        }
    }
    MPI_Bcast(msg, PZ_MSG_LEN, MPI_CHAR, who, PETSC_COMM_WORLD);
    msg[PZ_MSG_LEN - 1] = '\0';
    memcpy(c->msg, msg, PZ_MSG_LEN);
    c->status = worst;
    return worst;
}

int pzm_petsc_error(pz_ctx *c, PetscErrorCode ierr, const char *call,
                    const char *file, int line)
{
    const char *text = NULL, *base = strrchr(file, '/');
    PetscErrorMessage(ierr, &text, NULL);
    if (ierr == PETSC_ERR_MEM)
        return PZ_ERROR(c, PZ_ERR_NOMEM, "PETSc: out of memory in %s", call);
    return PZ_ERROR(c, PZ_ERR_NUMERIC, "PETSc error %d (%s) in %s (mpi/%s:%d)",
                    (int)ierr, text ? text : "?", call, base ? base + 1 : file,
                    line);
}

void pzm_petsc_fatal(pz_ctx *c, PetscErrorCode ierr, const char *call,
                     const char *file, int line)
{
    pzm_petsc_error(c, ierr, call, file, line);
    fprintf(stderr, "piezoshell-mpi: error: %s (rank %d of %d; a PETSc "
            "error in a collective call: aborting the job)\n", c->msg,
            pzm_rank, pzm_size);
    fflush(stderr);
    if (pzm_tmpdir[0] != '\0') pz_rmtree(c, pzm_tmpdir);
    MPI_Abort(PETSC_COMM_WORLD, 1);
}
