# runtime unit tests (see tests/CMakeLists.txt for the loop that builds them)
# tests/support/rt_refctrl.c: the reference double controller (development
# stand-in for the generated code, same API contract).  The gen unit emits
# the synthetic design with the codegen module and runs the emitted code.
set(PZ_UNITS_runtime plant loop sim linux)
set(PZ_LIBS_runtime pz_runtime_host pz_runtime_linux pz_design m)
set(PZ_EXTRA_runtime_sim ${CMAKE_CURRENT_SOURCE_DIR}/support/rt_refctrl.c)
set(PZ_EXTRA_runtime_linux ${CMAKE_CURRENT_SOURCE_DIR}/support/rt_refctrl.c)
if(TARGET pz_codegen)
  list(APPEND PZ_UNITS_runtime gen stage)
  list(APPEND PZ_LIBS_runtime pz_codegen)
  set(PZ_EXTRA_runtime_gen ${CMAKE_CURRENT_SOURCE_DIR}/support/rt_refctrl.c)
endif()
