# The pytest suite of the bindings (ctest python:pytest, label python) and the examples in
# examples/python (ctest python_example:*). pytest and matplotlib come from Debian
# (python3-pytest, python3-matplotlib).
add_executable(pathmpc_step_reference step_reference.cpp)
target_link_libraries(pathmpc_step_reference PRIVATE pathmpc::pathmpc pathmpc_instances
                                                     pathmpc_warnings)

set(_env
  PYTHONPATH=${PROJECT_BINARY_DIR}/python
  PYTHONDONTWRITEBYTECODE=1
  MPLBACKEND=Agg
  PATHMPC_SIM=$<TARGET_FILE:pathmpc-sim>
  PATHMPC_MONTECARLO=$<TARGET_FILE:pathmpc-montecarlo>
  PATHMPC_STEP_REFERENCE=$<TARGET_FILE:pathmpc_step_reference>
  PATHMPC_SOURCE_DIR=${PROJECT_SOURCE_DIR}
  PATHMPC_WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work)

# Tests and bindings together need pytest and matplotlib: a test build must not pass with the
# Python tests silently left out.
foreach(_module pytest matplotlib)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import ${_module}" RESULT_VARIABLE _missing
    OUTPUT_QUIET ERROR_QUIET)
  if(_missing)
    message(FATAL_ERROR "The Python tests need ${_module}, which ${Python_EXECUTABLE} cannot "
                        "import (Debian: python3-${_module}); or configure with "
                        "-DPATHMPC_BUILD_PYTHON=OFF")
  endif()
endforeach()

add_test(NAME python:pytest
  COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python:pytest PROPERTIES LABELS python TIMEOUT 600 ENVIRONMENT "${_env}")

foreach(_example tracking_obstacles parameter_sweep qp_solver)
  add_test(NAME python_example:${_example}
    COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/${_example}.py
            --out ${CMAKE_CURRENT_BINARY_DIR}/examples/${_example})
  set_tests_properties(python_example:${_example} PROPERTIES LABELS python TIMEOUT 300
    ENVIRONMENT "${_env}")
endforeach()

# The installed package imports (from the install prefix, not the build tree) and steps.
add_test(NAME python:install
  COMMAND ${CMAKE_COMMAND} -DBINARY_DIR=${PROJECT_BINARY_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_work -DPYTHON=${Python_EXECUTABLE}
          -DINSTALL_DIR=${PATHMPC_PYTHON_INSTALL_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_install.cmake)
set_tests_properties(python:install PROPERTIES LABELS "python;install" TIMEOUT 120)
