# The runtime module (see issue 7 and docs/sim.md).
#   pz_runtime_target  the target-side loop, HAL interface and fault handling:
#                      C99, no host dependency (no heap, stdio or libm)
#   pz_runtime_host    plant simulator, excitations, signal chain, the
#                      closed-loop simulation and (later) the sim stage
add_library(pz_runtime_target STATIC src/rt_loop.c)
add_library(piezoshell::runtime_target ALIAS pz_runtime_target)
target_include_directories(pz_runtime_target PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
set_target_properties(pz_runtime_target PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF
                      POSITION_INDEPENDENT_CODE ON)
target_link_libraries(pz_runtime_target PRIVATE pz_warnings)

add_library(pz_runtime_host
  src/rt_plant.c
  src/rt_signal.c
  src/rt_sim.c
  src/rt_gen.c
  src/rt_stage.c
  )
add_library(piezoshell::runtime_host ALIAS pz_runtime_host)
target_include_directories(pz_runtime_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(pz_runtime_host PRIVATE _GNU_SOURCE)
target_link_libraries(pz_runtime_host
  PUBLIC pz_core pz_runtime_target LAPACKE::LAPACKE
  PRIVATE pz_design pz_warnings m ${CMAKE_DL_LIBS})
# The command links the sim stage (const pz_stage_def rt_sim_stage).
set_target_properties(pz_runtime_host PROPERTIES PZ_PROVIDES_STAGE TRUE)

# runtime/targets/linux: the real-time harness (clock_nanosleep pacing,
# jitter histogram, the plant in a separate process over a socket pair in
# lock step) and rt_hil.c (the plant process on its own clock over UDP on
# 127.0.0.1: hardware in the loop).
add_library(pz_runtime_linux targets/linux/rt_linux.c targets/linux/rt_hil.c)
target_include_directories(pz_runtime_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/targets/linux)
target_compile_definitions(pz_runtime_linux PRIVATE _GNU_SOURCE)
target_link_libraries(pz_runtime_linux PUBLIC pz_runtime_host PRIVATE pz_warnings m)

# bench/sim: a simulated minute of the generated order-12 controller with the
# 20-mode truth model (not a test: run build/bin/bench_sim).
if(TARGET pz_codegen)
  add_executable(bench_sim ${PROJECT_SOURCE_DIR}/bench/sim/bench_sim.c)
  target_link_libraries(bench_sim PRIVATE pz_runtime_host pz_runtime_linux pz_codegen pz_warnings)
  target_compile_definitions(bench_sim PRIVATE
    PZ_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
endif()
