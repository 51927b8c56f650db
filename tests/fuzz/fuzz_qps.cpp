// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// libFuzzer target fuzz_qps; the same file is linked into the corpus replay (replay_main.cpp).
#include "fuzz_qps_entry.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return pathmpc_fuzz::fuzz_qps(data, size);
}
