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
option(PATHMPC_BUILD_BENCHMARKS
  "Build the Google Benchmark suites (bench_micro, bench_qp) besides bench_closed_loop and qp_solve"
  ${PROJECT_IS_TOP_LEVEL})
option(PATHMPC_NATIVE "Compile pathmpc::instances, tests, examples and benchmarks with -march=native" OFF)
option(PATHMPC_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
option(PATHMPC_EXTERN_TEMPLATES
  "Compile the controller's templates once (pathmpc/instantiate.hpp) for tests, tools, benchmarks" ON)
# The Python module `pathmpc` (python/, docs/python.md): on at top level when pybind11, the Python
# headers and numpy are found (cmake/pathmpcPython.cmake); it wraps the tools' scenario and Monte
# Carlo libraries too, so it needs PATHMPC_BUILD_EXAMPLES. Never on for consumers.
set(_pathmpc_python_default OFF)
if(PROJECT_IS_TOP_LEVEL AND PATHMPC_BUILD_EXAMPLES AND NOT (DEFINED PATHMPC_BUILD_PYTHON AND
                                                            NOT PATHMPC_BUILD_PYTHON))
  include(cmake/pathmpcPython.cmake)
  set(_pathmpc_python_default ${PATHMPC_PYTHON_FOUND})
  if(NOT PATHMPC_PYTHON_FOUND)
    message(STATUS "pathmpc: Python bindings off: ${PATHMPC_PYTHON_REASON}")
  endif()
endif()
option(PATHMPC_BUILD_PYTHON "Build the Python module pathmpc (pybind11)" ${_pathmpc_python_default})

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

# ---- pathmpc::instances: the heavy templates compiled once ---------------------------------------
# A static library of the explicit instantiations for double and float (pathmpc/instantiate.hpp,
# one file each so that they compile in parallel). Linking it defines PATHMPC_EXTERN_TEMPLATES, so
# the files that include pathmpc declare those templates extern instead of compiling them again
# (docs/integration.md, "Build time"). Its objects and the code that uses them must agree on how
# Eigen lays out and allocates matrices, which the vector instruction set (-march), the EIGEN_*
# alignment macros and a sanitizer decide: the target carries this build's values as
# PATHMPC_INSTANCES_EIGEN_* definitions (read by cmake/pathmpcEigenAbi.cmake), and
# pathmpc/detail/instances_abi.hpp refuses to compile a file that sees others. With
# PATHMPC_NATIVE it carries -march=native too. The project's own tests, tools and benchmarks link
# it through pathmpc_instances when PATHMPC_EXTERN_TEMPLATES is on.
option(PATHMPC_INSTALL_INSTANCES
  "Build pathmpc::instances (the float and double instantiations, a static library) with the \
default target and install it with the package" ${PROJECT_IS_TOP_LEVEL})
include(cmake/pathmpcEigenAbi.cmake)
set(_pathmpc_instance_options)
if(PATHMPC_NATIVE)
  set(_pathmpc_instance_options -march=native)
endif()
pathmpc_eigen_abi(_pathmpc_instance_abi OPTIONS ${_pathmpc_instance_options})
set(_pathmpc_instance_sources)
foreach(_scalar double float)
  set(_src ${PROJECT_BINARY_DIR}/pathmpc_instances_${_scalar}.cpp)
  file(CONFIGURE OUTPUT ${_src} CONTENT
    "// Generated by CMakeLists.txt.\n#include <pathmpc/instantiate.hpp>\nPATHMPC_INSTANTIATE(${_scalar})\n")
  list(APPEND _pathmpc_instance_sources ${_src})
endforeach()
add_library(pathmpc_instances_lib STATIC ${_pathmpc_instance_sources})
add_library(pathmpc::instances ALIAS pathmpc_instances_lib)
# Position-independent so that shared libraries (the Python module) can link it too.
set_target_properties(pathmpc_instances_lib PROPERTIES
  EXPORT_NAME instances OUTPUT_NAME pathmpc_instances POSITION_INDEPENDENT_CODE ON)
if(NOT PATHMPC_INSTALL_INSTANCES)
  set_target_properties(pathmpc_instances_lib PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
target_link_libraries(pathmpc_instances_lib PUBLIC pathmpc)
# The project's warnings when it is built on its own; not exported with the target.
if(PROJECT_IS_TOP_LEVEL)
  target_compile_options(pathmpc_instances_lib PRIVATE
    $<TARGET_PROPERTY:pathmpc_warnings,INTERFACE_COMPILE_OPTIONS>)
endif()
target_compile_definitions(pathmpc_instances_lib PUBLIC PATHMPC_EXTERN_TEMPLATES ${_pathmpc_instance_abi})
target_compile_options(pathmpc_instances_lib PUBLIC ${_pathmpc_instance_options})

add_library(pathmpc_instances INTERFACE)
if(PATHMPC_EXTERN_TEMPLATES)
  target_link_libraries(pathmpc_instances INTERFACE pathmpc::instances)
endif()

# ---- install: headers, CMake package, pkg-config ---------------------------------------------
install(DIRECTORY include/pathmpc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS pathmpc EXPORT pathmpcTargets)
install(EXPORT pathmpcTargets
  NAMESPACE pathmpc::
  DESTINATION ${CMAKE_INSTALL_DATADIR}/pathmpc/cmake)
# The instances in an export set of their own, which pathmpcConfig.cmake includes when it was
# installed and the project's pointer size is the one they were built for.
if(PATHMPC_INSTALL_INSTANCES)
  install(TARGETS pathmpc_instances_lib EXPORT pathmpcInstancesTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(EXPORT pathmpcInstancesTargets
    NAMESPACE pathmpc::
    DESTINATION ${CMAKE_INSTALL_DATADIR}/pathmpc/cmake)
endif()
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
endif()
# Tools first: the tests link their scenario parser (pathmpc_scenario) when it is built.
if(PATHMPC_BUILD_EXAMPLES)
  add_subdirectory(examples)
  add_subdirectory(tools)
endif()
if(PATHMPC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(PATHMPC_BUILD_PYTHON)
  if(NOT PATHMPC_BUILD_EXAMPLES)
    message(FATAL_ERROR "PATHMPC_BUILD_PYTHON needs PATHMPC_BUILD_EXAMPLES (the bindings wrap the "
                        "tools' scenario and Monte Carlo libraries)")
  endif()
  if(NOT DEFINED PATHMPC_PYTHON_FOUND)
    include(cmake/pathmpcPython.cmake)
  endif()
  if(NOT PATHMPC_PYTHON_FOUND)
    message(FATAL_ERROR "PATHMPC_BUILD_PYTHON=ON: ${PATHMPC_PYTHON_REASON}")
  endif()
  add_subdirectory(python)
endif()
# Fuzz targets (clang) and their corpus replay (ctest fuzz_replay:*): tests/fuzz/README.md.
if(PATHMPC_BUILD_TESTS OR PATHMPC_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
# bench_closed_loop and qp_solve build with the tests too (their ctests): benchmarks/CMakeLists.txt.
if(PATHMPC_BUILD_BENCHMARKS OR PATHMPC_BUILD_TESTS)
  add_subdirectory(benchmarks)
endif()

add_subdirectory(docs)
