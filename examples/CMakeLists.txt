# Numbered examples, each showing one feature of the API in a short program that constructs
# MpcController itself (ruckig's numbered examples are the model). They need the library only and
# print with <cstdio>; each returns non-zero when the property it demonstrates does not hold, and
# ctest runs them (label "example"). The scenario files in scenarios/ are pathmpc-sim's examples,
# run and checked by the ctests in tools/CMakeLists.txt.
file(GLOB _pathmpc_examples CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9]_*.cpp)
foreach(_src IN LISTS _pathmpc_examples)
  get_filename_component(_name ${_src} NAME_WE)
  add_executable(example_${_name} ${_src})
  target_link_libraries(example_${_name} PRIVATE pathmpc::pathmpc pathmpc_instances pathmpc_warnings)
  # The race-track centre lines, for the CSV example.
  target_compile_definitions(example_${_name} PRIVATE
    PATHMPC_TRACK_DIR="${PROJECT_SOURCE_DIR}/tests/data/tracks")
  if(PATHMPC_BUILD_TESTS)
    add_test(NAME example_${_name} COMMAND example_${_name})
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
