find_package(benchmark REQUIRED)

# ---- benchmark suite (issue 6): closed loop, micro-benchmarks, 50 ms budget check ---------------
string(TOUPPER "${CMAKE_BUILD_TYPE}" _pathmpc_bench_config)
set(_pathmpc_bench_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_pathmpc_bench_config}}")
if(PATHMPC_NATIVE)
  string(APPEND _pathmpc_bench_flags " -march=native")
endif()
string(STRIP "${_pathmpc_bench_flags}" _pathmpc_bench_flags)
# GCC 12's own AVX-512 headers (_mm512_undefined_ps: `__m512 __Y = __Y;`) trip -Werror=(maybe-)
# uninitialized once Eigen's AVX-512 packets are inlined at -O3 -march=native (GCC PR 105593,
# fixed in GCC 13). Only the benchmark targets, only that configuration.
set(_pathmpc_bench_options)
if(PATHMPC_NATIVE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU"
   AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND _pathmpc_bench_options -Wno-uninitialized -Wno-maybe-uninitialized)
endif()

add_executable(bench_closed_loop bench_closed_loop.cpp)
target_link_libraries(bench_closed_loop PRIVATE pathmpc::pathmpc pathmpc_warnings)
target_compile_options(bench_closed_loop PRIVATE ${_pathmpc_bench_options})
target_compile_definitions(bench_closed_loop PRIVATE
  PATHMPC_BENCH_FLAGS="${_pathmpc_bench_flags}"
  PATHMPC_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  PATHMPC_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_micro bench_micro.cpp)
target_link_libraries(bench_micro PRIVATE pathmpc::pathmpc pathmpc_warnings benchmark::benchmark)
target_compile_options(bench_micro PRIVATE ${_pathmpc_bench_options})

# The only benchmark ctest runs: the closed loop at Np = 20, 25, 35 (fixed/moving, double/float),
# every step under 50 ms and usable. Three orders of magnitude of margin; no tighter wall clock.
if(PATHMPC_BUILD_TESTS)
  add_test(NAME budget_closed_loop COMMAND bench_closed_loop --budget)
  set_tests_properties(budget_closed_loop PROPERTIES LABELS budget TIMEOUT 300)
endif()
# ---- end of the benchmark suite -----------------------------------------------------------------
