# fe unit tests (see tests/CMakeLists.txt for the loop that builds them)
set(PZ_UNITS_fe mesh element)
set(PZ_LIBS_fe pz_fe SuiteSparse::CHOLMOD LAPACKE::LAPACKE m)
