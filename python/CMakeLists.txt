# The Python module `pathmpc` (docs/python.md): a package python/pathmpc/ whose extension _core
# wraps the core library, the simulator and the tools' scenario and Monte Carlo libraries. In the
# build tree it is assembled in ${CMAKE_CURRENT_BINARY_DIR} (PYTHONPATH=build/python).

# The static libraries linked into the shared module must be position-independent (pathmpc::instances
# is already). (Debian's g++ builds PIE executables by default, so their code is the same for the
# executables.)
set_target_properties(pathmpc_scenario pathmpc_runner pathmpc_montecarlo PROPERTIES
  POSITION_INDEPENDENT_CODE ON)

# One source file per part, compiled as one translation unit (CMake's unity build): each file
# would otherwise parse pybind11, Eigen and pathmpc again and instantiate the same pybind11
# machinery, most of their compile time; so their file-local names must not collide. The glue is
# compiled at -O1, like the tests: what it calls (the controller, the tools' libraries) comes
# compiled at the build's own level, and -O1 cuts the module's compile time by about a quarter.
pybind11_add_module(pathmpc_python MODULE NO_EXTRAS
  src/module.cpp src/bind_settings.cpp src/bind_path.cpp src/bind_controller.cpp
  src/bind_sim.cpp src/bind_tools.cpp src/bind_qp.cpp)
target_link_libraries(pathmpc_python PRIVATE pathmpc::pathmpc pathmpc_instances
                                             pathmpc_montecarlo pathmpc_warnings)
set_target_properties(pathmpc_python PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
target_compile_options(pathmpc_python PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O1>)
set(_pathmpc_package_dir ${CMAKE_CURRENT_BINARY_DIR}/pathmpc)
set_target_properties(pathmpc_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${_pathmpc_package_dir}
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
# The pure-Python part of the package, next to the module.
add_custom_command(TARGET pathmpc_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/pathmpc/__init__.py
          ${_pathmpc_package_dir}/__init__.py)

# Install into the interpreter's site-packages: its platlib, taken relative to the install prefix
# when it lies under it (so that `cmake --install --prefix DIR` relocates it), else the prefix's
# lib/pythonX.Y/site-packages. -DPATHMPC_PYTHON_INSTALL_DIR=... chooses another folder.
execute_process(
  COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
  OUTPUT_VARIABLE _platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
cmake_path(IS_PREFIX CMAKE_INSTALL_PREFIX "${_platlib}" NORMALIZE _under_prefix)
if(_under_prefix)
  cmake_path(RELATIVE_PATH _platlib BASE_DIRECTORY ${CMAKE_INSTALL_PREFIX} OUTPUT_VARIABLE _default)
else()
  set(_default lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages)
endif()
set(PATHMPC_PYTHON_INSTALL_DIR ${_default} CACHE STRING
  "Where `cmake --install` puts the package pathmpc (relative: to the install prefix)")
install(TARGETS pathmpc_python LIBRARY DESTINATION ${PATHMPC_PYTHON_INSTALL_DIR}/pathmpc)
install(FILES pathmpc/__init__.py DESTINATION ${PATHMPC_PYTHON_INSTALL_DIR}/pathmpc)

if(PATHMPC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
