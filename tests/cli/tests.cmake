# Tests of the piezoshell command itself (run the built program).
set(PZ_UNITS_cli cli memory interrupt)
set(PZ_LIBS_cli pz_core)
set(PZ_LABELS_cli_interrupt long)
