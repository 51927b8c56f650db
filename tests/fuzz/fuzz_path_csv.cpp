// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// libFuzzer target fuzz_path_csv; the same file is linked into the corpus replay (replay_main.cpp).
#include "fuzz_path_csv_entry.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return pathmpc_fuzz::fuzz_path_csv(data, size);
}
