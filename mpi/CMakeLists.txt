# piezoshell-mpi (issue 8): fe + reduce on PETSc/SLEPc under MPI, an
# optional component, ON when pkg-config finds PETSc and SLEPc (Debian
# petsc-dev, slepc-dev).  It must not load sequential MUMPS (PETSc brings
# the MPI MUMPS, whose symbols clash): it links core and fe and compiles the
# parts of reduce it uses (selection, state space, participation, the
# stage's key table, and what modes.c references: block.c) from reduce/src, with the two MUMPS-seq/Spectra entry
# points replaced (rd_seq_stubs.c).  pz_reduce itself is unchanged.
option(PIEZOSHELL_MPI "Build piezoshell-mpi when PETSc and SLEPc are found" ON)
set(PZ_MPI_BUILT OFF PARENT_SCOPE)
if(NOT PIEZOSHELL_MPI)
  message(STATUS "piezoshell-mpi: OFF (PIEZOSHELL_MPI=OFF)")
  return()
endif()
pkg_check_modules(PETSC QUIET IMPORTED_TARGET PETSc)
pkg_check_modules(SLEPC QUIET IMPORTED_TARGET SLEPc)
find_package(MPI QUIET COMPONENTS C)
find_package(ZLIB QUIET)
if(NOT PETSC_FOUND OR NOT SLEPC_FOUND OR NOT MPI_C_FOUND OR NOT ZLIB_FOUND)
  set(_why "")
  if(NOT PETSC_FOUND)
    string(APPEND _why " PETSc (pkg-config PETSc)")
  endif()
  if(NOT SLEPC_FOUND)
    string(APPEND _why " SLEPc (pkg-config SLEPc)")
  endif()
  if(NOT MPI_C_FOUND)
    string(APPEND _why " MPI")
  endif()
  if(NOT ZLIB_FOUND)
    string(APPEND _why " zlib (the VTK pieces' compression)")
  endif()
  message(STATUS "piezoshell-mpi: OFF, not found:${_why} "
                 "(apt-get install petsc-dev slepc-dev zlib1g-dev)")
  return()
endif()
find_program(PZ_MPIEXEC NAMES mpirun mpiexec)
if(NOT PZ_MPIEXEC)
  message(STATUS "piezoshell-mpi: OFF, no mpirun/mpiexec found")
  return()
endif()
message(STATUS "piezoshell-mpi: ON (PETSc ${PETSC_VERSION}, SLEPc "
               "${SLEPC_VERSION}, ${PZ_MPIEXEC})")

set(_rd ${CMAKE_SOURCE_DIR}/reduce/src)
add_executable(piezoshell-mpi
  main.c comm.c assemble.c solve.c output.c rd_seq_stubs.c
  ${_rd}/shifted.c ${_rd}/factor.c ${_rd}/supersolve.c ${_rd}/block.c ${_rd}/modes.c ${_rd}/ss.c
  ${_rd}/participation.c ${_rd}/modeview.c ${_rd}/energy.c
  ${_rd}/stage.c)
target_include_directories(piezoshell-mpi PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR} ${_rd} ${CMAKE_SOURCE_DIR}/reduce/include)
target_compile_definitions(piezoshell-mpi PRIVATE _GNU_SOURCE)
find_package(Threads REQUIRED)
target_link_libraries(piezoshell-mpi PRIVATE pz_fe pz_core
  PkgConfig::SLEPC PkgConfig::PETSC MPI::MPI_C ZLIB::ZLIB SuiteSparse::CHOLMOD
  LAPACKE::LAPACKE Threads::Threads pz_warnings m)
set(PZ_MPI_BUILT ON PARENT_SCOPE)
set(PZ_MPIEXEC ${PZ_MPIEXEC} PARENT_SCOPE)
