// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file path_csv.hpp
/// Reading waypoints (and optional road widths) from CSV text.
///
/// Format: one waypoint per line, comma-separated columns `x,y` or `x,y,w_right,w_left` [m]
/// (w_right / w_left: distance from the centre line to the right / left road edge). Every data
/// row has the same number of columns, 2 or 4. Lines that are blank (only white space) or start
/// with '#' are skipped anywhere; a first non-skipped line whose first field is not a number is
/// taken as a header and skipped. Fields may be surrounded by white space; "\r\n" line ends are
/// accepted. Numbers are parsed independently of the locale. All values are multiplied by `scale`.
///
/// Errors: std::runtime_error for a file that cannot be opened and for malformed content (a
/// non-numeric field, a wrong column count, NaN/Inf, a negative width, no data rows), with a
/// message "pathmpc: <file>:<line>: <what>"; std::invalid_argument for a bad scale.

#include <pathmpc/common.hpp>
#include <pathmpc/detail/read_bounded.hpp>
#include <pathmpc/path.hpp>

#include <charconv>
#include <cmath>
#include <cstddef>
#include <fstream>
#include <istream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace pathmpc {

/// The content of a path CSV file.
template <typename Scalar>
struct PathCsvData {
  MatrixX<Scalar> xy;           ///< N x 2 waypoints (x, y) [m]
  VectorX<Scalar> width_right;  ///< N distances to the right edge [m] (empty without widths)
  VectorX<Scalar> width_left;   ///< N distances to the left edge [m] (empty without widths)
  bool has_widths{false};       ///< the file had 4 columns
  std::vector<int> line;        ///< N 1-based line numbers of the rows, for messages
};

namespace detail {

inline std::string csv_trim(const std::string& s) {
  const char* ws = " \t\r\n\f\v";
  const std::size_t b = s.find_first_not_of(ws);
  if (b == std::string::npos) return std::string();
  const std::size_t e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

/// Parses a whole field as a double (locale independent). False if it is not a number.
inline bool csv_parse_double(const std::string& field, double& value) {
  if (field.empty()) return false;
  const char* first = field.data();
  const char* last = field.data() + field.size();
  if (*first == '+') ++first;  // from_chars does not take a leading '+'
  if (first == last) return false;
  const std::from_chars_result r = std::from_chars(first, last, value);
  return r.ec == std::errc() && r.ptr == last;
}

inline std::vector<std::string> csv_split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    out.push_back(csv_trim(line.substr(start, comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

/// The data rows of a path CSV as read so far: every value in double, row by row.
struct CsvRows {
  std::vector<double> values;  ///< columns values per row
  std::vector<int> lines;      ///< each row's 1-based line number
  std::size_t columns{0};      ///< 2 or 4, set by the first data row (0 before it)
  int first_data_line{0};      ///< where the first data row is (for the column-count message)
};

/// Throws the "pathmpc: <source>:<line>: <what>" error of malformed content.
[[noreturn]] inline void csv_fail(const std::string& source, int line, const std::string& what) {
  throw std::runtime_error("pathmpc: " + source + ":" + std::to_string(line) + ": " + what);
}

/// Checks one data row (its column count against the first row's, each value a finite number,
/// widths >= 0) and appends it to rows.
inline void csv_add_row(const std::vector<std::string>& fields, int line_no,
                        const std::string& source, CsvRows& rows) {
  static const char* const kNames[4] = {"x", "y", "w_right", "w_left"};
  if (fields.size() != 2 && fields.size() != 4) {
    csv_fail(source, line_no,
             "expected 2 columns (x,y) or 4 columns (x,y,w_right,w_left), got " +
                 std::to_string(fields.size()));
  }
  if (rows.columns == 0) {
    rows.columns = fields.size();
    rows.first_data_line = line_no;
  } else if (fields.size() != rows.columns) {
    csv_fail(source, line_no,
             "expected " + std::to_string(rows.columns) +
                 " columns like the first data row (line " + std::to_string(rows.first_data_line) +
                 "), got " + std::to_string(fields.size()));
  }
  for (std::size_t k = 0; k < rows.columns; ++k) {
    const std::string column = "column " + std::to_string(k + 1) + " (" + kNames[k] + ")";
    double v = 0;
    if (!csv_parse_double(fields[k], v))
      csv_fail(source, line_no, column + " is not a number: '" + fields[k] + "'");
    if (!std::isfinite(v))
      csv_fail(source, line_no, column + " is not finite: '" + fields[k] + "'");
    if (k >= 2 && v < 0.0)
      csv_fail(source, line_no, column + " is a negative width: '" + fields[k] + "'");
    rows.values.push_back(v);
  }
  rows.lines.push_back(line_no);
}

/// The rows as waypoints and widths, each value multiplied by scale (in double, then rounded
/// once to Scalar).
template <typename Scalar>
PathCsvData<Scalar> csv_to_data(CsvRows&& rows, Scalar scale) {
  const Index n = static_cast<Index>(rows.lines.size());
  PathCsvData<Scalar> out;
  out.has_widths = rows.columns == 4;
  out.xy.resize(n, 2);
  if (out.has_widths) {
    out.width_right.resize(n);
    out.width_left.resize(n);
  }
  const double sc = double(scale);
  for (Index i = 0; i < n; ++i) {
    const double* row = rows.values.data() + static_cast<std::size_t>(i) * rows.columns;
    out.xy(i, 0) = Scalar(row[0] * sc);
    out.xy(i, 1) = Scalar(row[1] * sc);
    if (out.has_widths) {
      out.width_right(i) = Scalar(row[2] * sc);
      out.width_left(i) = Scalar(row[3] * sc);
    }
  }
  out.line = std::move(rows.lines);
  return out;
}

}  // namespace detail

/// Reads waypoints from a stream (at most limits::max_file_bytes, 64 MiB, of it, and at most
/// limits::max_path_csv_rows waypoints). `source` names it in error messages.
/// @throws std::runtime_error on malformed content or a stream longer than the limit,
///   std::invalid_argument when scale is not finite and > 0.
template <typename Scalar = double>
PathCsvData<Scalar> read_path_csv(std::istream& in, Scalar scale = Scalar(1),
                                  const std::string& source = "<stream>") {
  if (!(scale > Scalar(0)) || !std::isfinite(scale)) {
    std::ostringstream os;
    os << "pathmpc: " << source << ": scale = " << scale << " must be finite and > 0";
    throw std::invalid_argument(os.str());
  }
  // At most limits::max_file_bytes: a stream that never ends (/dev/zero) stops there.
  std::istringstream text(detail::read_bounded(in, "pathmpc: " + source));
  detail::CsvRows rows;
  bool header_allowed = true;
  std::string raw;
  int line_no = 0;
  while (std::getline(text, raw)) {
    ++line_no;
    const std::string line = detail::csv_trim(raw);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> fields = detail::csv_split(line);
    double first = 0;
    const bool header = header_allowed && !detail::csv_parse_double(fields[0], first);
    header_allowed = false;
    if (header) continue;
    if (rows.lines.size() >= std::size_t(limits::max_path_csv_rows))
      detail::csv_fail(source, line_no,
                       "more than " + detail::format_number(double(limits::max_path_csv_rows)) +
                           " waypoints (limits::max_path_csv_rows)");
    detail::csv_add_row(fields, line_no, source, rows);
  }
  if (rows.columns == 0) {
    throw std::runtime_error("pathmpc: " + source + ": no data rows (" + std::to_string(line_no) +
                             " lines read)");
  }
  return detail::csv_to_data(std::move(rows), scale);
}

/// Reads waypoints from a file (see read_path_csv).
/// @throws std::runtime_error when the file cannot be opened or is malformed;
///   std::invalid_argument when scale is not finite and > 0.
template <typename Scalar = double>
PathCsvData<Scalar> read_path_csv_file(const std::string& file, Scalar scale = Scalar(1)) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("pathmpc: cannot open path file '" + file + "'");
  return read_path_csv<Scalar>(in, scale, file);
}

/// Reads a file and fits the path through it (with its widths when the file has 4 columns).
/// @throws std::runtime_error as read_path_csv_file; std::invalid_argument for a bad scale, or
///   (as InvalidPathError) when the waypoints are rejected by ReferencePath, with the message
///   prefixed by "<file>:<line>: " of the offending row when there is one.
template <typename Scalar = double>
ReferencePath<Scalar> load_path_csv(const std::string& file, bool closed,
                                    Scalar scale = Scalar(1)) {
  const PathCsvData<Scalar> d = read_path_csv_file<Scalar>(file, scale);
  try {
    if (d.has_widths) return ReferencePath<Scalar>(d.xy, d.width_right, d.width_left, closed);
    return ReferencePath<Scalar>(d.xy, closed);
  } catch (const InvalidPathError& e) {
    std::string where = "pathmpc: " + file;
    if (e.waypoint() >= 0 && e.waypoint() < static_cast<Index>(d.line.size())) {
      where += ":" + std::to_string(d.line[static_cast<std::size_t>(e.waypoint())]);
    }
    throw InvalidPathError(where + ": " + e.what(), e.waypoint());
  }
}

}  // namespace pathmpc
