// Every file the library reads (path CSV, QPS) stops at limits::max_file_bytes, also from a
// stream that never ends (/dev/zero was once read until the memory ran out).
#include <pathmpc/detail/read_bounded.hpp>
#include <pathmpc/path_csv.hpp>
#include <pathmpc/qp/qps.hpp>

#include "test_helpers.hpp"

#include <filesystem>
#include <sstream>
#include <streambuf>
#include <string>

using Catch::Matchers::Contains;

namespace {
/// A stream buffer that yields '0' without end (as /dev/zero yields NUL bytes).
class EndlessBuffer : public std::streambuf {
 public:
  EndlessBuffer() { setg(block_, block_, block_ + sizeof block_); }

 protected:
  int_type underflow() override {
    std::fill(block_, block_ + sizeof block_, '0');
    setg(block_, block_, block_ + sizeof block_);
    return traits_type::to_int_type(block_[0]);
  }

 private:
  char block_[4096]{};
};
}  // namespace

TEST_CASE("read_bounded reads up to the limit and refuses one byte more", "[limits][io]") {
  std::istringstream exact(std::string(10, 'a'));
  CHECK(pathmpc::detail::read_bounded(exact, "s", 10) == std::string(10, 'a'));
  std::istringstream over(std::string(11, 'a'));
  CHECK_THROWS_WITH(pathmpc::detail::read_bounded(over, "s", 10),
                    Contains("s: larger than 10 bytes"));
  CHECK(pathmpc::limits::max_file_bytes == 64u * 1024u * 1024u);
}

TEST_CASE("a path CSV or QPS stream that never ends stops at the read limit", "[limits][io]") {
  EndlessBuffer endless;
  std::istream in(&endless);
  CHECK_THROWS_WITH(pathmpc::read_path_csv<double>(in, 1.0, "endless.csv"),
                    Contains("endless.csv: larger than 67108864 bytes"));
  EndlessBuffer endless2;
  std::istream in2(&endless2);
  CHECK_THROWS_WITH(pathmpc::read_qps(in2), Contains("larger than 67108864 bytes"));
}

TEST_CASE("/dev/zero as a path CSV or QPS file is an error naming the file", "[limits][io]") {
  if (!std::filesystem::exists("/dev/zero")) return;  // not a POSIX system
  CHECK_THROWS_WITH(pathmpc::read_path_csv_file<double>("/dev/zero"),
                    Contains("/dev/zero: larger than 67108864 bytes"));
  CHECK_THROWS_WITH(pathmpc::load_path_csv<double>("/dev/zero", false),
                    Contains("/dev/zero: larger than 67108864 bytes"));
  CHECK_THROWS_WITH(pathmpc::read_qps_file("/dev/zero"),
                    Contains("QPS file '/dev/zero': larger than 67108864 bytes"));
}

// A 64 MiB CSV of short rows held 6.7 million waypoints (1.45 GB as a path): at most
// limits::max_path_csv_rows are read.
TEST_CASE("a path CSV has at most max_path_csv_rows waypoints", "[limits][io]") {
  std::string text = "x,y\n";
  for (long i = 0; i < pathmpc::limits::max_path_csv_rows; ++i) text += std::to_string(i) + ",0\n";
  std::istringstream at_limit(text);
  CHECK(pathmpc::read_path_csv<double>(at_limit, 1.0, "big.csv").xy.rows() ==
        pathmpc::limits::max_path_csv_rows);
  text += "1e7,0\n";
  std::istringstream over(text);
  CHECK_THROWS_WITH(pathmpc::read_path_csv<double>(over, 1.0, "big.csv"),
                    Contains("big.csv:1000002: more than 1000000 waypoints"));
}
