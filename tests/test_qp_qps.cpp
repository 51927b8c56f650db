// QPS reader and writer: every section, bound type and range rule on small hand-written files,
// fixed-column format with blanks in names, malformed files (message names the line), and exact
// round trips through the writer.
#include "test_qp_common.hpp"

#include <pathmpc/qp/qps.hpp>

#include <sstream>

using pathmpc::QpsData;
using pathmpc::QpsError;
using namespace pathmpc_test;

namespace {

using pathmpc_test::kInf;

QpsData read_string(const std::string& text) {
  std::istringstream in(text);
  return pathmpc::read_qps(in);
}

/// Expects a QpsError naming the given line.
void expect_error(const std::string& text, std::size_t line, const std::string& fragment) {
  try {
    read_string(text);
    FAIL("no error; expected one on line " << line);
  } catch (const QpsError& e) {
    const std::string msg = e.what();
    INFO(msg);
    CHECK(e.line() == line);
    CHECK(msg.find("line " + std::to_string(line) + ":") != std::string::npos);
    CHECK(msg.find(fragment) != std::string::npos);
  }
}

bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

template <typename Derived>
bool same_array(const Eigen::MatrixBase<Derived>& a, const Eigen::MatrixBase<Derived>& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index j = 0; j < a.cols(); ++j)
    for (Eigen::Index i = 0; i < a.rows(); ++i)
      if (!same(a(i, j), b(i, j))) return false;
  return true;
}

void expect_same_qp(const pathmpc::QpProblem<double>& a, const pathmpc::QpProblem<double>& b) {
  CHECK(same_array(a.H, b.H));
  CHECK(same_array(a.g, b.g));
  CHECK(same_array(a.A, b.A));
  CHECK(same_array(a.lbA, b.lbA));
  CHECK(same_array(a.ubA, b.ubA));
  CHECK(same_array(a.lb, b.lb));
  CHECK(same_array(a.ub, b.ub));
  CHECK(same(a.objective_constant, b.objective_constant));
}

}  // namespace

TEST_CASE("qps: free format, every section and bound type", "[qp][qps]") {
  const std::string text =
      "* a comment line\n"
      "NAME          TEST1 problem\n"
      "ROWS\n"
      " E  EQ1\n"
      " N  COST\n"
      " L  LIM1\n"
      " G  LIM2\n"
      " E  RNGPOS\n"
      " E  RNGNEG\n"
      " L  RNGL\n"
      " G  RNGG\n"
      " N  OTHER\n"
      "COLUMNS\n"
      "    X1        COST      1.5          EQ1       1.0\n"
      "    MARKER                 'MARKER'                 'INTORG'\n"
      "    X1        LIM1      2.0\n"
      "    X2        COST      -2.0         LIM2      3.0\n"
      "    X2        OTHER     99.0\n"
      "    MARKER                 'MARKER'                 'INTEND'\n"
      "    X3        RNGPOS    1.0          RNGNEG    1.0\n"
      "    X4        RNGL      1.0          RNGG      1D0\n"
      "    X5        EQ1       -1.0\n"
      "    X6        LIM1      1.0\n"
      "    X7        LIM2      1.0\n"
      "    X8        EQ1       2.0\n"
      "    X9        LIM1      4.0\n"
      "    X10       COST      0.0\n"
      "RHS\n"
      "    RHS       COST      -7.25        EQ1       4.0\n"
      "    RHS       LIM1      10.0         LIM2      -5.0\n"
      "    RHS       RNGPOS    1.0          RNGNEG    2.0\n"
      "    RHS       RNGL      3.0          RNGG      4.0\n"
      "    RHS       OTHER     123.0\n"
      "    OTHERSET  EQ1       1000.0\n"
      "RANGES\n"
      "    RNG       RNGPOS    0.5          RNGNEG    -0.5\n"
      "    RNG       RNGL      -2.0         RNGG      -2.0\n"
      "BOUNDS\n"
      " UP BND       X1        4.0\n"
      " LO BND       X2        -1.0\n"
      " UP BND       X2        1.0\n"
      " FX BND       X3        2.5\n"
      " FR BND       X4\n"
      " MI BND       X5\n"
      " UP BND       X5        3.0\n"
      " PL BND       X6\n"
      " BV BND       X7\n"
      " UP BND       X8        0.0\n"
      " UP BND       X9        -2.0\n"
      " LO OTHERBND  X10       5.0\n"
      "QUADOBJ\n"
      "    X1        X1        2.0\n"
      "    X1        X2        0.5\n"
      "    X3        X2        -0.25\n"
      "ENDATA\n";
  const QpsData d = read_string(text);
  const auto& qp = d.problem;
  CHECK(d.name == "TEST1 problem");
  REQUIRE(qp.num_variables() == 10);
  REQUIRE(qp.num_constraints() == 7);  // the two N rows are not rows of A
  CHECK(d.variable_names.front() == "X1");
  CHECK(d.variable_names.back() == "X10");
  CHECK(d.row_names ==
        std::vector<std::string>{"EQ1", "LIM1", "LIM2", "RNGPOS", "RNGNEG", "RNGL", "RNGG"});
  // Objective: first N row (not the first row); entries of the other N row ignored.
  CHECK(qp.g(0) == 1.5);
  CHECK(qp.g(1) == -2.0);
  CHECK(qp.g.tail(8).isZero());
  CHECK(qp.objective_constant == 7.25);  // minus the RHS of the objective row
  // A.
  CHECK(qp.A(0, 0) == 1.0);
  CHECK(qp.A(0, 4) == -1.0);
  CHECK(qp.A(0, 7) == 2.0);
  CHECK(qp.A(1, 0) == 2.0);
  CHECK(qp.A(1, 5) == 1.0);
  CHECK(qp.A(1, 8) == 4.0);
  CHECK(qp.A(2, 1) == 3.0);
  CHECK(qp.A(5, 3) == 1.0);
  CHECK(qp.A(6, 3) == 1.0);  // "1D0"
  CHECK(qp.A.cwiseAbs().sum() == 19.0);
  // Rows: E, L, G; RANGES rules (only the first RHS set).
  CHECK(qp.lbA(0) == 4.0);
  CHECK(qp.ubA(0) == 4.0);
  CHECK(qp.lbA(1) == -kInf);
  CHECK(qp.ubA(1) == 10.0);
  CHECK(qp.lbA(2) == -5.0);
  CHECK(qp.ubA(2) == kInf);
  CHECK(qp.lbA(3) == 1.0);  // E, R > 0: [b, b + |R|]
  CHECK(qp.ubA(3) == 1.5);
  CHECK(qp.lbA(4) == 1.5);  // E, R < 0: [b - |R|, b]
  CHECK(qp.ubA(4) == 2.0);
  CHECK(qp.lbA(5) == 1.0);  // L: [b - |R|, b]
  CHECK(qp.ubA(5) == 3.0);
  CHECK(qp.lbA(6) == 4.0);  // G: [b, b + |R|]
  CHECK(qp.ubA(6) == 6.0);
  // Bounds.
  CHECK(qp.lb(0) == 0.0);
  CHECK(qp.ub(0) == 4.0);
  CHECK(qp.lb(1) == -1.0);
  CHECK(qp.ub(1) == 1.0);
  CHECK(qp.lb(2) == 2.5);
  CHECK(qp.ub(2) == 2.5);
  CHECK(qp.lb(3) == -kInf);
  CHECK(qp.ub(3) == kInf);
  CHECK(qp.lb(4) == -kInf);
  CHECK(qp.ub(4) == 3.0);
  CHECK(qp.lb(5) == 0.0);
  CHECK(qp.ub(5) == kInf);
  CHECK(qp.lb(6) == 0.0);
  CHECK(qp.ub(6) == 1.0);
  CHECK(qp.lb(7) == 0.0);  // UP 0 without LO: fixed at 0
  CHECK(qp.ub(7) == 0.0);
  CHECK(qp.lb(8) == -kInf);  // UP < 0 without LO: lower bound -inf
  CHECK(qp.ub(8) == -2.0);
  CHECK(qp.lb(9) == 0.0);  // the other bound set is ignored
  CHECK(qp.ub(9) == kInf);
  // QUADOBJ: off-diagonals mirrored.
  CHECK(qp.H(0, 0) == 2.0);
  CHECK(qp.H(0, 1) == 0.5);
  CHECK(qp.H(1, 0) == 0.5);
  CHECK(qp.H(2, 1) == -0.25);
  CHECK(qp.H(1, 2) == -0.25);
  CHECK(qp.H.cwiseAbs().sum() == 2.0 + 1.0 + 0.5);
}

TEST_CASE("qps: QSECTION, QMATRIX, OBJSENSE, CRLF, sets without names", "[qp][qps]") {
  const std::string head =
      "NAME Q\r\nROWS\r\n N obj\r\n G c1\r\nCOLUMNS\r\n x obj 1 c1 1\r\n y obj 2 c1 1\r\n"
      "RHS\r\n c1 1\r\n obj 3\r\nBOUNDS\r\n UP x 4\r\n";
  const QpsData a = read_string(head + "QSECTION obj\r\n x y 0.5\r\n y y 2\r\nENDATA\r\n");
  CHECK(a.problem.H(0, 1) == 0.5);
  CHECK(a.problem.H(1, 0) == 0.5);
  CHECK(a.problem.H(1, 1) == 2.0);
  CHECK(a.problem.lbA(0) == 1.0);
  CHECK(a.problem.objective_constant == -3.0);
  CHECK(a.problem.ub(0) == 4.0);
  const QpsData b = read_string(head + "QMATRIX\r\n x y 0.5\r\n y x 0.5\r\n y y 2\r\nENDATA\r\n");
  CHECK(b.problem.H(0, 1) == 0.5);
  CHECK(b.problem.H(1, 0) == 0.5);
  // Found by fuzzing: (x, y) without an equal (y, x) gave an asymmetric H.
  expect_error(head + "QMATRIX\r\n x y 0.5\r\n y y 2\r\nENDATA\r\n", 14,
               "QMATRIX entry (x, y) = 0.5 differs from (y, x) = 0");
  expect_error(head + "QMATRIX\r\n x y 0.5\r\n y x 0.25\r\nENDATA\r\n", 14,
               "differs from (y, x) = 0.25");
  const QpsData c = read_string("NAME\nOBJSENSE\n    MAX\nROWS\n N o\nCOLUMNS\n x o 1\nENDATA\n");
  CHECK(c.problem.g(0) == -1.0);
  expect_error(head + "QSECTION c1\r\n x y 1\r\nENDATA\r\n", 13, "quadratic constraints");
}

TEST_CASE("qps: fixed-column format with blanks in names", "[qp][qps]") {
  // Fields at columns 2-3, 5-12, 15-22, 25-36, 40-47, 50-61.
  auto line = [](const char* f1, const char* f2, const char* f3 = "", const char* f4 = "",
                 const char* f5 = "", const char* f6 = "") {
    std::string s(61, ' ');
    auto put = [&s](std::size_t col, const std::string& v) { s.replace(col - 1, v.size(), v); };
    put(2, f1);
    put(5, f2);
    put(15, f3);
    put(25, f4);
    put(40, f5);
    put(50, f6);
    return s + "\n";
  };
  const std::string text =
      "NAME          FIXED\nROWS\n" + line("E", "ROW A 1") + line("N", "OB J") +
      line("L", "ROW B 2") + "COLUMNS\n" + line("", "COL 1", "ROW A 1", "1.", "OB J", "2.5") +
      line("", "COL 1", "ROW B 2", "-3.") + line("", "COL 2", "ROW B 2", "1.5") + "RHS\n" +
      line("", "RHS 1", "ROW A 1", "7.", "OB J", "1.") + line("", "RHS 1", "ROW B 2", "2.") +
      "RANGES\n" + line("", "RNG 1", "ROW A 1", "-2.") + "BOUNDS\n" +
      line("UP", "BND 1", "COL 1", "10.") + line("MI", "BND 1", "COL 2") + "ENDATA\n";
  const QpsData d = read_string(text);
  const auto& qp = d.problem;
  REQUIRE(qp.num_variables() == 2);
  REQUIRE(qp.num_constraints() == 2);
  CHECK(d.variable_names == std::vector<std::string>{"COL 1", "COL 2"});
  CHECK(d.row_names == std::vector<std::string>{"ROW A 1", "ROW B 2"});
  CHECK(qp.g(0) == 2.5);
  CHECK(qp.objective_constant == -1.0);
  CHECK(qp.A(0, 0) == 1.0);
  CHECK(qp.A(1, 0) == -3.0);
  CHECK(qp.A(1, 1) == 1.5);
  CHECK(qp.lbA(0) == 5.0);
  CHECK(qp.ubA(0) == 7.0);
  CHECK(qp.lbA(1) == -kInf);
  CHECK(qp.ubA(1) == 2.0);
  CHECK(qp.ub(0) == 10.0);
  CHECK(qp.lb(1) == -kInf);
  CHECK(qp.ub(1) == kInf);
}

TEST_CASE("qps: malformed files name the line", "[qp][qps]") {
  const std::string ok_head = "NAME X\nROWS\n N obj\n L r1\nCOLUMNS\n";
  expect_error("NAME X\nROWS\n N obj\n Q r1\nCOLUMNS\nENDATA\n", 4, "unknown row type");
  expect_error("NAME X\nROWS\n N obj\n L r1\n L r1\nCOLUMNS\nENDATA\n", 5, "duplicate row");
  expect_error(ok_head + " x r2 1\nENDATA\n", 6, "unknown row 'r2'");
  expect_error(ok_head + " x r1 1.2.3\nENDATA\n", 6, "not a number");
  expect_error(ok_head + " x r1\nENDATA\n", 6, "COLUMNS line");
  expect_error(ok_head + " x r1 1\nRHS\n rhs r9 1\nENDATA\n", 8, "unknown row 'r9'");
  expect_error(ok_head + " x r1 1\nRANGES\n rng obj 1\nENDATA\n", 8, "RANGES on the free row");
  expect_error(ok_head + " x r1 1\nBOUNDS\n XX bnd x 1\nENDATA\n", 8, "unknown bound type");
  expect_error(ok_head + " x r1 1\nBOUNDS\n UP bnd y 1\nENDATA\n", 8, "unknown column 'y'");
  expect_error(ok_head + " x r1 1\nBOUNDS\n UP bnd x\nENDATA\n", 8, "unknown column 'bnd'");
  expect_error(ok_head + " x r1 1\nBOUNDS\n UP bnd x y\nENDATA\n", 8, "not a number: 'y'");
  expect_error(ok_head + " x r1 1\nQUADOBJ\n x z 1\nENDATA\n", 8, "unknown column 'z'");
  expect_error(ok_head + " x r1 1\nFOO\nENDATA\n", 7, "unknown section");
  expect_error(ok_head + " x r1 1\n", 7, "missing ENDATA");
  expect_error(ok_head + " x r1 1\nENDATA\n x r1 1\n", 8, "after ENDATA");
  expect_error("NAME X\n x r1 1\n", 2, "before ROWS");
  expect_error("NAME X\nCOLUMNS\n", 2, "out of order");
}

TEST_CASE("qps: the writer round-trips exactly through the reader", "[qp][qps]") {
  auto g = rng(1301);
  for (int i = 0; i < 200; ++i) {
    const int n = uniform_int(g, 1, 12), m = uniform_int(g, 0, 12);
    pathmpc::QpProblem<double> qp(n, m);
    qp.H = random_hessian(g, n, 10.0, uniform(g, 1e-3, 1e3), coin(g, 0.3) ? 1 : 0);
    for (int j = 0; j < n; ++j) {
      qp.g(j) = coin(g, 0.2) ? 0.0 : normal(g) * std::pow(10.0, uniform_int(g, -8, 8));
      const int kind = uniform_int(g, 0, 6);
      const double a = normal(g) / 3.0, b = a + uniform(g, 0.0, 1.0);
      if (kind == 0) qp.lb(j) = qp.ub(j) = a;          // fixed
      if (kind == 1) qp.lb(j) = a, qp.ub(j) = b;       // two-sided
      if (kind == 2) qp.ub(j) = b;                     // upper only (lb = -inf)
      if (kind == 3) qp.lb(j) = a;                     // lower only
      if (kind == 4) qp.lb(j) = 0.0, qp.ub(j) = kInf;  // the default
      if (kind == 5) qp.lb(j) = 0.0, qp.ub(j) = -0.5;  // crossed (kept as data)
      if (kind == 6) qp.lb(j) = -kInf, qp.ub(j) = -1.0;
    }
    for (int r = 0; r < m; ++r) {
      for (int j = 0; j < n; ++j) qp.A(r, j) = coin(g, 0.5) ? normal(g) / 7.0 : 0.0;
      const int kind = uniform_int(g, 0, 4);
      const double a = normal(g) * std::pow(10.0, uniform_int(g, -3, 3)),
                   b = a + uniform(g, 0.0, 3.0);
      if (kind == 0) qp.lbA(r) = qp.ubA(r) = a;
      if (kind == 1) qp.lbA(r) = a, qp.ubA(r) = b;  // ranged, often opposite signs
      if (kind == 2) qp.lbA(r) = a;
      if (kind == 3) qp.ubA(r) = b;
      // kind 4: free row
    }
    qp.objective_constant = coin(g, 0.5) ? normal(g) : 0.0;
    std::ostringstream out;
    pathmpc::write_qps(out, qp, "round trip " + std::to_string(i));
    const QpsData back = read_string(out.str());
    INFO("case " << i << "\n" << out.str());
    CHECK(back.name == "round_trip_" + std::to_string(i));
    REQUIRE(back.problem.num_variables() == n);
    REQUIRE(back.problem.num_constraints() == m);
    expect_same_qp(qp, back.problem);
  }
}

TEST_CASE("qps: Maros-Meszaros files read, write and read back identically", "[qp][qps]") {
  const std::string dir = std::string(PATHMPC_TEST_DATA_DIR) + "/maros_meszaros/";
  for (const char* name : {"HS21", "HS118", "QFORPLAN", "QPCBOEI2", "QRECIPE", "GENHS28"}) {
    const QpsData d = pathmpc::read_qps_file(dir + name + ".SIF");
    std::ostringstream out;
    pathmpc::write_qps(out, d.problem, d.name);
    const QpsData back = read_string(out.str());
    INFO(name);
    CHECK(back.name == d.name);
    expect_same_qp(d.problem, back.problem);
  }
  // HS21: RHS 100 on the objective row -> constant -100.
  CHECK(pathmpc::read_qps_file(dir + "HS21.SIF").problem.objective_constant == -100.0);
  CHECK_THROWS_AS(pathmpc::read_qps_file(dir + "NO_SUCH_FILE.SIF"), std::runtime_error);
}

// Hardening: a small file may declare a dense problem far beyond the machine (the fuzzed file
// declared 40,000 rows and columns: 25.6 GB of H and A). The reader refuses it before allocating.
TEST_CASE("qps: a file declaring a huge dense problem is refused before allocating", "[qp][qps]") {
  const int n = 12000;  // 8 (n^2 + n^2) bytes = 2.3 GB > the 2 GiB default
  std::ostringstream text;
  text << "NAME HUGE\nROWS\n N obj\n";
  for (int i = 0; i < n; ++i) text << " L R" << i << "\n";
  text << "COLUMNS\n";
  for (int j = 0; j < n; ++j) text << " C" << j << " R" << j << " 1\n";
  text << "RHS\n RHS R0 1\nENDATA\n";
  const std::string file = text.str();
  const std::size_t endata_line = std::size_t(n) * 2 + 7;
  try {
    std::istringstream in(file);
    pathmpc::read_qps(in);
    FAIL("a 2.3 GB dense problem was read");
  } catch (const pathmpc::QpsSizeError& e) {
    const std::string msg = e.what();
    INFO(msg);
    CHECK(e.line() == endata_line);  // the size is known at ENDATA
    CHECK(msg.find("12000 variables and 12000 rows needs 2.3 GB") != std::string::npos);
    CHECK(msg.find("QpsReadLimits::max_dense_bytes") != std::string::npos);
  }
  // The limit is the caller's: a small one refuses a small QP, a large one is not consulted for it.
  const std::string small = "NAME S\nROWS\n N obj\n L r\nCOLUMNS\n x r 1\nRHS\n RHS r 1\nENDATA\n";
  pathmpc::QpsReadLimits tight;
  tight.max_dense_bytes = 8 * (1 + 1 + 3 + 2) - 1;  // one byte short of this QP (n = m = 1)
  std::istringstream a(small), b(small);
  CHECK_THROWS_AS(pathmpc::read_qps(a, tight), pathmpc::QpsSizeError);
  tight.max_dense_bytes += 1;
  CHECK(pathmpc::read_qps(b, tight).problem.num_variables() == 1);
}
