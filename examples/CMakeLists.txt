# Numbered examples, each adding one feature; all are built, and run by ctest when tests are on.
# They print with fmt and read the scenario files in scenarios/ through tools/ (pathmpc_runner:
# scenario parser, closed-loop runner, gnuplot figure); each returns non-zero when a metric it
# prints violates its documented requirement, so ctest checks the metrics.
find_package(fmt REQUIRED)
file(GLOB _pathmpc_examples CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9]_*.cpp)
foreach(_src IN LISTS _pathmpc_examples)
  get_filename_component(_name ${_src} NAME_WE)
  add_executable(example_${_name} ${_src})
  target_link_libraries(example_${_name} PRIVATE pathmpc::pathmpc pathmpc_runner fmt::fmt
                                                 pathmpc_warnings)
  target_compile_definitions(example_${_name} PRIVATE
    PATHMPC_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")
  if(PATHMPC_BUILD_TESTS)
    add_test(NAME example_${_name}
      COMMAND example_${_name} ${CMAKE_CURRENT_BINARY_DIR}/${_name}_out)
    set_tests_properties(example_${_name} PROPERTIES LABELS example TIMEOUT 300)
  endif()
endforeach()

# The demo (cmake --workflow --preset demo): the thesis's obstacle scenario through pathmpc-sim;
# prints the summary and where the figure is.
add_custom_target(run_demo
  COMMAND ${CMAKE_COMMAND}
    -DSIM=$<TARGET_FILE:pathmpc-sim>
    -DSCENARIO=${CMAKE_CURRENT_SOURCE_DIR}/scenarios/thesis_obstacles.json
    -DOUT=${PROJECT_BINARY_DIR}/demo
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_demo.cmake
  USES_TERMINAL
  COMMENT "Running the pathmpc demo: pathmpc-sim examples/scenarios/thesis_obstacles.json")
add_dependencies(run_demo pathmpc-sim)
