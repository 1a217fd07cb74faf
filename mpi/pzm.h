/* pzm.h: what the files of piezoshell-mpi share (docs/mpi.md).
 *
 *   comm.c     status agreement across ranks, PETSc error wrapping
 *   assemble.c the distributed model: mesh on every rank, element
 *              partition (PETSc MatPartitioning, PT-Scotch), DOF ownership,
 *              K and M assembled into preallocated MPIAIJ matrices with
 *              fe's element routine (fe/part.h), B, E, C, Cm as vectors
 *   solve.c    SLEPc Krylov-Schur shift-and-invert (MUMPS), inertia counts
 *              (MUMPS), Rayleigh-Ritz, the checks of reduce/modes.h, and
 *              the modal projections the state space needs
 *   output.c   the VTK pieces of the shapes (--shapes), the mode
 *              pictures (rank 0) and the strain-energy overlap, from
 *              ghosted or gathered mode values
 *   main.c     the command, the stage folder (rank 0 writes)
 */
#ifndef PZM_H
#define PZM_H

#include <petscmat.h>
#include <petscksp.h>
#include <slepceps.h>

#include "core/case.h"
#include "core/ctx.h"
#include "core/dense.h"
#include "core/mm.h"
#include "fe/mesh.h"
#include "fe/model.h"
#include "fe/part.h"
#include "fe/stage.h"
#include "reduce/modes.h"

/* ---- comm.c ----------------------------------------------------------- */

/* The status every rank agrees on: the lowest (worst) of the ranks'; the
 * message of the lowest rank that failed is copied to every rank, with
 * " (rank R of N)" appended when not every rank failed.  Collective: every
 * rank-local failure (a file of its own, an allocation, a PETSc call that
 * is not collective) goes through it before the next collective call. */
int pzm_agree(pz_ctx *c, int st);
/* Record a PETSc error code (nonzero) as PZ_ERR_NUMERIC naming the call. */
int pzm_petsc_error(pz_ctx *c, PetscErrorCode ierr, const char *call,
                    const char *file, int line);
/* A PETSc error inside a sequence of collective calls: the other ranks may
 * be waiting in the next one, so no status can be agreed on.  Prints the
 * error with the rank on stderr, removes the stage's tmp folder
 * (pzm_tmpdir, best effort; the final folder is never touched) and ends
 * the job with MPI_Abort (exit 1).  Never returns. */
void pzm_petsc_fatal(pz_ctx *c, PetscErrorCode ierr, const char *call,
                     const char *file, int line);
/* A collective PETSc call: an error aborts the job (pzm_petsc_fatal). */
#define PZM_CALL(c, st, call)                                             \
    do {                                                                  \
        PetscErrorCode ierr_ = (call);                                    \
        if (ierr_) { pzm_petsc_fatal((c), ierr_, #call, __FILE__,         \
                                     __LINE__);                           \
                     (st) = PZ_ERR_NUMERIC; goto done; }                  \
    } while (0)
/* A rank-local PETSc call (allocation, a sequential object, setting
 * values), made only while st is PZ_OK: an error becomes st, which the
 * caller agrees on (pzm_agree) before its next collective call. */
#define PZM_TRY(c, st, call)                                              \
    do {                                                                  \
        if ((st) == PZ_OK) {                                              \
            PetscErrorCode ierr_ = (call);                                \
            if (ierr_) (st) = pzm_petsc_error((c), ierr_, #call,          \
                                              __FILE__, __LINE__);        \
        }                                                                 \
    } while (0)

extern int pzm_rank, pzm_size;
/* The stage's tmp folder once the run has started ("" before). */
extern char pzm_tmpdir[4096];

/* ---- assemble.c ------------------------------------------------------- */

typedef struct pzm_model {
    fe_case_model *cm;       /* the case's fe model (every rank)           */
    fe_mesh *mesh;           /* the whole mesh (every rank)                */
    fe_layout *L;            /* fe's DOF numbering                         */
    fe_system *fin;          /* springs, stiffening, Bu Cy Ew Cm Bu_patch
                                Cy_patch in fe's numbering (every rank)     */
    int n;                   /* DOFs                                       */
    int *perm;               /* n: PETSc index of fe DOF d                 */
    int *iperm;              /* n: fe DOF of PETSc index i                 */
    PetscInt rstart, rend;   /* this rank's rows                           */
    int nelem_local;         /* shell elements assembled here              */
    int *mine;               /* nelem_local: their mesh indices, ascending */
    int nelem;               /* shell elements                             */
    double mass, area;       /* total translational mass, shell area       */
    const char *partitioner; /* "ptscotch", "current" (1 rank)             */
    long mallocs;            /* mallocs during assembly (0: preallocation
                                was exact or generous)                     */
    Mat K, M;
    int nu, nw, ny, nm, np;  /* actuators, shakers, sensors, meas, patches */
    Vec *Bu, *Ew, *Bp;       /* columns (nu, nw, np)                       */
    Vec *Cy, *Cm, *Cp;       /* rows as vectors (ny, nm, np)               */
    double t_mesh, t_partition, t_assemble;
} pzm_model;

/* Read the case's fe model and mesh (rank 0 reads or meshes it into
 * scratch_dir and broadcasts the file), number, partition and assemble.
 * Collective. */
int pzm_model_build(pz_ctx *c, const pz_case *cs, const char *scratch_dir,
                    pzm_model *m);
void pzm_model_free(pz_ctx *c, pzm_model *m);

/* ---- solve.c ---------------------------------------------------------- */

/* A solved set of modes: the distributed vectors and, on every rank, an
 * rd_modes in modal coordinates (n = r, Phi = I_r: the selection helpers
 * and the state-space builder of reduce then work on the small matrices),
 * with the projections of the model's inputs and outputs. */
typedef struct pzm_modes {
    int r;
    Vec *phi;                /* r distributed mass-normalized shapes       */
    rd_modes *md;            /* modal form, see above                      */
    pz_mat *Bu, *Ew, *Bp;    /* r x nu, r x nw, r x np: Phi' b             */
    pz_mat *Cy, *Cm, *Cp;    /* ny x r, nm x r, np x r: c Phi              */
    pz_mat *PKP, *PMP;       /* r x r: Phi' K Phi, Phi' M Phi              */
    double t_solve;          /* seconds in SLEPc                           */
    double t_inertia;        /* seconds in inertia counts                  */
    int nconv_total;         /* pairs SLEPc converged (all runs)           */
} pzm_modes;

/* The modes o selects (reduce/modes.h semantics and messages), then the
 * projections.  Collective. */
int pzm_modes_compute(pz_ctx *c, pzm_model *m, const rd_modes_opts *o,
                      pzm_modes **out);
void pzm_modes_free(pz_ctx *c, pzm_modes **p);

/* Eigenvalues of (K, M) below s (inertia of K - s M, MUMPS LDL').
 * Collective. */
int pzm_count_below(pz_ctx *c, pzm_model *m, double s, long *count);

/* The static responses for the residual flexibility: D0 = Cy A^{-1} Bu
 * (ny x nu), F0 = Cy A^{-1} Ew (ny x nw), A = K (shift 0) or K - s M.
 * Collective; the results on every rank. */
int pzm_static(pz_ctx *c, pzm_model *m, double s, pz_mat **D0, pz_mat **F0);

/* Write the shapes (in fe's DOF order) to path as consecutive PETSc binary
 * vectors.  Collective. */
int pzm_write_shapes(pz_ctx *c, pzm_model *m, const pzm_modes *p,
                     const int *cols, int ncols, const char *path);

/* ---- output.c --------------------------------------------------------- */

/* The mode shapes with --shapes in VTK's parallel format: each rank writes
 * the pieces of its own elements (modes/modes_p<rank>.vtu with every kept
 * mode, modes/mode_<k>_p<rank>.vtu with "displacement" scaled to a largest
 * translation of 1 over all ranks), rank 0 the masters modes.pvtu,
 * modes/mode_<k>.pvtu and modes.pvd with reduce's writers
 * (reduce/modeview.h); the pieces are VTK XML with zlib-compressed
 * appended binary data (output.c), reduce's arrays and types.  cols: the ncols pairs of p kept, freq_hz and number
 * theirs.  Collective. */
int pzm_write_modes_vtk(pz_ctx *c, pzm_model *m, const pzm_modes *p,
                        const int *cols, int ncols, const double *freq_hz,
                        const int *number, const char *dir);

/* The pictures mode_<k>.png of the first min(npic, ncols) kept pairs, as
 * `piezoshell reduce` draws them: those shapes alone are gathered to rank
 * 0 (VecScatterCreateToZero, one vector at a time), which draws them on
 * the whole mesh with reduce's renderer (rd_modes_pictures_write, gnuplot)
 * and leaves mode_<k>.png in dir, their data and script in dir/modes/
 * (mesh.dat, mode_<k>.dat, modes.gp).  *npng: pictures drawn (rank 0).
 * Returns PZ_WARNING on rank 0 (warning recorded, no pictures) when
 * gnuplot is missing or fails, as reduce.  Collective. */
int pzm_write_pictures(pz_ctx *c, pzm_model *m, const pzm_modes *p,
                       const int *cols, int ncols, const double *freq_hz,
                       const int *number, int npic, const char *dir,
                       int *npng);

/* The strain-energy overlap of reduce/energy.h for the first P of the
 * ncols kept pairs: each rank the raw terms of its own elements
 * (rd_patch_energy_raw, ghosted mode values), summed; then divided by
 * lambda.  *energy (np x P) and *area (np) new, on every rank.
 * Collective. */
int pzm_patch_energy(pz_ctx *c, pzm_model *m, const pzm_modes *p,
                     const int *cols, const double *lambda, int P,
                     pz_mat **energy, double **area);

#endif /* PZM_H */
