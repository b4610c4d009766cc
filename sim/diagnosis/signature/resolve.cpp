#include "sim/diagnosis/signature/resolve.h"

#include <cmath>

namespace quadsun::diagnosis {
namespace {

// Per sample, chi^2 of the expected values V against y over its used entries.
std::vector<double> SampleChi2(const Data& d, const std::vector<Channels>& V) {
  std::vector<double> c(d.y.size(), 0.0);
  for (size_t k = 0; k < d.y.size(); ++k)
    for (int i = 0; i < 4; ++i)
      if (d.use[4 * k + i]) c[k] += std::pow((d.y[k][i] - V[k][i]) / d.sigma, 2);
  return c;
}

}  // namespace

std::vector<Channels> LightResponse(const Data& d, const SensorConfig& model, const Nuisance& q) {
  constexpr double kStep = 1e-4;
  SensorConfig brighter = model;
  brighter.irradiance.G_V *= 1 + kStep;
  const std::vector<Channels> m = ExpectedValuesAt(d, model, q),
                              b = ExpectedValuesAt(d, brighter, q);
  std::vector<Channels> light(m.size());
  for (size_t k = 0; k < m.size(); ++k)
    for (int i = 0; i < 4; ++i) light[k][i] = (b[k][i] - m[k][i]) / kStep;
  return light;
}

Resolve MakeResolve(const Data& d, const SensorConfig& model, const SignatureData& like) {
  return [&d, model, like](const std::vector<Signature>& sigs, int without,
                           const SignatureData& from) -> std::optional<SignatureData> {
    SensorConfig with = model;
    if (!sigs.empty()) {
      with = WithSignatures(model, sigs);
      if (EmpiricalUsesRate(with.electronics.empirical)) return std::nullopt;
    }
    Nuisance start(from.tan.size());
    for (size_t k = 0; k < start.size(); ++k) start[k] = {from.tan[k][0], from.tan[k][1], 1.0};
    Nuisance q;
    if (without < 0) {
      q = SolveNuisance(d, with, start);
    } else {
      Data w = d;
      for (size_t k = 0; k < w.y.size(); ++k) w.use[4 * k + without] = 0;
      Nuisance dark(d.y.size()), boresight(d.y.size(), Eigen::Vector3d(0, 0, 1));
      for (size_t k = 0; k < d.y.size(); ++k) {
        Channels y = d.y[k];
        y[without] = 0;
        dark[k] = StartDirection(y, model);
      }
      std::vector<double> best;
      for (const Nuisance* s : {&start, &dark, &boresight}) {
        const Nuisance solved = SolveNuisance(w, with, *s);
        const std::vector<double> c = SampleChi2(w, ExpectedValuesAt(w, with, solved));
        if (best.empty()) {
          q = solved, best = c;
          continue;
        }
        for (size_t k = 0; k < c.size(); ++k)
          if (c[k] < best[k]) best[k] = c[k], q[k] = solved[k];
      }
    }
    SignatureData out = like;
    out.model = ExpectedValuesAt(d, model, q);
    out.tan.resize(q.size());
    for (size_t k = 0; k < q.size(); ++k) out.tan[k] = {q[k][0], q[k][1]};
    out.direction_jacobian = DirectionJacobians(d, with, q);
    out.light = LightResponse(d, model, q);
    return out;
  };
}

}  // namespace quadsun::diagnosis
