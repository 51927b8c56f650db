# Finds what the Python bindings need (python/): a Python 3 interpreter that can import numpy,
# its development headers, and pybind11 (Debian: python3-dev python3-numpy pybind11-dev).
#
# The interpreter first on PATH is not always the one with numpy: a pyenv or virtualenv
# interpreter may shadow Debian's /usr/bin/python3, which has python3-numpy. So unless
# Python_EXECUTABLE is given, each candidate is asked to import numpy and the first that can is
# used. Sets PATHMPC_PYTHON_FOUND, PATHMPC_PYTHON_REASON (why not, in words) and, when found,
# Python_EXECUTABLE (cache) and the pybind11 targets.
set(PATHMPC_PYTHON_FOUND OFF)
set(PATHMPC_PYTHON_REASON "")

if(Python_EXECUTABLE)
  set(_pathmpc_python_candidates ${Python_EXECUTABLE})
else()
  find_program(_pathmpc_python_on_path NAMES python3 NO_CACHE)
  set(_pathmpc_python_candidates ${_pathmpc_python_on_path} /usr/bin/python3)
endif()
set(_pathmpc_python "")
foreach(_candidate IN LISTS _pathmpc_python_candidates)
  if(NOT EXISTS "${_candidate}")
    continue()
  endif()
  execute_process(COMMAND "${_candidate}" -c "import numpy" RESULT_VARIABLE _rc
    OUTPUT_QUIET ERROR_QUIET)
  if(_rc EQUAL 0)
    set(_pathmpc_python "${_candidate}")
    break()
  endif()
endforeach()
if(NOT _pathmpc_python)
  set(PATHMPC_PYTHON_REASON
      "no Python 3 interpreter that imports numpy (tried: ${_pathmpc_python_candidates}; Debian: python3-numpy)")
  return()
endif()
set(Python_EXECUTABLE "${_pathmpc_python}" CACHE FILEPATH "The Python interpreter of the bindings")

# The headers and the module suffix of exactly that interpreter; pybind11 then uses the same
# (FindPython, not its older FindPythonLibsNew, which asks every python3.X on PATH).
find_package(Python 3.7 COMPONENTS Interpreter Development.Module QUIET)
if(NOT Python_Development.Module_FOUND)
  set(PATHMPC_PYTHON_REASON "no Python headers for ${Python_EXECUTABLE} (Debian: python3-dev)")
  return()
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  set(PATHMPC_PYTHON_REASON "pybind11 not found (Debian: pybind11-dev)")
  return()
endif()
set(PATHMPC_PYTHON_FOUND ON)
