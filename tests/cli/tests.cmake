# Tests of the piezoshell command itself (run the built program).
set(PZ_UNITS_cli cli)
set(PZ_LIBS_cli pz_core)
