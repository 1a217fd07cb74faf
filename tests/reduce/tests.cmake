# reduce unit tests (see tests/CMakeLists.txt for the loop that builds them)
set(PZ_UNITS_reduce modes ss participation stage modeview kernels)
set(PZ_LIBS_reduce pz_reduce LAPACKE::LAPACKE)
set(PZ_EXTRA_reduce_modes ${CMAKE_CURRENT_LIST_DIR}/rd_testmat.c)
set(PZ_EXTRA_reduce_ss ${CMAKE_CURRENT_LIST_DIR}/rd_testmat.c)
set(PZ_EXTRA_reduce_stage ${CMAKE_CURRENT_LIST_DIR}/rd_testmat.c)
# fe's verification cases through the solver: when fe is built
if(TARGET pz_fe)
  list(APPEND PZ_UNITS_reduce fe_cases energy)
  list(APPEND PZ_LIBS_reduce pz_fe)
  set(PZ_EXTRA_reduce_fe_cases ${CMAKE_CURRENT_LIST_DIR}/../fe/fe_testmesh.c)
  set(PZ_EXTRA_reduce_energy ${CMAKE_CURRENT_LIST_DIR}/../fe/fe_testmesh.c)
  # piezoshell calibrate on the plate case (gmsh; skipped without it)
  list(APPEND PZ_UNITS_reduce calibrate)
  # the same executable with "long": a .geo number (re-meshing) and the
  # funnel toward the paper's frequencies (about 2-4 minutes)
  add_test(NAME reduce.calibrate_long COMMAND test_reduce_calibrate long)
  set_tests_properties(reduce.calibrate_long PROPERTIES
    LABELS "reduce;long"
    SKIP_RETURN_CODE 77
    ENVIRONMENT "OMP_NUM_THREADS=1;OPENBLAS_NUM_THREADS=1;PZ_SOURCE_DIR=${CMAKE_SOURCE_DIR};PZ_BINARY_DIR=${CMAKE_BINARY_DIR};PZ_TEST_TMP=${CMAKE_BINARY_DIR}/tests/tmp/reduce.calibrate_long")
endif()
