cmake_minimum_required(VERSION 3.25)
project(pathmpc_consumer LANGUAGES CXX)

find_package(pathmpc CONFIG REQUIRED)

# The README's first example, built from its own file in the source tree (not a copy) against the
# installed package: what the README shows a user must work with what `cmake --install` gives.
set(PATHMPC_README_EXAMPLE "${CMAKE_CURRENT_SOURCE_DIR}/../../examples/00_readme.cpp"
    CACHE FILEPATH "examples/00_readme.cpp of the pathmpc source tree")
if(NOT EXISTS "${PATHMPC_README_EXAMPLE}")
  message(FATAL_ERROR "PATHMPC_README_EXAMPLE: no such file: ${PATHMPC_README_EXAMPLE}")
endif()
add_executable(readme_example "${PATHMPC_README_EXAMPLE}")
target_link_libraries(readme_example PRIVATE pathmpc::pathmpc)
