add_library(pz_core
  src/ctx.c
  src/mem.c
  src/dense.c
  src/mm.c
  src/yaml.c src/case.c
  src/hash.c
  src/stage.c
  src/pipeline.c
  )
add_library(piezoshell::core ALIAS pz_core)
target_include_directories(pz_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(pz_core PRIVATE PZ_VERSION="${PROJECT_VERSION}" _GNU_SOURCE)
target_link_libraries(pz_core
  PUBLIC LAPACKE::LAPACKE m
  PRIVATE pz_warnings PkgConfig::YAML PkgConfig::XXHASH SuiteSparse::CHOLMOD)
# The command links the whole of core; set when every core source is listed.
set(PZ_CORE_COMPLETE ON PARENT_SCOPE)
