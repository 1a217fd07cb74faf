# reduce unit tests (see tests/CMakeLists.txt for the loop that builds them)
set(PZ_UNITS_reduce modes)
set(PZ_LIBS_reduce pz_reduce LAPACKE::LAPACKE)
set(PZ_EXTRA_reduce_modes ${CMAKE_CURRENT_LIST_DIR}/rd_testmat.c)
