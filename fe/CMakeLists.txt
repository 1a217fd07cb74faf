# fe: Gmsh reader, laminated MITC shell element with piezoelectric patches,
# assembly, supports, channels, the fe stage and the static command.
add_library(pz_fe
  src/mesh.c
  src/shell.c
  src/assembly.c
  src/part.c
  src/stage.c
  )
add_library(piezoshell::fe ALIAS pz_fe)
target_include_directories(pz_fe PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(pz_fe PRIVATE _GNU_SOURCE)
# the element kernel and the assembly loop: -O3 (GCC vectorizes the small
# fixed-size loops of the 24 x 24 transformation; no fast-math, so the
# results are those of -O2: bench/fe/results.md)
set_source_files_properties(src/shell.c src/assembly.c PROPERTIES
  COMPILE_OPTIONS "$<$<CONFIG:Release,RelWithDebInfo>:-O3>")
target_link_libraries(pz_fe
  PUBLIC pz_core
  PRIVATE SuiteSparse::CHOLMOD LAPACKE::LAPACKE pz_warnings m)
# the command links fe_stage and the static command (cli/stages.c)
set_target_properties(pz_fe PROPERTIES PZ_PROVIDES_STAGE TRUE
                      PZ_PROVIDES_COMMANDS FE_STATIC)

# bench/fe: assembly benchmark (make bench), not a test
add_executable(bench_fe ${CMAKE_SOURCE_DIR}/bench/fe/bench_fe.c)
target_link_libraries(bench_fe PRIVATE pz_fe pz_warnings m)
target_compile_definitions(bench_fe PRIVATE _GNU_SOURCE)
