# API reference: `cmake --build <build> --target docs` (needs Doxygen; warnings are errors).
# Only when pathmpc is the top-level project, so that a consumer's own `docs` target never clashes.
if(NOT PROJECT_IS_TOP_LEVEL)
  return()
endif()

find_package(Doxygen)
if(NOT DOXYGEN_FOUND)
  message(STATUS "pathmpc: Doxygen not found, no `docs` target (apt-get install doxygen)")
  return()
endif()

# YES stops at the first warning (the CI setting). FAIL_ON_WARNINGS lists every warning and then
# fails, which is handier when fixing many at once:
#   cmake -DPATHMPC_DOXYGEN_WARN_AS_ERROR=FAIL_ON_WARNINGS <build>
set(PATHMPC_DOXYGEN_WARN_AS_ERROR "YES" CACHE STRING
  "Doxygen WARN_AS_ERROR for the docs target: YES, FAIL_ON_WARNINGS or NO")
set_property(CACHE PATHMPC_DOXYGEN_WARN_AS_ERROR PROPERTY STRINGS YES FAIL_ON_WARNINGS NO)

# Everything Doxygen writes stays in the build tree.
set(PATHMPC_DOXYGEN_OUTPUT_DIR "${CMAKE_CURRENT_BINARY_DIR}/api")
set(PATHMPC_DOXYGEN_WARN_LOG "${CMAKE_CURRENT_BINARY_DIR}/doxygen-warnings.log")
configure_file(Doxyfile.in "${CMAKE_CURRENT_BINARY_DIR}/Doxyfile" @ONLY)

file(GLOB_RECURSE _pathmpc_public_headers CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/include/pathmpc/*.hpp")

add_custom_target(docs
  COMMAND ${CMAKE_COMMAND} -E make_directory "${PATHMPC_DOXYGEN_OUTPUT_DIR}"
  COMMAND Doxygen::doxygen "${CMAKE_CURRENT_BINARY_DIR}/Doxyfile"
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}"
  DEPENDS "${CMAKE_CURRENT_BINARY_DIR}/Doxyfile" ${_pathmpc_public_headers}
  COMMENT "Doxygen API reference -> ${PATHMPC_DOXYGEN_OUTPUT_DIR}/html/index.html"
  VERBATIM)
