# codegen: realization, scaling, quantization, emitters and templates
# (see codegen/include/codegen/cg.h and docs/codegen.md).
set(CG_TEMPLATES
  ${CMAKE_CURRENT_SOURCE_DIR}/templates/ctrl.h.in
  ${CMAKE_CURRENT_SOURCE_DIR}/templates/ctrl_fixed.c.in
  ${CMAKE_CURRENT_SOURCE_DIR}/templates/ctrl_real.c.in
  ${CMAKE_CURRENT_SOURCE_DIR}/templates/ctrl_fixed_internal.h.in
  ${CMAKE_CURRENT_SOURCE_DIR}/templates/ctrl_real_internal.h.in
  ${CMAKE_CURRENT_SOURCE_DIR}/templates/vectors.h.in
  ${CMAKE_CURRENT_SOURCE_DIR}/templates/main.c.in
  ${CMAKE_CURRENT_SOURCE_DIR}/templates/CMakeLists.txt.in
  ${CMAKE_CURRENT_SOURCE_DIR}/templates/Makefile.in
  ${CMAKE_CURRENT_SOURCE_DIR}/templates/README.md.in)
set(CG_TPL_C ${CMAKE_CURRENT_BINARY_DIR}/cg_templates.c)
string(REPLACE ";" "|" CG_TEMPLATES_ARG "${CG_TEMPLATES}")
add_custom_command(OUTPUT ${CG_TPL_C}
  COMMAND ${CMAKE_COMMAND} -DOUT=${CG_TPL_C} -DTEMPLATES=${CG_TEMPLATES_ARG}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${CG_TEMPLATES} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "codegen: embedding templates" VERBATIM)

add_library(pz_codegen
  src/realize.c
  src/scale.c
  src/impl.c
  src/emit.c
  src/load.c
  src/stage.c
  ${CG_TPL_C})
add_library(piezoshell::codegen ALIAS pz_codegen)
target_include_directories(pz_codegen
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(pz_codegen PRIVATE _GNU_SOURCE
  CG_TOOL_VERSION="${PROJECT_VERSION}")
target_link_libraries(pz_codegen
  PUBLIC pz_core
  PRIVATE LAPACKE::LAPACKE pz_warnings m)
set_target_properties(pz_codegen PROPERTIES PZ_PROVIDES_STAGE TRUE)
