// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file qp/qps.hpp
/// Reading and writing QPs in the (free or fixed-column) MPS/QPS text format.
///
/// The objective is objective_constant + g'x + 1/2 x'Hx, where objective_constant is minus the RHS
/// value given on the objective row. Sections: NAME, ROWS, COLUMNS (MARKER lines ignored), RHS,
/// RANGES, BOUNDS (UP, LO, FX, FR, MI, PL, BV; LI and UI read as LO and UP), QUADOBJ or
/// QSECTION \<objective row\> (each off-diagonal entry listed once and mirrored), QMATRIX (full
/// matrix, both triangles listed), OBJSENSE (MIN or MAX; MAX negates the objective), ENDATA.
/// - The objective is the first N row; other N rows are free rows and are dropped.
/// - Default bounds 0 <= x < inf. UP with a negative value and no LO gives lb = -inf; UP with value
///   0 and no LO keeps lb = 0 (the fixed bound [0, 0]).
/// - RANGES R on a row with RHS b: E row R > 0 -> [b, b + |R|], R < 0 -> [b - |R|, b];
///   L row -> [b - |R|, b]; G row -> [b, b + |R|].
/// - Only the first RHS, RANGES and BOUNDS set names are used; lines of other sets are ignored.
/// - Numbers are read with strtod ("inf" and "nan" too); a D exponent is read as E.
/// - Free format is tried first; a file that does not parse in it is read in fixed-column format
///   (fields at columns 2-3, 5-12, 15-22, 25-36, 40-47, 50-61), which allows names with blanks.
///
/// The reader allocates (configuration time). Malformed input throws QpsError, whose message starts
/// with "QPS line <number>: ".

#include <pathmpc/qp/problem.hpp>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace pathmpc {

/// A malformed QPS file; line() is the 1-based line number the message names.
class QpsError : public std::runtime_error {
 public:
  /// An error at 1-based line `line` of the input, with its description.
  QpsError(std::size_t line, const std::string& message)
      : std::runtime_error("QPS line " + std::to_string(line) + ": " + message), line_(line) {}
  /// The 1-based line number the error refers to.
  std::size_t line() const noexcept { return line_; }

 private:
  std::size_t line_;
};

/// A QPS file whose dense problem would exceed QpsReadLimits::max_dense_bytes (checked before
/// anything of that size is allocated).
class QpsSizeError : public QpsError {
 public:
  using QpsError::QpsError;
};

/// Limits of the reader. QpProblem is dense: n columns and m rows take 8 (n^2 + m n) bytes for H
/// and A, so a small file may declare a problem too large for the machine.
struct QpsReadLimits {
  /// [bytes] the largest dense problem (H, A and the vectors) read; larger throws QpsSizeError.
  double max_dense_bytes{2.0 * 1024 * 1024 * 1024};
};

/// A QP read from a QPS file, with its names.
struct QpsData {
  std::string name;                         ///< from the NAME line
  QpProblem<double> problem;                ///< the QP (H symmetric, both triangles)
  std::vector<std::string> variable_names;  ///< n, in the order of COLUMNS
  std::vector<std::string> row_names;       ///< m, the non-objective rows in the order of ROWS
};

/// Reads a QPS file from a stream.
/// @throws QpsError on malformed input, QpsSizeError when the dense problem exceeds the limit.
QpsData read_qps(std::istream& in, const QpsReadLimits& limits = {});
/// Reads a QPS file. @throws std::runtime_error when it cannot be opened, QpsError when malformed,
///   QpsSizeError when the dense problem exceeds the limit.
QpsData read_qps_file(const std::string& path, const QpsReadLimits& limits = {});

/// Writes qp in free MPS/QPS format (names C1.., R1.., objective OBJ; numbers with %.17g), so that
/// read_qps() gives back the same numbers exactly (H is written from its lower triangle).
/// @throws std::runtime_error when a ranged row cannot be written exactly (not seen in practice).
void write_qps(std::ostream& out, const QpProblem<double>& qp, const std::string& name);

}  // namespace pathmpc

#include <pathmpc/qp/detail/qps_impl.hpp>
