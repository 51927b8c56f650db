// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file tests/fuzz/fuzz_common.hpp
/// Helpers shared by the fuzz entry functions (fuzz_*_entry.hpp), which run both under libFuzzer
/// (clang, -fsanitize=fuzzer,address,undefined) and in the corpus replay (replay_main.cpp, any
/// compiler, run by ctest).
///
/// A property violation calls fuzz_fail(): it prints what failed and aborts, so that libFuzzer
/// saves the input as a crash and the replay reports the file.
///
/// Environment variable PATHMPC_FUZZ_SKIP_KNOWN=1 (campaigns only, never in ctest): inputs that
/// hit one of the defects listed in tests/fuzz/README.md ("Known defects") are skipped instead of
/// aborting, so that a campaign is not stopped by them again and again.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace pathmpc_fuzz {

[[noreturn]] inline void fuzz_fail(const char* target, const std::string& what) {
  std::fprintf(stderr, "%s: property violated: %s\n", target, what.c_str());
  std::fflush(stderr);
  std::abort();
}

/// Aborts with `what` unless `ok`.
inline void fuzz_check(bool ok, const char* target, const std::string& what) {
  if (!ok) fuzz_fail(target, what);
}

/// Campaign mode: skip the known defects (PATHMPC_FUZZ_SKIP_KNOWN=1).
inline bool skip_known_defects() {
  static const bool skip = [] {
    const char* v = std::getenv("PATHMPC_FUZZ_SKIP_KNOWN");
    return v != nullptr && v[0] == '1';
  }();
  return skip;
}

/// Two doubles are the same number (NaN equals NaN; -0 equals +0).
inline bool same_number(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

/// "%.17g" of a double, for messages.
inline std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

}  // namespace pathmpc_fuzz
