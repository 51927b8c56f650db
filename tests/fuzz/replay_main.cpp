// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
/// @file tests/fuzz/replay_main.cpp
/// Corpus replay without libFuzzer: feeds every file of the directories (or files) given on the
/// command line to LLVMFuzzerTestOneInput (one of tests/fuzz/fuzz_*.cpp, linked in), each in a
/// child process so that one aborting input does not hide the others. Exit 0 when every input
/// passed; 1 otherwise, naming each failing file. Run by ctest as fuzz_replay:<target>.
///
/// Outside sanitizer builds the address space of each child is limited (PATHMPC_FUZZ_REPLAY_AS_MB,
/// default 4096), so that an input that makes the code under test allocate gigabytes fails
/// quickly with std::bad_alloc instead of swapping the machine.

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace fs = std::filesystem;

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

void limit_address_space() {
  if (kSanitized) return;  // ASan reserves terabytes of shadow memory
  long mb = 4096;
  if (const char* v = std::getenv("PATHMPC_FUZZ_REPLAY_AS_MB")) mb = std::atol(v);
  if (mb <= 0) return;
  rlimit rl{};
  rl.rlim_cur = rl.rlim_max = static_cast<rlim_t>(mb) * 1024 * 1024;
  setrlimit(RLIMIT_AS, &rl);
}

/// Runs one input in a child process; true when it returned normally.
bool replay(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "FAIL %s: cannot open\n", file.c_str());
    return false;
  }
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    return false;
  }
  if (pid == 0) {
    limit_address_space();
    try {
      LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(data.data()), data.size());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "uncaught exception: %s\n", e.what());
      std::fflush(stderr);
      _exit(3);
    } catch (...) {
      std::fprintf(stderr, "uncaught exception of unknown type\n");
      std::fflush(stderr);
      _exit(3);
    }
    std::fflush(stdout);
    _exit(0);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return true;
  if (WIFSIGNALED(status)) {
    std::fprintf(stderr, "FAIL %s: signal %d (%s)\n", file.c_str(), WTERMSIG(status),
                 strsignal(WTERMSIG(status)));
  } else {
    std::fprintf(stderr, "FAIL %s: exit status %d\n", file.c_str(), WEXITSTATUS(status));
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s DIR_OR_FILE...\n", argv[0]);
    return 2;
  }
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    const fs::path p(argv[i]);
    if (fs::is_directory(p)) {
      for (const auto& e : fs::directory_iterator(p))
        if (e.is_regular_file() && e.path().filename().string()[0] != '.')
          files.push_back(e.path());
    } else if (fs::is_regular_file(p)) {
      files.push_back(p);
    } else {
      std::fprintf(stderr, "FAIL %s: no such file or directory\n", argv[i]);
      return 2;
    }
  }
  std::sort(files.begin(), files.end());
  int failed = 0;
  for (const fs::path& f : files)
    if (!replay(f)) ++failed;
  std::printf("%zu inputs, %d failed\n", files.size(), failed);
  return failed == 0 ? 0 : 1;
}
