// Tests of the path CSV reader: well-formed variants, every malformed input with its line number
// in the message, and the real race tracks in tests/data/tracks.
#include <pathmpc/path_csv.hpp>

#include "test_helpers.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

using Catch::Matchers::Contains;
using pathmpc::Index;
using pathmpc::read_path_csv;
using pathmpc::ReferencePath;

namespace {

template <typename T>
pathmpc::PathCsvData<T> parse(const std::string& text, T scale = T(1)) {
  std::istringstream in(text);
  return read_path_csv<T>(in, scale, "mem.csv");
}

std::string track(const std::string& name) {
  return std::string(PATHMPC_TEST_DATA_DIR) + "/tracks/" + name + ".csv";
}

/// Independent reader for the track files: sscanf of the four numbers of each data line.
struct Raw {
  std::vector<double> x, y, wr, wl;
};
Raw read_raw(const std::string& file) {
  Raw r;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    double a, b, c, d;
    REQUIRE(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &a, &b, &c, &d) == 4);
    r.x.push_back(a);
    r.y.push_back(b);
    r.wr.push_back(c);
    r.wl.push_back(d);
  }
  return r;
}

}  // namespace

TEMPLATE_TEST_CASE("CSV: two and four columns, header, comments, blank lines, CRLF, scale",
                   "[path_csv]", float, double) {
  using T = TestType;
  const auto a = parse<T>("x,y\n0,0\n\n1.5, 2\n  # a comment\n3,-4.25\r\n+5,1e1\n");
  REQUIRE(a.xy.rows() == 4);
  CHECK_FALSE(a.has_widths);
  CHECK(a.width_left.size() == 0);
  CHECK(a.xy(1, 0) == T(1.5));
  CHECK(a.xy(2, 1) == T(-4.25));
  CHECK(a.xy(3, 0) == T(5));
  CHECK(a.xy(3, 1) == T(10));
  CHECK(a.line == std::vector<int>{2, 4, 6, 7});
  const auto b = parse<T>("# x_m,y_m,w_tr_right_m,w_tr_left_m\n1,2,3,4\n5,6,7,8\n", T(0.5));
  REQUIRE(b.xy.rows() == 2);
  REQUIRE(b.has_widths);
  CHECK(b.xy(1, 1) == T(3));
  CHECK(b.width_right(0) == T(1.5));
  CHECK(b.width_left(1) == T(4));
  // No header at all.
  CHECK(parse<T>("0,0\n1,0\n").xy.rows() == 2);
}

TEST_CASE("CSV: the scalar type defaults to double", "[path_csv]") {
  std::istringstream in("0,0\n3,4\n");
  const auto d = pathmpc::read_path_csv(in);
  static_assert(std::is_same<decltype(d), const pathmpc::PathCsvData<double>>::value, "double");
  CHECK(d.xy(1, 1) == 4.0);
  const auto path = pathmpc::load_path_csv(track("Norisring"), true);
  static_assert(std::is_same<decltype(path), const ReferencePath<double>>::value, "double");
  CHECK(path.closed());
}

TEST_CASE("CSV: malformed input names the source and the line", "[path_csv]") {
  using D = double;
  CHECK_THROWS_WITH(parse<D>("x,y\n0,0\n1,abc\n"),
                    Contains("mem.csv:3:") && Contains("column 2 (y) is not a number: 'abc'"));
  CHECK_THROWS_AS(parse<D>("x,y\n0,0\n1,abc\n"), std::runtime_error);
  CHECK_THROWS_WITH(parse<D>("0,0\n1,2,3\n"),
                    Contains("mem.csv:2:") && Contains("expected 2 columns (x,y) or 4 columns"));
  CHECK_THROWS_WITH(parse<D>("0,0,1,1\n\n1,2\n"),
                    Contains("mem.csv:3:") &&
                        Contains("expected 4 columns like the first data row (line 1), got 2"));
  CHECK_THROWS_WITH(parse<D>("0,0\nnan,1\n"),
                    Contains("mem.csv:2:") && Contains("(x) is not finite"));
  CHECK_THROWS_WITH(parse<D>("0,0\n1,inf\n"),
                    Contains("mem.csv:2:") && Contains("(y) is not finite"));
  CHECK_THROWS_WITH(parse<D>("#h\n0,0,1,1\n1,0,-0.5,1\n"),
                    Contains("mem.csv:3:") && Contains("column 3 (w_right) is a negative width"));
  CHECK_THROWS_WITH(parse<D>("0,0,1,1\n1,0,1,-2\n"), Contains("(w_left) is a negative width"));
  CHECK_THROWS_WITH(parse<D>("0,0\n1,\n"),
                    Contains("mem.csv:2:") && Contains("is not a number: ''"));
  CHECK_THROWS_WITH(parse<D>("0,0\n1,2x\n"), Contains("is not a number: '2x'"));
  CHECK_THROWS_WITH(parse<D>("0,0\nx,y\n"), Contains("mem.csv:2:"));  // a header only first
  CHECK_THROWS_WITH(parse<D>("1,abc\n"), Contains("mem.csv:1:"));     // numeric first field: data
  CHECK_THROWS_WITH(parse<D>("x,y\n\n# only a header\n"), Contains("mem.csv: no data rows"));
  CHECK_THROWS_WITH(parse<D>(""), Contains("no data rows"));
  CHECK_THROWS_WITH(parse<D>("0,0\n1,1\n", 0.0), Contains("scale = 0 must be finite and > 0"));
  CHECK_THROWS_AS(parse<D>("0,0\n1,1\n", -1.0), std::invalid_argument);
  const std::string missing = std::string(PATHMPC_TEST_DATA_DIR) + "/tracks/no_such_track.csv";
  CHECK_THROWS_WITH(pathmpc::read_path_csv_file<D>(missing),
                    Contains("cannot open path file") && Contains("no_such_track.csv"));
  CHECK_THROWS_AS(pathmpc::load_path_csv<D>(missing, true), std::runtime_error);
}

TEST_CASE("CSV: waypoints that the path rejects are reported with file and line", "[path_csv]") {
  const std::string file = "test_path_csv_duplicate.csv";  // in the test's working directory
  {
    std::ofstream out(file);
    out << "# x,y\n0,0\n1,0\n\n1,0\n2,1\n";
  }
  CHECK_THROWS_WITH(pathmpc::load_path_csv<double>(file, false),
                    Contains(file + ":5:") && Contains("waypoints 1 and 2 are duplicates"));
  CHECK_THROWS_AS(pathmpc::load_path_csv<double>(file, false), std::invalid_argument);
  std::remove(file.c_str());
}

TEMPLATE_TEST_CASE("real tracks load as closed paths with plausible length and curvature",
                   "[path_csv]", float, double) {
  using T = TestType;
  const bool is_float = std::is_same<T, float>::value;
  for (const char* name : {"Monza", "Spielberg", "Silverstone", "Norisring", "IMS"}) {
    const Raw raw = read_raw(track(name));
    for (double scale : {0.1, 1.0}) {
      INFO(name << " scale " << scale);
      const ReferencePath<T> path = pathmpc::load_path_csv<T>(track(name), true, T(scale));
      REQUIRE(path.closed());
      REQUIRE(path.has_widths());
      REQUIRE(path.num_waypoints() == static_cast<Index>(raw.x.size()));
      // Length: slightly longer than the polygon through the waypoints (a curve is longer than
      // its chords), by well under 0.1 % for points ~5 m apart.
      double chords = 0;
      const std::size_t n = raw.x.size();
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t j = (i + 1) % n;
        chords += scale * std::hypot(raw.x[j] - raw.x[i], raw.y[j] - raw.y[i]);
      }
      const double L = double(path.length());
      CHECK(L > chords * (1 - (is_float ? 1e-6 : 1e-12)));
      CHECK(L < chords * 1.001);
      CHECK(L > 2200 * scale);  // Norisring, the shortest, is ~2.3 km
      CHECK(L < 6000 * scale);
      // Max |curvature| of a race track: tighter than ~30 m radius nowhere (5 m at scale 1:10 is
      // 0.2 1/m * 10), and every track has real corners (IMS, an oval, the gentlest: ~0.005).
      double kmax = 0;
      for (int k = 0; k < 20000; ++k) {
        kmax = std::max(kmax, std::abs(double(path.curvature(path.length() * T(k) / T(20000)))));
      }
      CHECK(kmax * scale < 0.2);
      CHECK(kmax * scale > 0.004);
      // Arc-length parameterisation on real data (points ~5 m apart, |kappa| up to ~0.16):
      // the construction's own check, and central differences of the position (double).
      CHECK(path.arc_length_error() <= 1e-10);
      if (!is_float) {
        const double d = 1e-4 * scale;
        double worst = 0;
        for (double s = d; s < L - d; s += 0.37 * scale) {
          const auto a = path.position(T(s - d)), b = path.position(T(s + d));
          const double kap = double(path.curvature(T(s)));
          const double speed = std::hypot(double(b.x() - a.x()), double(b.y() - a.y())) / (2 * d);
          worst = std::max(worst, std::abs(speed - (1.0 - kap * kap * d * d / 6.0)));
        }
        CHECK(worst <= 1e-8);  // rounding of ~1 km coordinates over 2e-4 m: ~1e-9
      }
      // Widths at the waypoints are the file's values.
      for (std::size_t i = 0; i < n; i += 97) {
        const T s = path.waypoint_s(static_cast<Index>(i));
        CHECK(std::abs(double(path.width_right(s)) - scale * raw.wr[i]) <= 1e-4 * scale);
        CHECK(std::abs(double(path.width_left(s)) - scale * raw.wl[i]) <= 1e-4 * scale);
      }
    }
  }
}
