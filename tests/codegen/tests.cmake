# codegen unit tests (see tests/CMakeLists.txt for the loop that builds them)
set(PZ_UNITS_codegen realize golden emit fixed closedloop stage deploy funnel)
set(PZ_LIBS_codegen pz_codegen)
set(PZ_LABELS_codegen_deploy "deploy")
