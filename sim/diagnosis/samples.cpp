#include "sim/diagnosis/samples.h"

#include <algorithm>
#include <cmath>

#include "sim/diagnosis/internal.h"
#include "sim/diagnosis/path.h"
#include "sim/io/errors.h"

namespace quadsun::diagnosis {

std::string SkippedNote(const Recording& rec) {
  return rec.skipped.empty() ? std::string()
                             : " (" + std::to_string(rec.skipped.size()) +
                                   " rows skipped; first: " + rec.skipped.front() + ")";
}

double CheckRecording(const Recording& rec, double G0, double lsb) {
  double ymax = -1e300;
  size_t lit_samples = 0;
  for (const Channels& y : rec.signals) {
    const double m = *std::max_element(y.begin(), y.end());
    ymax = std::max(ymax, m);
    lit_samples += m > DarkLevel_V(G0);
  }
  if (lit_samples == 0)
    throw InputError(rec.path + ": recording is dark: no channel exceeds " +
                     Fmt(100 * kLitFraction) + " % of G (" + Fmt(DarkLevel_V(G0)) +
                     " V) in any row");
  size_t at_top = 0;
  for (const Channels& y : rec.signals) {
    const double m = *std::max_element(y.begin(), y.end());
    at_top += m > DarkLevel_V(G0) && m >= ymax - 0.002 * std::abs(ymax) - 2 * lsb;
  }
  if (at_top > 0.95 * lit_samples && lit_samples > 10)
    throw InputError(rec.path + ": recording is saturated throughout: " + std::to_string(at_top) +
                     " of " + std::to_string(lit_samples) +
                     " lit rows have a channel at the plateau " + Fmt(ymax, 4) + " V");
  return ymax;
}

double ProvisionalSigma(const Scenario& nominal, const DiagnosisOptions& opt) {
  const SensorConfig& nom = nominal.sensor;
  if (opt.noise_sigma_V > 0) return opt.noise_sigma_V;
  if (!opt.truthless) return 2e-3;
  if (!nom.electronics.noise.enabled || !(nom.electronics.noise.sigma_V > 0))
    throw InputError(
        "truthless mode needs the noise level: give --noise or switch on "
        "effects.noise in " +
        nominal.source);
  return nom.electronics.noise.sigma_V;
}

void SelectSamples(const Recording& rec, const DiagnosisOptions& opt, double lit_V, Data& d,
                   const LightOf& light) {
  const auto T = rec.aux.find("temp_C");
  d.has_temperature = T != rec.aux.end();
  if (!rec.t_s.empty())
    d.t_span = *std::max_element(rec.t_s.begin(), rec.t_s.end()) -
               *std::min_element(rec.t_s.begin(), rec.t_s.end());
  for (size_t k = 0; k < rec.sun.size(); ++k) {
    const Channels& y = rec.signals[k];
    if (opt.truthless) {
      int lit = 0;
      for (double v : light ? light(y) : y) lit += v > lit_V;
      const bool fine = lit >= (opt.fit_intensity ? 4 : 3);
      // A sample whose own channels do not determine its direction is placed on the direction path
      // in time (needs time stamps, and light).
      if (!fine && (rec.t_s.empty() || lit == 0)) {
        if (lit > 0) d.untested.push_back(y);
        continue;
      }
      d.coarse.push_back(!fine);
    }
    d.y.push_back(y);
    d.sun.push_back(opt.truthless ? SunFromTan(0, 0) : rec.sun[k]);
    if (!rec.t_s.empty()) d.t.push_back(rec.t_s[k]);
    d.at.push_back({rec.t_s.empty() ? 0.0 : rec.t_s[k],
                    d.has_temperature ? T->second[k] : kDefaultTemperature_C});
    for (int i = 0; i < 4; ++i) d.use.push_back(1);
  }
  if (opt.truthless) BuildPasses(d);
  d.M = std::count(d.use.begin(), d.use.end(), 1);
}

Data Subsample(const Data& d, size_t n) {
  Data s = d;
  s.ClearSamples();
  std::vector<size_t> fine;
  for (size_t k = 0; k < d.y.size(); ++k)
    if (d.coarse.empty() || !d.coarse[k]) fine.push_back(k);
  const size_t step = std::max<size_t>(1, fine.size() / n);
  for (size_t j = 0; j < fine.size(); j += step) {
    const size_t k = fine[j];
    s.sun.push_back(d.sun[k]);
    s.y.push_back(d.y[k]);
    if (!d.t.empty()) s.t.push_back(d.t[k]);
    s.at.push_back(d.at[k]);
    for (int i = 0; i < 4; ++i) s.use.push_back(d.use[4 * k + i]);
  }
  s.M = std::count(s.use.begin(), s.use.end(), 1);
  return s;
}

}  // namespace quadsun::diagnosis
