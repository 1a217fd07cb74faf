# bad: the bad-input catalogue (tests/bad/<entry>/expect.txt), run through
# the built command by one driver.  The unit's own test (bad.catalogue)
# runs the entries that need no stage; bad.catalogue_<stage> runs those
# whose first 'needs:' is that stage, and reports "skipped" (77) while the
# stage is not built into piezoshell.
set(PZ_UNITS_bad catalogue)
set(PZ_LIBS_bad pz_core)
foreach(stage IN ITEMS fe reduce design codegen sim)
  add_test(NAME bad.catalogue_${stage}
           COMMAND test_bad_catalogue --needs ${stage})
  set_tests_properties(bad.catalogue_${stage} PROPERTIES
    LABELS "bad"
    SKIP_RETURN_CODE 77
    ENVIRONMENT "OMP_NUM_THREADS=1;OPENBLAS_NUM_THREADS=1;PZ_SOURCE_DIR=${CMAKE_SOURCE_DIR};PZ_BINARY_DIR=${CMAKE_BINARY_DIR};PZ_TEST_TMP=${CMAKE_BINARY_DIR}/tests/tmp/bad.catalogue_${stage}")
endforeach()
