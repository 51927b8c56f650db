// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file qp/detail/qps_impl.hpp
/// Bodies of the QPS reader and writer (see qp/qps.hpp).

#include <pathmpc/detail/read_bounded.hpp>
#include <pathmpc/detail/validate.hpp>
#include <pathmpc/qp/qps.hpp>

#include <sstream>
#include <type_traits>

namespace pathmpc {
namespace detail {

inline std::string qps_trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

inline std::string qps_upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

inline std::vector<std::string> qps_split(const std::string& s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i >= s.size()) break;
    std::size_t j = i;
    while (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j]))) ++j;
    out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

/// Fixed-column MPS fields (1-based columns 2-3, 5-12, 15-22, 25-36, 40-47, 50-61), trimmed.
inline std::vector<std::string> qps_fixed_fields(const std::string& s) {
  static const std::size_t kBegin[6] = {1, 4, 14, 24, 39, 49};
  static const std::size_t kEnd[6] = {3, 12, 22, 36, 47, 61};
  std::vector<std::string> out(6);
  for (int f = 0; f < 6; ++f) {
    if (s.size() > kBegin[f]) out[f] = qps_trim(s.substr(kBegin[f], kEnd[f] - kBegin[f]));
  }
  // Text beyond column 61 is not part of any field.
  return out;
}

/// A number of a QPS field: strtod (long double: strtold), whole token, D exponent read as E.
template <typename T = double>
T qps_number(const std::string& token, std::size_t line) {
  std::string t = token;
  for (char& c : t) {
    if (c == 'd' || c == 'D') c = 'e';
  }
  if (t.empty()) throw QpsError(line, "missing number");
  const char* begin = t.c_str();
  char* end = nullptr;
  const T v = std::is_same<T, long double>::value ? T(std::strtold(begin, &end))
                                                  : T(std::strtod(begin, &end));
  if (end == begin || *end != '\0') throw QpsError(line, "not a number: '" + token + "'");
  return v;
}

/// The far end of a ranged row, b +- |R|, as the reader computes it: in long double, rounded once.
inline double qps_range_end(double b, long double range, bool up) {
  const long double r = range < 0 ? -range : range;
  return static_cast<double>(up ? static_cast<long double>(b) + r
                                : static_cast<long double>(b) - r);
}

/// One parse of the whole file in free (fixed = false) or fixed-column format.
class QpsParser {
 public:
  QpsParser(const std::vector<std::string>& lines, bool fixed, const QpsReadLimits& limits)
      : lines_(lines), fixed_(fixed), limits_(limits) {}

  /// Parses every line, section by section; throws QpsError naming the line of the first fault.
  QpsData parse() {
    for (std::size_t li = 0; li < lines_.size(); ++li) {
      line_ = li + 1;
      const std::string& raw = lines_[li];
      if (raw.empty() || raw[0] == '*' || qps_trim(raw).empty()) continue;
      if (section_ == Section::done) throw error("text after ENDATA");
      if (std::isspace(static_cast<unsigned char>(raw[0])))
        parse_data_line(raw);
      else
        parse_header(raw);  // a section header starts in column 1
    }
    if (section_ != Section::done) {
      line_ = lines_.size() + 1;
      throw error("missing ENDATA");
    }
    return build();
  }

 private:
  enum class Section { none, rows, columns, rhs, ranges, bounds, quad, objsense, done };

  /// NAME or a section header: checks the order of the sections and enters the new one.
  void parse_header(const std::string& raw) {
    const std::vector<std::string> tok = qps_split(raw);
    const std::string head = qps_upper(tok[0]);
    const Section s = section_;
    const bool after_columns = s == Section::columns || s == Section::rhs;
    if (head == "NAME") {
      if (have_name_ || s != Section::none) throw error("NAME must come first, once");
      have_name_ = true;
      data_.name = qps_trim(raw.substr(4));
    } else if (head == "ROWS") {
      enter(s == Section::none || s == Section::objsense, head, Section::rows);
    } else if (head == "COLUMNS") {
      enter(s == Section::rows, head, Section::columns);
    } else if (head == "RHS") {
      enter(s == Section::columns, head, Section::rhs);
    } else if (head == "RANGES") {
      enter(after_columns, head, Section::ranges);
    } else if (head == "BOUNDS") {
      enter(after_columns || s == Section::ranges, head, Section::bounds);
    } else if (head == "QUADOBJ" || head == "QSECTION" || head == "QMATRIX") {
      enter(after_columns || s == Section::ranges || s == Section::bounds, head, Section::quad);
      start_quadratic_section(head, tok);
    } else if (head == "OBJSENSE") {
      enter(s == Section::none, head, Section::objsense);
      if (tok.size() > 1) set_sense(tok[1]);
    } else if (head == "ENDATA") {
      if (s == Section::none || s == Section::rows || s == Section::objsense)
        throw error("ENDATA before COLUMNS");
      section_ = Section::done;
    } else {
      throw error("unknown section '" + tok[0] + "'");
    }
  }

  /// Enters section `next` when the order allows it (`ok`).
  void enter(bool ok, const std::string& head, Section next) {
    expect_order(ok, head);
    section_ = next;
  }

  /// QUADOBJ / QSECTION (one triangle) or QMATRIX (both): the objective's Hessian, once.
  void start_quadratic_section(const std::string& head, const std::vector<std::string>& tok) {
    if (head == "QSECTION") {
      const std::string row = tok.size() > 1 ? tok[1] : std::string();
      if (row != objective_name_) {
        throw error("QSECTION for row '" + row +
                    "': quadratic constraints are not supported (only the objective)");
      }
    }
    if (quad_seen_) throw error("a second quadratic objective section");
    quad_seen_ = true;
    quad_full_ = head == "QMATRIX";
  }

  /// A data line of the current section.
  void parse_data_line(const std::string& raw) {
    switch (section_) {
      case Section::none:
        throw error("data line before ROWS");
      case Section::objsense: {
        const std::vector<std::string> tok = qps_split(raw);
        if (tok.size() != 1) throw error("OBJSENSE expects MIN or MAX");
        set_sense(tok[0]);
        break;
      }
      case Section::rows:
        parse_row(raw);
        break;
      case Section::columns:
        parse_column(raw);
        break;
      case Section::rhs:
        parse_rhs_or_range(raw, false);
        break;
      case Section::ranges:
        parse_rhs_or_range(raw, true);
        break;
      case Section::bounds:
        parse_bound(raw);
        break;
      case Section::quad:
        parse_quad(raw);
        break;
      case Section::done:
        break;
    }
  }

  struct Row {
    char type;    // 'N', 'E', 'L', 'G'
    Index index;  // row of A, -1 for N rows
    double rhs = 0.0;
    long double range = 0.0L;
    bool has_range = false;
  };
  struct Entry {
    Index i;
    Index j;
    double v;
    std::size_t line = 0;  // where it was read (quadratic entries)
  };

  // QMATRIX lists both triangles; an entry without its equal mirror would leave H asymmetric
  // (QpsData promises a symmetric H, and the writer keeps one triangle).
  void check_symmetric(const Eigen::MatrixXd& H) const {
    for (const Entry& e : q_) {
      if (!(H(e.i, e.j) == H(e.j, e.i))) {
        const std::string& a = col_names_[std::size_t(e.i)];
        const std::string& b = col_names_[std::size_t(e.j)];
        throw QpsError(e.line, "QMATRIX entry (" + a + ", " + b +
                                   ") = " + format_number(H(e.i, e.j)) + " differs from (" + b +
                                   ", " + a + ") = " + format_number(H(e.j, e.i)) +
                                   ": QMATRIX lists both triangles of a symmetric matrix");
      }
    }
  }

  // Refuses, before allocating, a dense problem larger than the limit.
  void check_dense_size(Index n, Index m) const {
    const double dn = double(n), dm = double(m);
    const double bytes = 8.0 * (dn * dn + dm * dn + 3.0 * dn + 2.0 * dm);
    if (!(bytes <= limits_.max_dense_bytes)) {
      char msg[240];
      std::snprintf(msg, sizeof msg,
                    "the dense QP of %lld variables and %lld rows needs %.3g GB, more than the "
                    "limit of %.3g GB (QpsReadLimits::max_dense_bytes)",
                    static_cast<long long>(n), static_cast<long long>(m), bytes / 1e9,
                    limits_.max_dense_bytes / 1e9);
      throw QpsSizeError(line_, msg);
    }
  }

  QpsError error(const std::string& what) const {
    return QpsError(line_, what + (fixed_ ? " (fixed-column format)" : ""));
  }
  void expect_order(bool ok, const std::string& what) const {
    if (!ok) throw error("section " + what + " out of order");
  }
  void set_sense(const std::string& s) {
    const std::string u = qps_upper(s);
    if (u == "MAX" || u == "MAXIMIZE") {
      maximise_ = true;
    } else if (u == "MIN" || u == "MINIMIZE") {
      maximise_ = false;
    } else {
      throw error("OBJSENSE expects MIN or MAX, not '" + s + "'");
    }
  }

  std::vector<std::string> fields(const std::string& raw) const {
    return fixed_ ? qps_fixed_fields(raw) : qps_split(raw);
  }

  const Row* find_row(const std::string& name) const {
    const auto it = row_ids_.find(name);
    return it == row_ids_.end() ? nullptr : &rows_[it->second];
  }
  Index find_column(const std::string& name) const {
    const auto it = col_ids_.find(name);
    if (it == col_ids_.end()) throw error("unknown column '" + name + "'");
    return it->second;
  }

  void parse_row(const std::string& raw) {
    std::string type, name;
    if (fixed_) {
      const auto f = qps_fixed_fields(raw);
      type = f[0];
      name = f[1];
    } else {
      const auto t = qps_split(raw);
      if (t.size() != 2) throw error("ROWS line needs a type and a name");
      type = t[0];
      name = t[1];
    }
    type = qps_upper(type);
    if (name.empty()) throw error("ROWS line without a name");
    if (type != "N" && type != "E" && type != "L" && type != "G") {
      throw error("unknown row type '" + type + "'");
    }
    if (row_ids_.count(name)) throw error("duplicate row '" + name + "'");
    Row row{type[0], -1};
    if (type == "N") {
      if (objective_name_.empty()) objective_name_ = name;
    } else {
      row.index = static_cast<Index>(row_names_.size());
      row_names_.push_back(name);
    }
    row_ids_.emplace(name, rows_.size());
    rows_.push_back(row);
  }

  void parse_column(const std::string& raw) {
    std::string col;
    std::vector<std::pair<std::string, std::string>> pairs;
    if (fixed_) {
      const auto f = qps_fixed_fields(raw);
      if (f[2] == "'MARKER'" || f[3] == "'MARKER'") return;
      col = f[1];
      pairs.emplace_back(f[2], f[3]);
      if (!f[4].empty() || !f[5].empty()) pairs.emplace_back(f[4], f[5]);
    } else {
      const auto t = qps_split(raw);
      for (const auto& s : t) {
        if (s == "'MARKER'") return;
      }
      if (t.size() != 3 && t.size() != 5) {
        throw error("COLUMNS line needs a column and one or two (row, value) pairs");
      }
      col = t[0];
      pairs.emplace_back(t[1], t[2]);
      if (t.size() == 5) pairs.emplace_back(t[3], t[4]);
    }
    if (col.empty()) throw error("COLUMNS line without a column name");
    Index j;
    const auto it = col_ids_.find(col);
    if (it == col_ids_.end()) {
      j = static_cast<Index>(col_names_.size());
      col_ids_.emplace(col, j);
      col_names_.push_back(col);
      cost_.push_back(0.0);
      lb_.push_back(0.0);
      ub_.push_back(std::numeric_limits<double>::infinity());
      lb_set_.push_back(false);
    } else {
      j = it->second;
    }
    for (const auto& pr : pairs) {
      const Row* row = find_row(pr.first);
      if (!row) throw error("unknown row '" + pr.first + "'");
      const double v = qps_number(pr.second, line_);
      if (row->type == 'N') {
        if (pr.first == objective_name_) cost_[static_cast<std::size_t>(j)] = v;
      } else {
        a_.push_back({row->index, j, v});
      }
    }
  }

  void parse_rhs_or_range(const std::string& raw, bool range) {
    std::string set;
    std::vector<std::pair<std::string, std::string>> pairs;
    if (fixed_) {
      const auto f = qps_fixed_fields(raw);
      set = f[1];
      pairs.emplace_back(f[2], f[3]);
      if (!f[4].empty() || !f[5].empty()) pairs.emplace_back(f[4], f[5]);
    } else {
      const auto t = qps_split(raw);
      std::size_t k = 0;
      if (t.size() == 3 || t.size() == 5) {
        set = t[0];
        k = 1;
      } else if (t.size() != 2 && t.size() != 4) {
        throw error(std::string(range ? "RANGES" : "RHS") +
                    " line needs [set] and one or two (row, value) pairs");
      }
      for (; k + 1 < t.size(); k += 2) pairs.emplace_back(t[k], t[k + 1]);
    }
    std::string& first = range ? range_set_ : rhs_set_;
    if (!first_set_seen(range)) {
      first = set;
      (range ? range_seen_ : rhs_seen_) = true;
    } else if (set != first) {
      return;  // another set: ignored
    }
    for (const auto& pr : pairs) {
      const auto it = row_ids_.find(pr.first);
      if (it == row_ids_.end()) throw error("unknown row '" + pr.first + "'");
      Row& row = rows_[it->second];
      if (range) {
        if (row.type == 'N') throw error("RANGES on the free row '" + pr.first + "'");
        row.range = qps_number<long double>(pr.second, line_);
        row.has_range = true;
        continue;
      }
      const double v = qps_number(pr.second, line_);
      if (row.type == 'N') {
        if (pr.first == objective_name_) constant_ = -v;
      } else {
        row.rhs = v;
      }
    }
  }
  bool first_set_seen(bool range) const { return range ? range_seen_ : rhs_seen_; }

  /// The fields of a BOUNDS line; value is empty for the types that take none (FR, MI, PL, BV).
  struct BoundLine {
    std::string type, set, col, value;
  };

  /// Splits a BOUNDS line into its fields (free format: the set name is optional).
  BoundLine bound_fields(const std::string& raw) const {
    BoundLine b;
    if (fixed_) {
      const auto f = qps_fixed_fields(raw);
      return {qps_upper(f[0]), f[1], f[2], f[3]};
    }
    const auto t = qps_split(raw);
    if (t.empty()) return b;  // no type: parse_bound() skips the line
    b.type = qps_upper(t[0]);
    const bool valueless = b.type == "FR" || b.type == "MI" || b.type == "PL" || b.type == "BV";
    // A BV line may carry a value (ignored: a binary variable's bounds are [0, 1]).
    const bool bv_with_value = b.type == "BV" && t.size() == 4;
    if (valueless && (t.size() == 2 || t.size() == 3 || bv_with_value)) {
      b.col = t.size() == 2 ? t[1] : t[2];
      if (t.size() >= 3) b.set = t[1];
    } else if (valueless) {
      throw error("BOUNDS " + b.type + " line needs [set] and a column");
    } else if (t.size() == 3 || t.size() == 4) {
      b.col = t[t.size() - 2];
      b.value = t.back();
      if (t.size() == 4) b.set = t[1];
    } else {
      throw error("BOUNDS " + b.type + " line needs [set], a column and a value");
    }
    return b;
  }

  void parse_bound(const std::string& raw) {
    const BoundLine b = bound_fields(raw);
    if (!fixed_ && b.type.empty()) return;
    if (!bound_seen_) {
      bound_set_ = b.set;
      bound_seen_ = true;
    } else if (b.set != bound_set_) {
      return;  // another set: ignored
    }
    apply_bound(b.type, static_cast<std::size_t>(find_column(b.col)), b.value);
  }

  /// Sets the bounds of column j as the bound type says (an UP below 0 without a LO makes the
  /// lower bound -inf, as in the MPS convention).
  void apply_bound(const std::string& type, std::size_t j, const std::string& value) {
    const double inf = std::numeric_limits<double>::infinity();
    if (type == "UP" || type == "UI") {
      const double v = qps_number(value, line_);
      ub_[j] = v;
      if (v < 0.0 && !lb_set_[j]) lb_[j] = -inf;
    } else if (type == "LO" || type == "LI") {
      lb_[j] = qps_number(value, line_);
      lb_set_[j] = true;
    } else if (type == "FX") {
      lb_[j] = ub_[j] = qps_number(value, line_);
      lb_set_[j] = true;
    } else if (type == "FR" || type == "MI") {
      lb_[j] = -inf;
      if (type == "FR") ub_[j] = inf;
      lb_set_[j] = true;
    } else if (type == "PL") {
      ub_[j] = inf;
    } else if (type == "BV") {
      lb_[j] = 0.0;
      ub_[j] = 1.0;
      lb_set_[j] = true;
    } else {
      throw error("unknown bound type '" + type + "'");
    }
  }

  void parse_quad(const std::string& raw) {
    std::string c1, c2, value;
    if (fixed_) {
      const auto f = qps_fixed_fields(raw);
      c1 = f[1];
      c2 = f[2];
      value = f[3];
    } else {
      const auto t = qps_split(raw);
      if (t.size() != 3) throw error("quadratic objective line needs two columns and a value");
      c1 = t[0];
      c2 = t[1];
      value = t[2];
    }
    q_.push_back({find_column(c1), find_column(c2), qps_number(value, line_), line_});
  }

  QpsData build() {
    const Index n = static_cast<Index>(col_names_.size());
    const Index m = static_cast<Index>(row_names_.size());
    check_dense_size(n, m);
    QpsData out;
    out.name = data_.name;
    QpProblem<double>& qp = out.problem;
    qp.resize(n, m);
    for (Index j = 0; j < n; ++j) {
      const std::size_t s = static_cast<std::size_t>(j);
      qp.g(j) = cost_[s];
      qp.lb(j) = lb_[s];
      qp.ub(j) = ub_[s];
    }
    for (const Entry& e : a_) qp.A(e.i, e.j) = e.v;
    for (const Entry& e : q_) {
      if (quad_full_) {
        qp.H(e.i, e.j) = e.v;
      } else {
        qp.H(e.i, e.j) = e.v;
        qp.H(e.j, e.i) = e.v;
      }
    }
    if (quad_full_) check_symmetric(qp.H);
    const double inf = std::numeric_limits<double>::infinity();
    for (const Row& row : rows_) {
      if (row.type == 'N') continue;
      const double b = row.rhs;
      double lo = b, up = b;
      if (row.type == 'L') {
        lo = row.has_range ? qps_range_end(b, row.range, false) : -inf;
      } else if (row.type == 'G') {
        up = row.has_range ? qps_range_end(b, row.range, true) : inf;
      } else if (row.has_range) {
        if (row.range > 0) up = qps_range_end(b, row.range, true);
        if (row.range < 0) lo = qps_range_end(b, row.range, false);
      }
      qp.lbA(row.index) = lo;
      qp.ubA(row.index) = up;
    }
    qp.objective_constant = constant_;
    if (maximise_) {
      qp.H = -qp.H;
      qp.g = -qp.g;
      qp.objective_constant = -qp.objective_constant;
    }
    out.variable_names = col_names_;
    out.row_names = row_names_;
    return out;
  }

  const std::vector<std::string>& lines_;
  bool fixed_;
  QpsReadLimits limits_;
  std::size_t line_ = 0;
  Section section_ = Section::none;
  bool have_name_ = false;
  QpsData data_;
  std::vector<Row> rows_;
  std::unordered_map<std::string, std::size_t> row_ids_;
  std::vector<std::string> row_names_;
  std::string objective_name_;
  std::unordered_map<std::string, Index> col_ids_;
  std::vector<std::string> col_names_;
  std::vector<double> cost_, lb_, ub_;
  std::vector<bool> lb_set_;
  std::vector<Entry> a_, q_;
  double constant_ = 0.0;
  bool maximise_ = false;
  bool quad_seen_ = false, quad_full_ = false;
  std::string rhs_set_, range_set_, bound_set_;
  bool rhs_seen_ = false, range_seen_ = false, bound_seen_ = false;
};

inline std::string qps_format(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

/// A long double with enough digits to be read back exactly by strtold.
inline std::string qps_format_long(long double v) {
  char buf[80];
  std::snprintf(buf, sizeof(buf), "%.*Lg", std::numeric_limits<long double>::max_digits10, v);
  return buf;
}

inline long double qps_long_number(const std::string& s) {
  return std::strtold(s.c_str(), nullptr);
}

}  // namespace detail

inline QpsData read_qps(std::istream& in, const QpsReadLimits& limits) {
  std::vector<std::string> lines;
  std::string s;
  // At most limits::max_file_bytes: a stream that never ends (/dev/zero) stops there.
  std::istringstream text(detail::read_bounded(in, "QPS input"));
  while (std::getline(text, s)) {
    if (!s.empty() && s.back() == '\r') s.pop_back();
    lines.push_back(s);
  }
  try {
    return detail::QpsParser(lines, false, limits).parse();
  } catch (const QpsSizeError&) {
    throw;  // well-formed but too large: the fixed-column reading would say the same
  } catch (const QpsError& free_error) {
    // Names with blanks need the fixed-column format; report whichever reading got further.
    try {
      return detail::QpsParser(lines, true, limits).parse();
    } catch (const QpsError& fixed_error) {
      if (fixed_error.line() > free_error.line()) throw fixed_error;
      throw free_error;
    }
  }
}

inline QpsData read_qps_file(const std::string& path, const QpsReadLimits& limits) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open QPS file '" + path + "'");
  std::istringstream text(detail::read_bounded(in, "QPS file '" + path + "'"));
  return read_qps(text, limits);
}

namespace detail {

/// How write_qps() states one constraint row lo <= a'x <= up in QPS terms.
struct QpsRowForm {
  char type{'G'};        ///< 'E', 'G' or 'L'
  double rhs{0.0};       ///< its RHS entry
  long double range{0};  ///< its RANGES entry when ranged
  bool ranged{false};    ///< a G row [lo, lo + range]
};

/// The RANGES entry R of a G row [lo, up] that the reader turns back into up exactly: up - lo in
/// long double, printed with enough digits to come back; nudged by a unit in the last place
/// where the difference itself was rounded.
/// @throws std::runtime_error when no R within 16 nudges gives back up (row: for the message).
inline long double qps_exact_range(double lo, double up, Index row) {
  const double inf = std::numeric_limits<double>::infinity();
  long double r = static_cast<long double>(up) - static_cast<long double>(lo);
  for (int k = 0; k < 16; ++k) {
    r = qps_long_number(qps_format_long(r));  // what the reader will see
    const double back = qps_range_end(lo, r, true);
    if (back == up) return r;
    r = std::nextafter(r, back < up ? static_cast<long double>(inf) : 0.0L);
  }
  throw std::runtime_error("write_qps: row " + std::to_string(row + 1) +
                           " has bounds that a RANGES entry cannot give back exactly");
}

/// The QPS form of row i with bounds [lo, up]: E for lo = up, a ranged G row for two finite
/// bounds, G or L for one, and a free row as G with RHS -inf.
inline QpsRowForm qps_row_form(double lo, double up, Index i) {
  const double inf = std::numeric_limits<double>::infinity();
  if (lo == up) return {'E', lo, 0, false};
  if (lo > -inf && up < inf) return {'G', lo, qps_exact_range(lo, up, i), true};
  if (lo > -inf) return {'G', lo, 0, false};
  if (up < inf) return {'L', up, 0, false};
  return {'G', -inf, 0, false};
}

/// COLUMNS: each column's objective and constraint coefficients (a column with none gets an
/// explicit 0 objective entry, so that it is declared).
inline void write_qps_columns(std::ostream& out, const QpProblem<double>& qp) {
  for (Index j = 0; j < qp.num_variables(); ++j) {
    const std::string col = "C" + std::to_string(j + 1);
    bool any = false;
    if (qp.g(j) != 0.0) {
      out << "    " << col << "  OBJ  " << qps_format(qp.g(j)) << "\n";
      any = true;
    }
    for (Index i = 0; i < qp.num_constraints(); ++i) {
      if (qp.A(i, j) != 0.0) {
        out << "    " << col << "  R" << i + 1 << "  " << qps_format(qp.A(i, j)) << "\n";
        any = true;
      }
    }
    if (!any) out << "    " << col << "  OBJ  0\n";
  }
}

/// RHS (the objective constant as minus the OBJ entry) and RANGES.
inline void write_qps_rhs_and_ranges(std::ostream& out, const QpProblem<double>& qp,
                                     const std::vector<QpsRowForm>& rows) {
  out << "RHS\n";
  if (qp.objective_constant != 0.0) {
    out << "    RHS  OBJ  " << qps_format(-qp.objective_constant) << "\n";
  }
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double b = rows[i].rhs;
    if (b != 0.0 || std::isnan(b)) out << "    RHS  R" << i + 1 << "  " << qps_format(b) << "\n";
  }
  bool any_range = false;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].ranged) continue;
    if (!any_range) out << "RANGES\n";
    any_range = true;
    out << "    RNG  R" << i + 1 << "  " << qps_format_long(rows[i].range) << "\n";
  }
}

/// BOUNDS: only what differs from the default [0, +inf).
inline void write_qps_bounds(std::ostream& out, const QpProblem<double>& qp) {
  const double inf = std::numeric_limits<double>::infinity();
  out << "BOUNDS\n";
  for (Index j = 0; j < qp.num_variables(); ++j) {
    const std::string col = "C" + std::to_string(j + 1);
    const double lo = qp.lb(j), up = qp.ub(j);
    if (lo == up) {
      out << " FX BND  " << col << "  " << qps_format(lo) << "\n";
      continue;
    }
    if (lo == -inf && up == inf) {
      out << " FR BND  " << col << "\n";
      continue;
    }
    if (lo == -inf) {
      out << " MI BND  " << col << "\n";
    } else if (lo != 0.0 || up < 0.0 || std::isnan(lo)) {
      out << " LO BND  " << col << "  " << qps_format(lo) << "\n";
    }
    if (up != inf) out << " UP BND  " << col << "  " << qps_format(up) << "\n";
  }
}

/// QUADOBJ: the lower triangle of H (the reader mirrors it).
inline void write_qps_quadobj(std::ostream& out, const QpProblem<double>& qp) {
  bool any_quad = false;
  for (Index j = 0; j < qp.num_variables(); ++j) {
    for (Index i = j; i < qp.num_variables(); ++i) {
      if (qp.H(i, j) == 0.0) continue;
      if (!any_quad) out << "QUADOBJ\n";
      any_quad = true;
      out << "    C" << i + 1 << "  C" << j + 1 << "  " << qps_format(qp.H(i, j)) << "\n";
    }
  }
}

}  // namespace detail

inline void write_qps(std::ostream& out, const QpProblem<double>& qp, const std::string& name) {
  // Row forms first: a row whose range cannot be given back throws before anything is written.
  std::vector<detail::QpsRowForm> rows;
  for (Index i = 0; i < qp.num_constraints(); ++i)
    rows.push_back(detail::qps_row_form(qp.lbA(i), qp.ubA(i), i));
  std::string nm = name.empty() ? std::string("QP") : name;
  for (char& c : nm) {
    if (std::isspace(static_cast<unsigned char>(c))) c = '_';
  }
  out << "NAME          " << nm << "\n";
  out << "ROWS\n N  OBJ\n";
  for (std::size_t i = 0; i < rows.size(); ++i)
    out << " " << rows[i].type << "  R" << i + 1 << "\n";
  out << "COLUMNS\n";
  detail::write_qps_columns(out, qp);
  detail::write_qps_rhs_and_ranges(out, qp, rows);
  detail::write_qps_bounds(out, qp);
  detail::write_qps_quadobj(out, qp);
  out << "ENDATA\n";
}

}  // namespace pathmpc
