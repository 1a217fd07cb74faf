/* mpi_compare.h: helpers of the piezoshell-mpi tests -- run the CHOLMOD
 * backend and piezoshell-mpi on a case, compare frequencies and shapes. */
#ifndef MPI_COMPARE_H
#define MPI_COMPARE_H

#include <stddef.h>

/* Run a shell command (stdout and stderr into out); the exit code, or -1. */
int mpit_run(const char *cmd, char *out, size_t size);
/* Fails the test unless out holds each of the '|'-separated words (cmd
 * names the run in the message). */
void mpit_expect_words(const char *cmd, const char *out, const char *words);
/* Write a copy of the plate case (meshes/plate) to path: the given name,
 * mesh path, reduce section ("{modes: 2}"), and the plate's geometry
 * numbers unless geometry is 0 (a .msh mesh). */
void mpit_write_plate_case(const char *path, const char *name,
                           const char *mesh, int geometry,
                           const char *reduce);
/* "piezoshell fe" + "piezoshell reduce" on case into dir (asserts exit 0). */
void mpit_seq(const char *casepath, const char *dir, const char *sets);
/* "mpirun -np np piezoshell-mpi reduce case -o dir [--shapes]" (asserts
 * exit 0). */
void mpit_mpi(const char *casepath, const char *dir, int np, int shapes,
              const char *sets);
/* freq_hz.mtx of dir_a/reduce/<sub> and dir_b/reduce/<sub> agree to rtol
 * (same count). Returns the largest relative difference. */
double mpit_freq(const char *dir_a, const char *dir_b, const char *sub,
                 double rtol);
/* Phi_m.mtx of seq and Phi_m.petsc of mpi span the same spaces, cluster by
 * cluster of (relatively) equal frequencies: the largest sine of the
 * principal angles below tol.  Returns it. */
double mpit_shapes(const char *seq, const char *mpi, double tol);

/* The strain-energy overlap (patches.<p>.energy, energy_abs,
 * score_energy, area_m2) of seq's and mpi's participation.yaml agree to
 * rtol relative, value by value.  Returns the largest relative
 * difference. */
double mpit_energy(const char *seq, const char *mpi, double rtol);
/* mpi's modes.pvtu (np pieces), modes.pvd and the pieces
 * modes/modes_p<r>.vtu, modes/mode_<k>_p<r>.vtu exist and parse; each
 * piece has the arrays of seq's modes.vtu, the pieces' cells add up to
 * its cells, and every mode_<k> value at a node equals seq's at the same
 * node tag up to the mode's sign, to tol times the mode's largest value.
 * Returns the largest such relative difference. */
double mpit_vtk(const char *seq, const char *mpi, int np, double tol);

/* seq's and mpi's data.mode_view.pictures list the same mode_<k>.png;
 * each is among mpi's manifest files (hash verified) and is a PNG
 * (signature, at least 1000 bytes); none in both means
 * data.mode_view.pictures_skipped in both.  Returns the count. */
int mpit_pictures(const char *seq, const char *mpi);

#endif
