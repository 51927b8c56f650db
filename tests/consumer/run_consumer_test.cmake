# Installs pathmpc into a temporary prefix, then configures, builds and runs the README's example
# (examples/00_readme.cpp) against it, header-only.
file(REMOVE_RECURSE ${WORK_DIR})
set(_prefix ${WORK_DIR}/prefix)
execute_process(COMMAND ${CMAKE_COMMAND} --install ${PATHMPC_BINARY_DIR} --prefix ${_prefix}
  RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
foreach(_f share/pathmpc/cmake/pathmpcConfig.cmake share/pathmpc/cmake/pathmpcConfigVersion.cmake
           share/pkgconfig/pathmpc.pc include/pathmpc/pathmpc.hpp)
  if(NOT EXISTS ${_prefix}/${_f})
    message(FATAL_ERROR "missing installed file ${_f}")
  endif()
endforeach()
# The consumer is configured with the generator of the build that runs this test.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${WORK_DIR}/build
  -G ${CONSUMER_GENERATOR} -DCMAKE_PREFIX_PATH=${_prefix} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
  -DCMAKE_BUILD_TYPE=Release RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer configure failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer build failed: ${rc}")
endif()
# examples/00_readme.cpp returns 0 when the car is back on the path.
execute_process(COMMAND ${WORK_DIR}/build/readme_example RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "readme_example:\n${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "examples/00_readme.cpp built against the installed package exited ${rc}")
endif()
