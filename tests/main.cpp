// Catch2 main of pathmpc_tests: prints the library version and the random seed
// (fixed by default so runs are deterministic; override with --rng-seed N).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <pathmpc/version.hpp>

#include <cstdio>

int main(int argc, char* argv[]) {
  Catch::Session session;
  session.configData().rngSeed = 20180601u;  // default; --rng-seed overrides
  const int rc = session.applyCommandLine(argc, argv);
  if (rc != 0) return rc;
  // stderr: stdout must stay clean for catch_discover_tests' --list-test-names-only.
  std::fprintf(stderr, "pathmpc %s tests, rng seed %u\n", pathmpc::kVersionString,
               session.configData().rngSeed);
  return session.run();
}
