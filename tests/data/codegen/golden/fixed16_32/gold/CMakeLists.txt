# Build of the generated controller "gold" (piezoshell 0.1.0).
# The library gold is what a firmware project links; gold_example
# runs the test vectors (ctest).
cmake_minimum_required(VERSION 3.13)
project(gold C)

add_library(gold STATIC gold.c gold_data.c)
target_include_directories(gold PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(gold PROPERTIES C_STANDARD 99
  C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)

add_executable(gold_example main.c gold_vectors.c)
target_link_libraries(gold_example PRIVATE gold)
set_target_properties(gold_example PROPERTIES C_STANDARD 99
  C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)

enable_testing()
add_test(NAME gold_vectors COMMAND gold_example)
