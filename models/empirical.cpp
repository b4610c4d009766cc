#include "models/empirical.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

namespace quadsun {

namespace {
// The shortest text that reads back to v (sim/io/format.h's FormatShortest; models sit below sim).
std::string Shortest(double v) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

enum class Variable { kNone, kLevel, kDirection, kTime, kTemperature, kRate, kOtherChannel, kBad };

Variable VariableOf(const std::string& v) {
  if (v.empty()) return Variable::kNone;
  if (v == "level") return Variable::kLevel;
  if (v == "direction") return Variable::kDirection;
  if (v == "time") return Variable::kTime;
  if (v == "temperature") return Variable::kTemperature;
  if (v == "rate") return Variable::kRate;
  if (v == "other_channel") return Variable::kOtherChannel;
  return Variable::kBad;
}

int ChannelOf(char c) { return c >= 'A' && c <= 'D' ? c - 'A' : -1; }

// Functions and coefficients per axis of a term whose keys are valid.
int Functions(const EmpiricalTerm& t) { return t.common ? 1 : int(t.channels.size()); }
int Nb(const EmpiricalTerm& t) {
  const int per = int(t.values.size()) / std::max(Functions(t), 1);
  return VariableOf(t.variable) == Variable::kDirection ? int(std::lround(std::sqrt(double(per))))
                                                        : per;
}

std::string ValidateTerm(const EmpiricalTerm& t, const char* suffix) {
  const std::string key = std::string("effects.empirical.");
  std::ostringstream m;
  auto name = [&](const char* k) { return key + k + suffix; };
  for (double v : t.range)
    if (!std::isfinite(v)) return name("range") + " must be finite";
  for (double v : t.values)
    if (!std::isfinite(v)) return name("values") + " must be finite";
  const Variable var = VariableOf(t.variable);
  if (var == Variable::kNone) return "";
  if (var == Variable::kBad)
    return name("variable") +
           " must be one of level, direction, time, temperature, rate, other_channel (got \"" +
           t.variable + "\")";
  if (t.form != "additive" && t.form != "multiplicative")
    return name("form") + " must be \"additive\" or \"multiplicative\" (got \"" + t.form + "\")";
  if (t.channels.empty() || t.channels.size() > 4)
    return name("channels") + " must list one to four channels, e.g. \"C\" or \"ABCD\" (got \"" +
           t.channels + "\")";
  for (size_t a = 0; a < t.channels.size(); ++a)
    if (ChannelOf(t.channels[a]) < 0 || t.channels.find(t.channels[a]) != a)
      return name("channels") + " must be distinct letters A-D (got \"" + t.channels + "\")";
  if (var == Variable::kOtherChannel && (t.source.size() != 1 || ChannelOf(t.source[0]) < 0 ||
                                         t.channels.find(t.source[0]) != std::string::npos))
    return name("source") + " must be one channel A-D not among channels (got \"" + t.source +
           "\")";
  if (var != Variable::kOtherChannel && !t.source.empty())
    return name("source") + " is for variable = \"other_channel\" only (got \"" + t.source + "\")";
  const size_t nr = var == Variable::kDirection ? 4 : 2;
  if (t.range.size() != nr)
    return name("range") + " must have " + std::to_string(nr) + " values (lo, hi" +
           (nr == 4 ? ", lo2, hi2" : "") + "), got " + std::to_string(t.range.size());
  if (!(t.range[1] >= t.range[0]) || (nr == 4 && !(t.range[3] >= t.range[2])))
    return name("range") + " must have hi >= lo";
  const int F = Functions(t), per = int(t.values.size()) / F, nb = Nb(t);
  const int want = var == Variable::kDirection ? nb * nb : nb;
  if (int(t.values.size()) != F * per || per != want || nb < 4)
    return name("values") + " must hold " + std::to_string(F) + " function(s) of nb" +
           (var == Variable::kDirection ? "^2" : "") + " coefficients each, nb >= 4 (got " +
           std::to_string(t.values.size()) + " values)";
  return "";
}

double X(const EmpiricalTerm& t, Variable var, const SampleInputs& in, const Channels& V, int i) {
  switch (var) {
    case Variable::kLevel:
      return V[i];
    case Variable::kDirection:
      return in.tan_x;
    case Variable::kTime:
      return in.at.t_s;
    case Variable::kTemperature:
      return in.at.T_C;
    case Variable::kRate:
      return in.at.rate_V_s[i];
    case Variable::kOtherChannel:
      return V[ChannelOf(t.source[0])];
    default:
      return 0;
  }
}

}  // namespace

std::vector<Channels> SignalRatesAlong(const std::vector<Channels>& V,
                                       const std::vector<double>& t) {
  const size_t n = V.size();
  std::vector<Channels> rate(n, Channels{0, 0, 0, 0});
  if (t.size() != n || n < 3) return rate;
  for (size_t k = 0; k < n; ++k) {
    const size_t a = k == 0 ? 0 : k - 1, b = k + 1 == n ? k : k + 1;
    const double dt = t[b] - t[a];
    for (int i = 0; i < 4; ++i) rate[k][i] = dt > 0 ? (V[b][i] - V[a][i]) / dt : 0.0;
  }
  return rate;
}

int CubicBsplineBasis(double x, double lo, double hi, int nb, double* b) {
  const int nseg = nb - 3;
  double s = hi > lo ? (x - lo) / (hi - lo) * nseg : 0.0;
  s = std::clamp(s, 0.0, double(nseg));
  const int j = std::min(int(s), nseg - 1);
  const double t = s - j, u = 1 - t;
  b[0] = u * u * u / 6;
  b[1] = (3 * t * t * t - 6 * t * t + 4) / 6;
  b[2] = (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6;
  b[3] = t * t * t / 6;
  return j;
}

std::string ValidateEmpirical(const EmpiricalParams& p) {
  if (!p.enabled) return "";
  if (!(std::isfinite(p.scale) && p.scale > -1))
    return "effects.empirical.scale must be finite and > -1 (got " + Shortest(p.scale) + ")";
  std::string m = ValidateTerm(p.first, "");
  if (m.empty()) m = ValidateTerm(p.second, "_2");
  if (m.empty() && p.first.variable.empty())
    m = "effects.empirical.variable must name the first signature's variable (the second's, "
        "variable_2, may be empty)";
  return m;
}

bool EmpiricalUsesRate(const EmpiricalParams& p) {
  return p.enabled && (p.first.variable == "rate" || p.second.variable == "rate");
}

double EmpiricalTermFunction(const EmpiricalTerm& t, int f, double x, double x2) {
  const int nb = Nb(t), P = VariableOf(t.variable) == Variable::kDirection ? nb * nb : nb;
  const double* c = t.values.data() + size_t(std::clamp(f, 0, Functions(t) - 1)) * P;
  double bu[4], bv[4];
  const int ju = CubicBsplineBasis(x, t.range[0], t.range[1], nb, bu);
  if (P == nb) {
    double v = 0;
    for (int a = 0; a < 4; ++a) v += bu[a] * c[ju + a];
    return v;
  }
  const int jv = CubicBsplineBasis(x2, t.range[2], t.range[3], nb, bv);
  double v = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) v += bu[a] * bv[b] * c[(ju + a) * nb + jv + b];
  return v;
}

void ApplyEmpirical(const EmpiricalParams& p, const SampleInputs& in, Channels& V,
                    double reference_V) {
  if (!p.enabled) return;
  const Channels before = V;
  for (int i = 0; i < 4; ++i) V[i] += p.scale * (before[i] - reference_V);
  for (const EmpiricalTerm* t : {&p.first, &p.second}) {
    const Variable var = VariableOf(t->variable);
    if (var == Variable::kNone || var == Variable::kBad) continue;
    const bool mult = t->form == "multiplicative";
    for (size_t a = 0; a < t->channels.size(); ++a) {
      const int i = ChannelOf(t->channels[a]);
      if (i < 0) continue;
      const double f =
          EmpiricalTermFunction(*t, t->common ? 0 : int(a), X(*t, var, in, before, i), in.tan_y);
      V[i] += mult ? (before[i] - reference_V) * f : f;
    }
  }
}

}  // namespace quadsun
