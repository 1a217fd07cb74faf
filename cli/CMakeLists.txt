# The piezoshell command.  Each module that is built contributes its stage;
# PZ_HAVE_<MODULE> tells cli/stages.c which ones exist.
# Until core's YAML, case and stage sources are all in the build, the
# command is not built (it needs them to link).
if(NOT PZ_CORE_COMPLETE)
  message(STATUS "piezoshell command: core incomplete, not built")
  return()
endif()
add_executable(piezoshell piezoshell.c stages.c)
target_link_libraries(piezoshell PRIVATE pz_core pz_warnings)
target_compile_definitions(piezoshell PRIVATE _GNU_SOURCE)
foreach(pair IN ITEMS "pz_fe;FE" "pz_reduce;REDUCE" "pz_design;DESIGN"
                      "pz_codegen;CODEGEN" "pz_runtime_host;SIM")
  list(GET pair 0 lib)
  list(GET pair 1 flag)
  if(TARGET ${lib})
    get_target_property(_stage_ok ${lib} PZ_PROVIDES_STAGE)
    if(_stage_ok)
      target_link_libraries(piezoshell PRIVATE ${lib})
      target_compile_definitions(piezoshell PRIVATE PZ_HAVE_${flag})
      get_target_property(_extra ${lib} PZ_PROVIDES_COMMANDS)
      if(_extra)
        foreach(cmdflag IN LISTS _extra)
          target_compile_definitions(piezoshell PRIVATE PZ_HAVE_${cmdflag})
        endforeach()
      endif()
    endif()
  endif()
endforeach()
