# Coverage-guided fuzzing (tests/fuzz/README.md).
#   PATHMPC_BUILD_FUZZERS=ON (clang only): the libFuzzer targets fuzz_scenario, fuzz_qps,
#     fuzz_path_csv, with -fsanitize=fuzzer,address,undefined.
#   PATHMPC_BUILD_TESTS=ON (any compiler): the corpus replay, one executable per target that feeds
#     corpus/<target>/ and regressions/<target>/ to the same entry function; ctest fuzz_replay:*.
# nlohmann_json and fmt are needed for the scenario target (tools/scenario.cpp is compiled in).

find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)

set(_fuzz_targets scenario qps path_csv)

# Sources and dependencies of one target's entry, shared by the fuzzer and the replay. The
# fuzzer compiles tools/scenario.cpp itself (it must be instrumented); the replay links the
# tools' copy when there is one.
function(pathmpc_fuzz_entry exe target)
  target_sources(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${target}.cpp)
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${exe} PRIVATE pathmpc::pathmpc)
  if(target STREQUAL "scenario")
    if(exe MATCHES "^fuzz_replay_" AND TARGET pathmpc_scenario)
      target_link_libraries(${exe} PRIVATE pathmpc_scenario)
    else()
      target_sources(${exe} PRIVATE ${PROJECT_SOURCE_DIR}/tools/scenario.cpp)
    endif()
    target_include_directories(${exe} PRIVATE ${PROJECT_SOURCE_DIR}/tools)
    target_link_libraries(${exe} PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
    target_compile_definitions(${exe} PRIVATE
      PATHMPC_FUZZ_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  endif()
endfunction()

if(PATHMPC_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR
      "PATHMPC_BUILD_FUZZERS needs clang (libFuzzer), but CMAKE_CXX_COMPILER is "
      "${CMAKE_CXX_COMPILER} (${CMAKE_CXX_COMPILER_ID}). Configure a separate build folder with "
      "-DCMAKE_CXX_COMPILER=clang++ (apt-get install clang libfuzzer-14-dev).")
  endif()
  set(_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g)
  foreach(_t IN LISTS _fuzz_targets)
    add_executable(fuzz_${_t})
    pathmpc_fuzz_entry(fuzz_${_t} ${_t})
    target_compile_options(fuzz_${_t} PRIVATE ${_fuzz_flags})
    target_link_options(fuzz_${_t} PRIVATE ${_fuzz_flags})
  endforeach()
endif()

if(PATHMPC_BUILD_TESTS)
  # The replay's main() is the same for every target: compiled once.
  add_library(pathmpc_fuzz_replay_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
  target_link_libraries(pathmpc_fuzz_replay_main PRIVATE pathmpc_warnings)
  target_compile_features(pathmpc_fuzz_replay_main PRIVATE cxx_std_17)
  foreach(_t IN LISTS _fuzz_targets)
    add_executable(fuzz_replay_${_t} $<TARGET_OBJECTS:pathmpc_fuzz_replay_main>)
    pathmpc_fuzz_entry(fuzz_replay_${_t} ${_t})
    target_link_libraries(fuzz_replay_${_t} PRIVATE pathmpc_instances pathmpc_warnings)
    add_test(NAME fuzz_replay:${_t}
      COMMAND fuzz_replay_${_t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${_t}
        ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${_t})
    set_tests_properties(fuzz_replay:${_t} PROPERTIES LABELS fuzz TIMEOUT 120)
  endforeach()
endif()
