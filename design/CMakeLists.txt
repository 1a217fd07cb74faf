# The design module: ZOH, additional dynamics, DARE, LQ gain, Kalman
# estimator, controller assembly, analysis, and the 'design' stage
# (paper eq. 2.1-2.12; see docs/design.md).
add_library(pz_design
  src/expm.c
  src/intmodel.c
  src/dare.c
  src/lqg.c
  src/controller.c
  src/analysis.c
  src/linalg.c
  src/design.c
  src/truth.c
  src/stage.c
  )
add_library(piezoshell::design ALIAS pz_design)
target_include_directories(pz_design PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pz_design
  PUBLIC pz_core LAPACKE::LAPACKE
  PRIVATE pz_warnings m)
# the command line links this library for the 'design' stage (cli/)
set_target_properties(pz_design PROPERTIES PZ_PROVIDES_STAGE ON)
