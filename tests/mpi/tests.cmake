# piezoshell-mpi tests (issue 8): only when the optional component is built
# (mpi/CMakeLists.txt), and never in the sanitizer build (MPI's own
# allocations read as leaks there; `make sanitize` configures with
# PIEZOSHELL_SANITIZE=ON).  They run `mpirun --oversubscribe` with 1 and 2
# ranks and compare with the CHOLMOD backend (`piezoshell reduce`) run in
# the same test.  Label: mpi (the funnel one also long).
set(PZ_UNITS_mpi)
if(PZ_MPI_BUILT AND TARGET piezoshell AND NOT PIEZOSHELL_SANITIZE)
  set(PZ_UNITS_mpi reduce funnel errors vtk)
  set(PZ_LIBS_mpi pz_core LAPACKE::LAPACKE z m)
  set(PZ_EXTRA_mpi_reduce mpi/mpi_compare.c)
  set(PZ_EXTRA_mpi_funnel mpi/mpi_compare.c)
  set(PZ_EXTRA_mpi_errors mpi/mpi_compare.c)
  set(PZ_EXTRA_mpi_vtk mpi/mpi_compare.c)
  set(PZ_LABELS_mpi_funnel long)
elseif(PIEZOSHELL_SANITIZE)
  message(STATUS "piezoshell-mpi tests: not registered in the sanitizer build")
endif()
