// The 57 small Maros–Mészáros convex QPs (tests/data/maros_meszaros/), each its own test case:
// read the QPS file, solve cold, compare the objective with the published optimum (BPMPD, 8
// digits, objectives.csv) and check the KKT conditions independently.
#include "test_qp_common.hpp"

#include <pathmpc/qp.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

using namespace pathmpc_test;

namespace {

const std::string kDir = std::string(PATHMPC_TEST_DATA_DIR) + "/maros_meszaros/";

/// The row of objectives.csv for a problem.
struct Published {
  int n = -1, m = -1;
  double constant = 0.0, optimum = 0.0;
  std::string file;
};

Published published(const std::string& name) {
  std::ifstream in(kDir + "objectives.csv");
  REQUIRE(in);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    if (f.size() != 12 || f[0] != name) continue;
    Published p;
    p.n = std::stoi(f[1]);
    p.m = std::stoi(f[2]);
    p.constant = std::stod(f[9]);
    p.optimum = std::stod(f[10]);
    p.file = f[11];
    return p;
  }
  FAIL("no row for " << name << " in objectives.csv");
  return {};
}

void solve_maros_meszaros(const std::string& name) {
  const Published ref = published(name);
  const pathmpc::QpsData data = pathmpc::read_qps_file(kDir + ref.file);
  const pathmpc::QpProblem<double>& qp = data.problem;
  REQUIRE(qp.num_variables() == ref.n);
  REQUIRE(qp.num_constraints() == ref.m);
  CHECK(qp.objective_constant == Approx(ref.constant).margin(1e-12));
  pathmpc::ActiveSetSolver<double> solver(qp.num_variables(), qp.num_constraints());
  const auto t0 = std::chrono::steady_clock::now();
  const auto& r = solver.solve(qp);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Optimum 0 (HS51, HS268, S268, TAME): absolute error; otherwise relative.
  const bool zero = std::abs(ref.optimum) < 1e-5;
  const double f = objective(qp, r.x);
  const double err =
      zero ? std::abs(f - ref.optimum) : std::abs(f - ref.optimum) / std::abs(ref.optimum);
  const KktErrors e = kkt_errors(qp, r.x, r.y_rows, r.y_bounds);
  std::printf(
      "%-9s n %3d m %3d %-8s objective %.10e published %.8e %s error %.1e iterations %5d "
      "prox %3d primal %.1e stationarity %.1e  %.3f s\n",
      name.c_str(), ref.n, ref.m, pathmpc::to_string(r.status), f, ref.optimum,
      zero ? "abs" : "rel", err, r.iterations, r.prox_iterations, e.primal, e.stationarity, secs);
  INFO(name << ": status " << pathmpc::to_string(r.status) << " objective " << f << " published "
            << ref.optimum << " error " << err);
  REQUIRE(r.status == pathmpc::QpStatus::optimal);
  CHECK(err <= 1e-6);
  CHECK(std::abs(r.objective - f) <= 1e-9 * (1.0 + std::abs(f)));
  // Independent KKT check (relative measures; the data themselves have 8 digits).
  CHECK(e.primal <= 1e-8);
  CHECK(e.sign <= 1e-9);
  CHECK(e.complementarity <= 1e-7);
  CHECK(e.stationarity <= 1e-6);
}

}  // namespace

#define PATHMPC_MM_CASE(NAME) \
  TEST_CASE("maros_meszaros " #NAME, "[qp][maros_meszaros]") { solve_maros_meszaros(#NAME); }

PATHMPC_MM_CASE(CVXQP1_S)
PATHMPC_MM_CASE(CVXQP2_S)
PATHMPC_MM_CASE(CVXQP3_S)
PATHMPC_MM_CASE(DPKLO1)
PATHMPC_MM_CASE(DUAL1)
PATHMPC_MM_CASE(DUAL2)
PATHMPC_MM_CASE(DUAL3)
PATHMPC_MM_CASE(DUAL4)
PATHMPC_MM_CASE(DUALC1)
PATHMPC_MM_CASE(DUALC2)
PATHMPC_MM_CASE(DUALC5)
PATHMPC_MM_CASE(DUALC8)
PATHMPC_MM_CASE(GENHS28)
PATHMPC_MM_CASE(HS118)
PATHMPC_MM_CASE(HS21)
PATHMPC_MM_CASE(HS268)
PATHMPC_MM_CASE(HS35)
PATHMPC_MM_CASE(HS35MOD)
PATHMPC_MM_CASE(HS51)
PATHMPC_MM_CASE(HS52)
PATHMPC_MM_CASE(HS53)
PATHMPC_MM_CASE(HS76)
PATHMPC_MM_CASE(LOTSCHD)
PATHMPC_MM_CASE(PRIMAL1)
PATHMPC_MM_CASE(PRIMALC1)
PATHMPC_MM_CASE(PRIMALC2)
PATHMPC_MM_CASE(PRIMALC5)
PATHMPC_MM_CASE(QADLITTL)
PATHMPC_MM_CASE(QAFIRO)
PATHMPC_MM_CASE(QBANDM)
PATHMPC_MM_CASE(QBEACONF)
PATHMPC_MM_CASE(QBORE3D)
PATHMPC_MM_CASE(QBRANDY)
PATHMPC_MM_CASE(QCAPRI)
PATHMPC_MM_CASE(QE226)
PATHMPC_MM_CASE(QFORPLAN)
PATHMPC_MM_CASE(QGROW7)
PATHMPC_MM_CASE(QISRAEL)
PATHMPC_MM_CASE(QPCBLEND)
PATHMPC_MM_CASE(QPCBOEI1)
PATHMPC_MM_CASE(QPCBOEI2)
PATHMPC_MM_CASE(QPCSTAIR)
PATHMPC_MM_CASE(QPTEST)
PATHMPC_MM_CASE(QRECIPE)
PATHMPC_MM_CASE(QSC205)
PATHMPC_MM_CASE(QSCAGR25)
PATHMPC_MM_CASE(QSCAGR7)
PATHMPC_MM_CASE(QSCFXM1)
PATHMPC_MM_CASE(QSCORPIO)
PATHMPC_MM_CASE(QSCTAP1)
PATHMPC_MM_CASE(QSHARE1B)
PATHMPC_MM_CASE(QSHARE2B)
PATHMPC_MM_CASE(QSTAIR)
PATHMPC_MM_CASE(S268)
PATHMPC_MM_CASE(TAME)
PATHMPC_MM_CASE(VALUES)
PATHMPC_MM_CASE(ZECEVIC2)

TEST_CASE("maros_meszaros: every problem of objectives.csv has its test case",
          "[qp][maros_meszaros]") {
  std::ifstream in(kDir + "objectives.csv");
  REQUIRE(in);
  std::string line;
  std::getline(in, line);
  int rows = 0;
  const auto& tests = Catch::getRegistryHub().getTestCaseRegistry().getAllTests();
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::string name = line.substr(0, line.find(','));
    ++rows;
    bool found = false;
    for (const auto& t : tests) found = found || t.name == "maros_meszaros " + name;
    INFO(name);
    CHECK(found);
    std::ifstream sif(kDir + name + ".SIF");
    CHECK(sif.good());
  }
  CHECK(rows == 57);
}
