# runtime unit tests (see tests/CMakeLists.txt for the loop that builds them)
set(PZ_UNITS_runtime plant loop)
set(PZ_LIBS_runtime pz_runtime_host pz_design m)
