# The reduce stage: shift-invert Lanczos (Spectra, the project's only C++,
# behind a C header) on a CHOLMOD factorization, inertia counts with
# sequential MUMPS, modal damping, state space (1.6)-(1.8), truth model,
# participation, mode pictures (modes.vtu, modes.pvd, PNG).
find_package(MUMPS_seq REQUIRED)
if(NOT TARGET Eigen3::Eigen OR NOT TARGET Spectra::Spectra)
  message(FATAL_ERROR "reduce needs Eigen3 and Spectra (apt-get install libeigen3-dev libspectra-dev)")
endif()
add_library(pz_reduce
  src/shifted.c
  src/factor.c
  src/supersolve.c
  src/inertia.c
  src/block.c
  src/lanczos.cpp
  src/modes.c
  src/ss.c
  src/participation.c
  src/modeview.c
  src/stage.c
  )
add_library(piezoshell::reduce ALIAS pz_reduce)
target_include_directories(pz_reduce PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(pz_reduce PRIVATE _GNU_SOURCE)
# Threads: supersolve.c's second thread in the block solves
find_package(Threads REQUIRED)
target_link_libraries(pz_reduce
  PUBLIC pz_core Threads::Threads
  PRIVATE pz_warnings SuiteSparse::CHOLMOD LAPACKE::LAPACKE Eigen3::Eigen
          Spectra::Spectra MUMPS::dmumps_seq)
# cli/ links the stage (rd_stage) when this is set
set_target_properties(pz_reduce PROPERTIES PZ_PROVIDES_STAGE TRUE)
# piezoshell calibrate (issue 4 item 9): fe in memory at every evaluation,
# so it is built when fe is
if(TARGET pz_fe)
  target_sources(pz_reduce PRIVATE src/calibrate.c src/energy.c)
  target_link_libraries(pz_reduce PRIVATE pz_fe)
  # the strain-energy overlap of participation.yaml (reduce/energy.h)
  target_compile_definitions(pz_reduce PRIVATE RD_HAVE_FE)
  set_target_properties(pz_reduce PROPERTIES PZ_PROVIDES_COMMANDS
                        REDUCE_CALIBRATE)
endif()
