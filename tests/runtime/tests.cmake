# runtime unit tests (see tests/CMakeLists.txt for the loop that builds them)
# tests/support/rt_refctrl.c: the reference double controller (development
# stand-in for the generated code, same API contract).  The gen unit emits
# the synthetic design with the codegen module and runs the emitted code.
set(PZ_UNITS_runtime plant loop sim linux)
set(PZ_LIBS_runtime pz_runtime_host pz_runtime_linux pz_design m)
set(PZ_EXTRA_runtime_sim ${CMAKE_CURRENT_SOURCE_DIR}/support/rt_refctrl.c)
set(PZ_EXTRA_runtime_linux ${CMAKE_CURRENT_SOURCE_DIR}/support/rt_refctrl.c)
if(TARGET pz_codegen)
  list(APPEND PZ_UNITS_runtime gen stage hil)
  list(APPEND PZ_LIBS_runtime pz_codegen)
  get_target_property(_rt_dsn_stage pz_design PZ_PROVIDES_STAGE)
  get_target_property(_rt_cg_stage pz_codegen PZ_PROVIDES_STAGE)
  if(_rt_dsn_stage AND _rt_cg_stage)
    list(APPEND PZ_UNITS_runtime paper)
    # rt_paper_run.c: one paper experiment through the stages, shared by
    # paper (synthetic) and funnel (the case's three-sine comparison)
    set(PZ_EXTRA_runtime_paper ${CMAKE_CURRENT_LIST_DIR}/rt_paper_run.c)
    # funnel: the nominal case on the funnel through the whole command
    # (fe ... sim, gmsh) and the case's three-sine comparison of the f1
    # and f1-f3 designs (fe, reduce, two design -> codegen -> sim)
    if(TARGET pz_fe AND TARGET pz_reduce)
      list(APPEND PZ_UNITS_runtime funnel)
      set(PZ_EXTRA_runtime_funnel ${CMAKE_CURRENT_LIST_DIR}/rt_paper_run.c)
    endif()
  endif()
  set(PZ_EXTRA_runtime_gen ${CMAKE_CURRENT_SOURCE_DIR}/support/rt_refctrl.c)
endif()
# hil: the plant process on its own clock, ~8 s of wall time (two runs at
# 1 kHz), little CPU
# paper: three design -> codegen -> sim pipelines, ~4 s (~10 s under the
# sanitizers): part of the normal suite
