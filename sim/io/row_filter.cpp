#include "sim/io/row_filter.h"

#include <muParser.h>

#include <algorithm>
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
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d& s = rec.sun[k];
      sx[k] = s.x(), sy[k] = s.y(), sz[k] = s.z();
      ax[k] = AlphaX_deg(s);  // the files' own definitions (sun_angles.h)
      ay[k] = AlphaY_deg(s);
      th[k] = OffAxis_deg(s);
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

}  // namespace

void SelectRows(Recording& rec, const RowSelection& sel, SplitRole role) {
  if (sel.Empty()) return;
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
  if (!rec.signals.empty()) rec.signals.resize(m);
  rec.sun.resize(m);
  if (!rec.t_s.empty()) rec.t_s.resize(m);
  if (rec.line.size() == n) rec.line.resize(m);
  for (auto& [name, v] : rec.aux)
    if (v.size() == n) v.resize(m);
}

}  // namespace quadsun
