# Installs pathmpc into a temporary prefix, then configures, builds and runs the README's example
# (examples/00_readme.cpp) against it: header-only, and with pathmpc::instances when the package
# has them (INSTANCES), where both must print the same and a file compiled with another Eigen
# alignment must be refused.
file(REMOVE_RECURSE ${WORK_DIR})
set(_prefix ${WORK_DIR}/prefix)
execute_process(COMMAND ${CMAKE_COMMAND} --install ${PATHMPC_BINARY_DIR} --prefix ${_prefix}
  RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
set(_files share/pathmpc/cmake/pathmpcConfig.cmake share/pathmpc/cmake/pathmpcConfigVersion.cmake
           share/pkgconfig/pathmpc.pc include/pathmpc/pathmpc.hpp)
if(INSTANCES)
  list(APPEND _files share/pathmpc/cmake/pathmpcInstancesTargets.cmake)
endif()
foreach(_f IN LISTS _files)
  if(NOT EXISTS ${_prefix}/${_f})
    message(FATAL_ERROR "missing installed file ${_f}")
  endif()
endforeach()
# The consumer is configured with the generator of the build that runs this test.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${WORK_DIR}/build
  -G ${CONSUMER_GENERATOR} -DCMAKE_PREFIX_PATH=${_prefix} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
  -DCMAKE_BUILD_TYPE=Release -DPATHMPC_CONSUMER_INSTANCES=${INSTANCES} RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer configure failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer build failed: ${rc}")
endif()
# examples/00_readme.cpp returns 0 when the car is back on the path.
set(_runs readme_example)
if(INSTANCES)
  list(APPEND _runs readme_example_instances)
endif()
foreach(_exe IN LISTS _runs)
  execute_process(COMMAND ${WORK_DIR}/build/${_exe} RESULT_VARIABLE rc OUTPUT_VARIABLE out_${_exe})
  message(STATUS "${_exe}:\n${out_${_exe}}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "examples/00_readme.cpp built against the installed package (${_exe}) "
                        "exited ${rc}")
  endif()
endforeach()
if(INSTANCES)
  if(NOT out_readme_example STREQUAL out_readme_example_instances)
    message(FATAL_ERROR "the example prints otherwise with pathmpc::instances than header-only")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build
    --target readme_example_other_alignment RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(rc EQUAL 0)
    message(FATAL_ERROR "a file with EIGEN_MAX_ALIGN_BYTES=128 compiled against pathmpc::instances")
  endif()
  if(NOT out MATCHES "pathmpc::instances were compiled with another Eigen alignment")
    message(FATAL_ERROR "the refusal of another Eigen alignment does not say why:\n${out}")
  endif()
endif()
