# fuzz: every seed-corpus file and every crash reproducer, replayed
# through its harness by the normal (and the sanitizer) build.  The
# harnesses live in fuzz/ (fuzz/CMakeLists.txt); it is added here when the
# top-level CMakeLists.txt has not added it already.
if(NOT TARGET pz_fuzz_harness)
  add_subdirectory(${PROJECT_SOURCE_DIR}/fuzz ${PROJECT_BINARY_DIR}/fuzz)
endif()
set(PZ_UNITS_fuzz replay)
set(PZ_LIBS_fuzz pz_fuzz_harness)
