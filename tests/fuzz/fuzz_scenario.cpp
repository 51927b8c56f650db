// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// libFuzzer target fuzz_scenario; the same file is linked into the corpus replay (replay_main.cpp).
#include "fuzz_scenario_entry.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return pathmpc_fuzz::fuzz_scenario(data, size);
}
