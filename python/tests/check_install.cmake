# `cmake --install` puts the package where PATHMPC_PYTHON_INSTALL_DIR says, under the prefix, and
# the interpreter imports it from there (not from the build tree) and runs a step.
#   cmake -DBINARY_DIR=<build> -DWORK_DIR=<dir> -DPYTHON=<interpreter> -DINSTALL_DIR=<rel dir>
#         -P check_install.cmake
# Under DESTDIR, so that an absolute PATHMPC_PYTHON_INSTALL_DIR stays inside WORK_DIR too.
file(REMOVE_RECURSE ${WORK_DIR})
set(_stage ${WORK_DIR}/stage)
set(_prefix ${WORK_DIR}/prefix)
execute_process(COMMAND ${CMAKE_COMMAND} -E env DESTDIR=${_stage}
                        ${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${_prefix}
  OUTPUT_QUIET RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
if(IS_ABSOLUTE "${INSTALL_DIR}")
  set(_site ${_stage}${INSTALL_DIR})
else()
  set(_site ${_stage}${_prefix}/${INSTALL_DIR})
endif()
if(NOT EXISTS ${_site}/pathmpc/__init__.py)
  message(FATAL_ERROR "no ${_site}/pathmpc/__init__.py after the install")
endif()
set(_script [=[
import pathlib, sys
import numpy as np
import pathmpc
where = pathlib.Path(pathmpc.__file__).resolve()
assert str(where).startswith(sys.argv[1]), where
path = pathmpc.ReferencePath(np.array([[-1.0, 0.0], [5.0, 0.0]]))
r = pathmpc.MpcController(pathmpc.VehicleParameters(), path).step((0.0, 0.1, 0.0), 0.5)
assert r.status == pathmpc.ControllerStatus.optimal, r.status
print("imported", where)
]=])
file(REAL_PATH ${_site} _site_real)
execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${_site} PYTHONDONTWRITEBYTECODE=1
                        ${PYTHON} -c "${_script}" ${_site_real}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${out}")
if(rc)
  message(FATAL_ERROR "the installed package does not import: ${err}")
endif()
