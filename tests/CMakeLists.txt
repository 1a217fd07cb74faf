# Tests: one cmocka executable per unit, all registered by the one loop
# below.  Each module folder tests/<module>/ holds a tests.cmake that sets
#   PZ_UNITS_<module>   the units; unit u is built from test_<u>.c
#   PZ_LIBS_<module>    the libraries its tests link
#   PZ_LABELS_<module>_<unit>  (optional) CTest labels, e.g. "long"
#   PZ_EXTRA_<module>_<unit>   (optional) further sources of that unit
add_subdirectory(support)

set(PZ_TEST_MODULES core fe reduce design codegen runtime cli bad fuzz mpi)
foreach(mod IN LISTS PZ_TEST_MODULES)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${mod}/tests.cmake)
    continue()
  endif()
  include(${CMAKE_CURRENT_SOURCE_DIR}/${mod}/tests.cmake)
  foreach(unit IN LISTS PZ_UNITS_${mod})
    set(exe test_${mod}_${unit})
    add_executable(${exe} ${mod}/test_${unit}.c ${PZ_EXTRA_${mod}_${unit}})
    target_link_libraries(${exe} PRIVATE pz_test_support ${PZ_LIBS_${mod}}
                          cmocka::cmocka pz_warnings)
    target_compile_definitions(${exe} PRIVATE _GNU_SOURCE)
    set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                          ${CMAKE_BINARY_DIR}/tests)
    add_test(NAME ${mod}.${unit} COMMAND ${exe})
    set(labels ${mod})
    if(DEFINED PZ_LABELS_${mod}_${unit})
      list(APPEND labels ${PZ_LABELS_${mod}_${unit}})
    endif()
    set_tests_properties(${mod}.${unit} PROPERTIES
      LABELS "${labels}"
      SKIP_RETURN_CODE 77
      ENVIRONMENT "OMP_NUM_THREADS=1;OPENBLAS_NUM_THREADS=1;PZ_SOURCE_DIR=${CMAKE_SOURCE_DIR};PZ_BINARY_DIR=${CMAKE_BINARY_DIR};PZ_TEST_TMP=${CMAKE_BINARY_DIR}/tests/tmp/${mod}.${unit}")
  endforeach()
endforeach()
