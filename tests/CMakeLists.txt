find_package(Catch2 2 REQUIRED)
include(Catch)

# Every TEST_CASE is its own ctest test. The test files form one executable, pathmpc_tests,
# compiled as two translation units (CMake's unity build, below): each file would otherwise compile
# Catch2's and Eigen's instantiations again, which was most of the test build. So their
# file-local helpers must not collide: shared ones live in test_helpers.hpp, and no file may
# configure Eigen before including it (the others would see it).
# The test code is compiled at -O1: the code under test comes from pathmpc_instances at the
# build's own level, and -O1 compiles the tests in two thirds of the time of -O2 (measured).
set(_pathmpc_test_opt $<$<NOT:$<CONFIG:Debug>>:-O1>)
file(GLOB _pathmpc_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# Outside the unity files: main.cpp (Catch2's runner, at -O0: it is not what the tests measure,
# and -O0 halves the compile time of the largest file) and heap_counter.cpp, which replaces
# malloc and its kin for the no-allocation proofs, so that no other code is compiled next to
# those definitions.
add_executable(pathmpc_tests main.cpp ${_pathmpc_test_sources} heap_counter.cpp)
set_source_files_properties(main.cpp heap_counter.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_link_libraries(pathmpc_tests PRIVATE Catch2::Catch2 pathmpc::pathmpc pathmpc_instances
                                            pathmpc_warnings)
target_compile_options(pathmpc_tests PRIVATE ${_pathmpc_test_opt})
set_source_files_properties(main.cpp PROPERTIES COMPILE_OPTIONS -O0)
# CATCH_CONFIG_FAST_COMPILE: an exception escaping a CHECK's expression fails its test case
# instead of only that assertion; the test files compile about 8 % faster (measured).
target_compile_definitions(pathmpc_tests PRIVATE CATCH_CONFIG_FAST_COMPILE
  PATHMPC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
# The thesis's acceptance thresholds: one header, shared with the pathmpc-sim checks.
target_include_directories(pathmpc_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tools)
# Two unity files, grouped by what they instantiate: the files that construct MpcController or
# call the Condenser and the discretisation themselves share one, so that the inline functions and
# member templates of those (which the compiled instances do not cover) are compiled once, not in
# each unity file; Condenser::condense alone costs about 10 s of CPU in each file that calls it.
set(_pathmpc_controller_tests accel_lag actuator body_constraints closed_loop condense controller
    controller_nomalloc disturbance dynamic_closed_loop dynamic_model emergency limits longitudinal
    model scenario swept_collision)
foreach(_src IN LISTS _pathmpc_test_sources)
  get_filename_component(_name ${_src} NAME_WE)
  string(REGEX REPLACE "^test_" "" _name ${_name})
  if(_name IN_LIST _pathmpc_controller_tests)
    set_source_files_properties(${_src} PROPERTIES UNITY_GROUP controller)
  else()
    set_source_files_properties(${_src} PROPERTIES UNITY_GROUP parts)
  endif()
endforeach()
set_target_properties(pathmpc_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
catch_discover_tests(pathmpc_tests TEST_PREFIX "unit:" PROPERTIES LABELS unit)
# The longitudinal laps (tests/test_longitudinal.cpp, hidden tag [.lap]): eight laps of real
# tracks, about 45 s; label long: the long test preset runs them (CI does, after the README's
# test command), and the sanitizer preset skips them (label lap), as it does the budget check.
add_test(NAME unit:longitudinal_laps COMMAND pathmpc_tests "[.lap]")
set_tests_properties(unit:longitudinal_laps PROPERTIES LABELS "unit;lap;long" TIMEOUT 900)

# The installed package works for a downstream project (find_package + link + run), header-only
# and with pathmpc::instances.
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND}
    -DPATHMPC_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
    -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
    "-DCONSUMER_GENERATOR=${CMAKE_GENERATOR}" -DINSTANCES=${PATHMPC_INSTALL_INSTANCES}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
# Label long: the README example compiled header-only costs about a minute of CPU.
set_tests_properties(consumer_find_package PROPERTIES LABELS "install;long")

# The scenario-file parser tests (test_scenario.cpp) link the tool's parser, or compile it in
# when the tools are not built (nlohmann_json and fmt are tool-only dependencies, never the
# core's), so they run with or without PATHMPC_BUILD_EXAMPLES.
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
# The metrics' serialisers (test_metrics_fields.cpp) include pathmpc-sim's summary writer: the
# tool's runner, linked or compiled in the same way.
foreach(_part scenario runner)
  if(TARGET pathmpc_${_part})
    target_link_libraries(pathmpc_tests PRIVATE pathmpc_${_part})
  else()
    target_sources(pathmpc_tests PRIVATE ${PROJECT_SOURCE_DIR}/tools/${_part}.cpp)
    set_source_files_properties(${PROJECT_SOURCE_DIR}/tools/${_part}.cpp
      PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  endif()
endforeach()
target_link_libraries(pathmpc_tests PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(pathmpc_tests PRIVATE
  PATHMPC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")

# README shows exactly the example that is built and run.
add_test(NAME readme_example_in_sync
  COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
    -DEXAMPLE=${PROJECT_SOURCE_DIR}/examples/00_readme.cpp -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_example_check.cmake)
set_tests_properties(readme_example_in_sync PROPERTIES LABELS docs)
