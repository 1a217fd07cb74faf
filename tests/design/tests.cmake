# design unit tests (see tests/CMakeLists.txt for the loop that builds them)
set(PZ_UNITS_design expm)
set(PZ_LIBS_design pz_design m)
