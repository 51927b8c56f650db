cmake_minimum_required(VERSION 3.25)

# The version lives in one header; read it from there.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/include/pathmpc/version.hpp" _pathmpc_version_header)
foreach(_part MAJOR MINOR PATCH)
  string(REGEX MATCH "#define PATHMPC_VERSION_${_part} ([0-9]+)" _ "${_pathmpc_version_header}")
  set(_pathmpc_version_${_part} "${CMAKE_MATCH_1}")
endforeach()

project(pathmpc
  VERSION ${_pathmpc_version_MAJOR}.${_pathmpc_version_MINOR}.${_pathmpc_version_PATCH}
  DESCRIPTION "Model Predictive Control for path tracking and obstacle avoidance of car-like vehicles"
  HOMEPAGE_URL "https://example.invalid/pathmpc"
  LANGUAGES CXX)

option(PATHMPC_BUILD_TESTS "Build the pathmpc unit tests" ${PROJECT_IS_TOP_LEVEL})
option(PATHMPC_BUILD_EXAMPLES "Build the pathmpc examples and tools" ${PROJECT_IS_TOP_LEVEL})
option(PATHMPC_BUILD_BENCHMARKS "Build the pathmpc benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(PATHMPC_NATIVE "Compile tests, examples and benchmarks with -march=native" OFF)
option(PATHMPC_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_library(pathmpc INTERFACE)
add_library(pathmpc::pathmpc ALIAS pathmpc)
target_include_directories(pathmpc INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(pathmpc INTERFACE cxx_std_17)
target_link_libraries(pathmpc INTERFACE Eigen3::Eigen)

# Warnings for our own tests, examples and benchmarks only; never pushed onto consumers.
add_library(pathmpc_warnings INTERFACE)
target_compile_options(pathmpc_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)
if(PATHMPC_NATIVE)
  target_compile_options(pathmpc_warnings INTERFACE -march=native)
  # GCC 12 with AVX-512 reports -W(maybe-)uninitialized inside its own intrinsics
  # (_mm512_undefined_pd in avx512fintrin.h) wherever Eigen's vectorised reductions and product
  # kernels are inlined: a false positive (GCC PR 105593, fixed in GCC 13). It stays a warning
  # here; the default and CI test builds keep it an error, so real cases are still caught.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(pathmpc_warnings INTERFACE
      -Wno-error=maybe-uninitialized -Wno-error=uninitialized)
  endif()
endif()

# ---- install: headers, CMake package, pkg-config ---------------------------------------------
install(DIRECTORY include/pathmpc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS pathmpc EXPORT pathmpcTargets)
install(EXPORT pathmpcTargets
  NAMESPACE pathmpc::
  DESTINATION ${CMAKE_INSTALL_DATADIR}/pathmpc/cmake)
configure_package_config_file(cmake/pathmpcConfig.cmake.in
  ${PROJECT_BINARY_DIR}/pathmpcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/pathmpc/cmake)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pathmpcConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/pathmpcConfig.cmake ${PROJECT_BINARY_DIR}/pathmpcConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_DATADIR}/pathmpc/cmake)
configure_file(cmake/pathmpc.pc.in ${PROJECT_BINARY_DIR}/pathmpc.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/pathmpc.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)

if(PATHMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# Fuzz targets (clang) and their corpus replay (ctest fuzz_replay:*): tests/fuzz/README.md.
if(PATHMPC_BUILD_TESTS OR PATHMPC_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(PATHMPC_BUILD_EXAMPLES)
  add_subdirectory(examples)
  add_subdirectory(tools)
endif()
if(PATHMPC_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

add_subdirectory(docs)
