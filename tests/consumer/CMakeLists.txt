cmake_minimum_required(VERSION 3.25)
project(pathmpc_consumer LANGUAGES CXX)

# The README's first example, built from its own file in the source tree (not a copy) against the
# installed package: what the README shows a user must work with what `cmake --install` gives.
set(PATHMPC_README_EXAMPLE "${CMAKE_CURRENT_SOURCE_DIR}/../../examples/00_readme.cpp"
    CACHE FILEPATH "examples/00_readme.cpp of the pathmpc source tree")
if(NOT EXISTS "${PATHMPC_README_EXAMPLE}")
  message(FATAL_ERROR "PATHMPC_README_EXAMPLE: no such file: ${PATHMPC_README_EXAMPLE}")
endif()
# Whether the package was installed with pathmpc::instances (PATHMPC_INSTALL_INSTANCES).
option(PATHMPC_CONSUMER_INSTANCES "Build the example against pathmpc::instances too" ON)

# Header-only.
find_package(pathmpc CONFIG REQUIRED)
add_executable(readme_example "${PATHMPC_README_EXAMPLE}")
target_link_libraries(readme_example PRIVATE pathmpc::pathmpc)

if(PATHMPC_CONSUMER_INSTANCES)
  # With the instances compiled once, as the README shows.
  find_package(pathmpc CONFIG REQUIRED COMPONENTS instances)
  add_executable(readme_example_instances "${PATHMPC_README_EXAMPLE}")
  target_link_libraries(readme_example_instances PRIVATE pathmpc::instances)
  # A file whose Eigen aligns otherwise than the instances' must not compile (the test builds it
  # on its own and expects the refusal).
  add_executable(readme_example_other_alignment EXCLUDE_FROM_ALL "${PATHMPC_README_EXAMPLE}")
  target_link_libraries(readme_example_other_alignment PRIVATE pathmpc::instances)
  target_compile_definitions(readme_example_other_alignment PRIVATE EIGEN_MAX_ALIGN_BYTES=128)
endif()
