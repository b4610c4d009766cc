#include "sim/io/row_filter.h"

#include <muParser.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>

#include "sim/io/errors.h"
#include "sim/io/sun_angles.h"

namespace quadsun {
namespace {

// The named columns of a recording, one value per sample, in the order SelectRows documents.
struct Columns {
  std::vector<std::string> names;
  std::vector<std::vector<double>> values;
  void Add(const std::string& name, std::vector<double> v) {
    names.push_back(name);
    values.push_back(std::move(v));
  }
  const std::vector<double>* Find(const std::string& name) const {
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return &values[i];
    return nullptr;
  }
  std::string List() const {
    std::string s;
    for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
    return s;
  }
};

// Significant digits of the shortest decimal that reads back as v (the digits a file wrote it with;
// 17 for a computed double).
int SignificantDigits(double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
  int digits = 0;
  for (const char* c = buf; c < res.ptr && *c != 'e'; ++c) digits += *c >= '0' && *c <= '9';
  return std::max(digits, 1);
}

}  // namespace

double SunAngleResolution_deg(const std::vector<Eigen::Vector3d>& sun) {
  int p = 1;
  const size_t stride = std::max<size_t>(1, sun.size() / 2000);
  for (size_t k = 0; k < sun.size(); k += stride)
    for (int i = 0; i < 3; ++i)
      if (sun[k][i] != 0) p = std::max(p, SignificantDigits(sun[k][i]));
  const double step = std::pow(10.0, -p) * 180 / std::numbers::pi;  // 1 unit of the last digit
  return std::pow(10.0, std::ceil(std::log10(step)));
}

namespace {

// v to the nearest multiple of step, unless step is below v's own precision (17-digit data).
double RoundTo(double v, double step) {
  return step > 1e-15 * std::abs(v) ? std::round(v / step) * step : v;
}

Columns ColumnsOf(const Recording& rec) {
  const size_t n = rec.sun.size();
  Columns c;
  if (!rec.signals.empty()) {
    static const char* kNames[4] = {"A", "B", "C", "D"};
    for (int i = 0; i < 4; ++i) {
      std::vector<double> v(n);
      for (size_t k = 0; k < n; ++k) v[k] = rec.signals[k][i];
      c.Add(kNames[i], std::move(v));
    }
  }
  if (!rec.t_s.empty()) c.Add("t", rec.t_s);
  if (rec.has_sun) {
    std::vector<double> sx(n), sy(n), sz(n), ax(n), ay(n), th(n);
    const double step = SunAngleResolution_deg(rec.sun);
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d& s = rec.sun[k];
      sx[k] = s.x(), sy[k] = s.y(), sz[k] = s.z();
      ax[k] = RoundTo(AlphaX_deg(s), step);  // the files' own definitions (sun_angles.h), at the
      ay[k] = RoundTo(AlphaY_deg(s), step);  // resolution the sun vectors carry
      th[k] = RoundTo(OffAxis_deg(s), step);
    }
    c.Add("sun_x", std::move(sx));
    c.Add("sun_y", std::move(sy));
    c.Add("sun_z", std::move(sz));
    c.Add("alpha_x_deg", std::move(ax));
    c.Add("alpha_y_deg", std::move(ay));
    c.Add("theta_deg", std::move(th));
  }
  std::vector<double> row(n), line(n);
  for (size_t k = 0; k < n; ++k) {
    row[k] = static_cast<double>(k);
    line[k] = k < rec.line.size() ? rec.line[k] : static_cast<double>(k);
  }
  c.Add("row", std::move(row));
  c.Add("line", std::move(line));
  for (const auto& [name, v] : rec.aux)
    if (!c.Find(name) && v.size() == n) c.Add(name, v);
  return c;
}

// keep[k] &= EXPR(sample k) != 0.
void ApplyWhere(const std::string& expr, const Columns& cols, std::vector<bool>& keep) {
  std::vector<double> vars(cols.names.size());
  mu::Parser p;
  try {
    for (size_t i = 0; i < cols.names.size(); ++i) p.DefineVar(cols.names[i], &vars[i]);
    p.SetExpr(expr);
    for (size_t k = 0; k < keep.size(); ++k) {
      if (!keep[k]) continue;
      for (size_t i = 0; i < vars.size(); ++i) vars[i] = cols.values[i][k];
      keep[k] = p.Eval() != 0;
    }
  } catch (const mu::Parser::exception_type& e) {
    std::string m = "--where '" + expr + "': " + e.GetMsg();
    if (e.GetCode() == mu::ecUNASSIGNABLE_TOKEN || e.GetCode() == mu::ecUNEXPECTED_VAR)
      m += " (not a column; the columns are " + cols.List() + ")";
    throw InputError(m);
  }
}

// keep[k] &= rank of column value k among the distinct values has the parity `odd`.
void ApplySplit(const std::string& spec, SplitRole role, const Columns& cols,
                std::vector<bool>& keep) {
  const size_t colon = spec.find(':');
  const std::string half = spec.substr(0, colon);
  if (colon == std::string::npos || (half != "even" && half != "odd" && half != "even-odd"))
    throw InputError("--split '" + spec + "': expected even:COLUMN, odd:COLUMN or even-odd:COLUMN");
  const std::string name = spec.substr(colon + 1);
  const std::vector<double>* v = cols.Find(name);
  if (!v)
    throw InputError("--split '" + spec + "': no column '" + name + "' (the columns are " +
                     cols.List() + ")");
  const bool odd = half == "odd" || (half == "even-odd" && role == SplitRole::kTest);
  std::vector<double> sorted;  // the lines among the samples --where kept
  for (size_t k = 0; k < keep.size(); ++k)
    if (keep[k]) sorted.push_back((*v)[k]);
  if (sorted.empty()) return;
  std::sort(sorted.begin(), sorted.end());
  const double tol =
      std::max(1e-9, 1e-6 * std::max(std::abs(sorted.front()), std::abs(sorted.back())));
  std::vector<double> lines;
  for (double x : sorted)
    if (lines.empty() || x - lines.back() > tol) lines.push_back(x);
  if (lines.size() < 2)
    throw InputError("--split '" + spec + "': column '" + name +
                     "' has a single line (one distinct value); nothing to hold out");
  for (size_t k = 0; k < keep.size(); ++k) {
    // The line a value belongs to: the last line start at or below it (within tol).
    if (!keep[k]) continue;
    const size_t rank =
        std::upper_bound(lines.begin(), lines.end(), (*v)[k] + tol) - lines.begin() - 1;
    keep[k] = (rank % 2 == 1) == odd;
  }
}

// Shortens every column of `rec` (n samples) to its first m, which the caller has filled.
void KeepFirst(Recording& rec, size_t n, size_t m) {
  if (!rec.signals.empty()) rec.signals.resize(m);
  rec.sun.resize(m);
  if (!rec.t_s.empty()) rec.t_s.resize(m);
  if (rec.line.size() == n) rec.line.resize(m);
  for (auto& [name, v] : rec.aux)
    if (v.size() == n) v.resize(m);
}

// Runs of consecutive samples on one direction (every sun component within 1e-9 of the run's
// first) become one sample: signals, t and the other columns averaged, the first sample's line.
void AverageRepeats(Recording& rec) {
  if (!rec.has_sun)
    throw InputError(rec.path +
                     ": --average-repeats needs the sun vectors (repeats are samples "
                     "on one direction)");
  const size_t n = rec.sun.size();
  size_t m = 0;
  for (size_t k = 0; k < n;) {
    size_t e = k + 1;
    while (e < n && (rec.sun[e] - rec.sun[k]).cwiseAbs().maxCoeff() <= 1e-9) ++e;
    const double w = 1.0 / static_cast<double>(e - k);
    auto mean = [&](const std::vector<double>& v) {
      double a = 0;
      for (size_t j = k; j < e; ++j) a += v[j];
      return a * w;
    };
    if (!rec.signals.empty()) {
      Channels c{0, 0, 0, 0};
      for (size_t j = k; j < e; ++j)
        for (int i = 0; i < 4; ++i) c[i] += rec.signals[j][i];
      for (double& v : c) v *= w;
      rec.signals[m] = c;
    }
    if (!rec.t_s.empty()) rec.t_s[m] = mean(rec.t_s);
    for (auto& [name, v] : rec.aux)
      if (v.size() == n) v[m] = mean(v);
    rec.sun[m] = rec.sun[k];
    if (rec.line.size() == n) rec.line[m] = rec.line[k];
    ++m;
    k = e;
  }
  KeepFirst(rec, n, m);
}

}  // namespace

std::string RowSelection::Describe() const {
  std::string d;
  if (!where.empty()) d += "--where '" + where + "'";
  if (!split.empty()) d += std::string(d.empty() ? "" : " ") + "--split " + split;
  if (average_repeats) d += std::string(d.empty() ? "" : " ") + "--average-repeats";
  return d;
}

void SelectRows(Recording& rec, const RowSelection& sel, SplitRole role) {
  if (sel.where.empty() && sel.split.empty()) {
    if (sel.average_repeats) AverageRepeats(rec);
    return;
  }
  const size_t n = rec.sun.size();
  const Columns cols = ColumnsOf(rec);
  std::vector<bool> keep(n, true);
  if (!sel.where.empty()) ApplyWhere(sel.where, cols, keep);
  if (!sel.split.empty()) ApplySplit(sel.split, role, cols, keep);
  size_t m = 0;
  for (size_t k = 0; k < n; ++k) {
    if (!keep[k]) continue;
    if (!rec.signals.empty()) rec.signals[m] = rec.signals[k];
    rec.sun[m] = rec.sun[k];
    if (!rec.t_s.empty()) rec.t_s[m] = rec.t_s[k];
    if (k < rec.line.size()) rec.line[m] = rec.line[k];
    for (auto& [name, v] : rec.aux)
      if (v.size() == n) v[m] = v[k];
    ++m;
  }
  if (m == 0)
    throw InputError(rec.path + ": the row selection" +
                     (sel.where.empty() ? "" : " --where '" + sel.where + "'") +
                     (sel.split.empty() ? "" : " --split '" + sel.split + "'") +
                     " keeps none of the " + std::to_string(n) + " samples");
  KeepFirst(rec, n, m);
  if (sel.average_repeats) AverageRepeats(rec);
}

}  // namespace quadsun
