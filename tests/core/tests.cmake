# core unit tests (see tests/CMakeLists.txt for the loop that builds them)
set(PZ_UNITS_core ctx mem dense mm yaml case stage)
set(PZ_LIBS_core pz_core SuiteSparse::CHOLMOD)
