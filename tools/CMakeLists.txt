# The scenario runner `pathmpc-sim` and the code it shares with the examples and tests.
# nlohmann_json and fmt are used only here, by the examples and by the tests; never by the core.
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)

# Scenario files (JSON) -> pathmpc::tools::Scenario.
add_library(pathmpc_scenario STATIC scenario.cpp)
target_include_directories(pathmpc_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pathmpc_scenario
  PUBLIC pathmpc::pathmpc fmt::fmt
  PRIVATE nlohmann_json::nlohmann_json pathmpc_warnings)

# Scenario -> controller + plant -> closed-loop run, metrics, summary, log (and plot.hpp).
add_library(pathmpc_runner STATIC runner.cpp)
target_link_libraries(pathmpc_runner
  PUBLIC pathmpc_scenario
  PRIVATE nlohmann_json::nlohmann_json pathmpc_warnings)

add_executable(pathmpc-sim pathmpc_sim.cpp)
target_link_libraries(pathmpc-sim PRIVATE pathmpc_runner pathmpc_warnings)
install(TARGETS pathmpc-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
