# Numbered examples, each adding one feature; all are built, and run by ctest when tests are on.
file(GLOB _pathmpc_examples CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9]_*.cpp)
foreach(_src IN LISTS _pathmpc_examples)
  get_filename_component(_name ${_src} NAME_WE)
  add_executable(example_${_name} ${_src})
  target_link_libraries(example_${_name} PRIVATE pathmpc::pathmpc pathmpc_warnings)
  if(PATHMPC_BUILD_TESTS)
    add_test(NAME example_${_name} COMMAND example_${_name})
    set_tests_properties(example_${_name} PROPERTIES LABELS example)
  endif()
endforeach()

# The main demo; replaced by the scenario runner once the controller exists.
add_custom_target(run_demo
  COMMAND example_00_readme
  DEPENDS example_00_readme
  USES_TERMINAL
  COMMENT "Running the pathmpc demo")
