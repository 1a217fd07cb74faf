add_library(pz_test_support STATIC pz_test.c)
target_include_directories(pz_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pz_test_support PUBLIC pz_core cmocka::cmocka PRIVATE pz_warnings)
target_compile_definitions(pz_test_support PRIVATE _GNU_SOURCE)
