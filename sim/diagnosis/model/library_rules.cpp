#include "sim/diagnosis/model/library_rules.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "models/effects.h"
#include "sim/diagnosis/fmt.h"
#include "sim/io/sun_angles.h"

namespace quadsun::diagnosis {

std::string NeedsTemperature(const SensorConfig&, const RecordingFacts& f) {
  return f.has_temperature ? "" : "a temperature effect: the recording has no temp_C column";
}

// An orbit law needs time stamps spanning `periods` periods of the nominal stray light's period.
std::function<std::string(const SensorConfig&, const RecordingFacts&)> SpansOrbits(int periods) {
  return [periods](const SensorConfig& n, const RecordingFacts& f) -> std::string {
    double P = 0;
    GetSensorNumber(n, "effects.stray_light.period_s", &P);
    if (!(f.t_span < periods * P)) return "";
    return "an orbit law of period effects.stray_light.period_s = " + Fmt(P, 5) +
           " s: the recording spans " +
           (f.has_time ? Fmt(f.t_span, 4) + " s" : std::string("no time (no t column)")) +
           (periods == 1 ? std::string(", less than one period")
                         : ", less than " + std::to_string(periods) +
                               " periods (the period is fitted only then)");
  };
}

std::string NotWhenInvertedOnReading(const SensorConfig&, const RecordingFacts& f) {
  return f.inverted_given ? "the recording was inverted on reading (--invert)" : "";
}

// Stray light adds light: the pedestal p(t) >= -2 sigma at every recorded time.
std::string PedestalNonNegative(const FittedEffect& e) {
  size_t worst = 0;
  double pmin = 1e300;
  for (size_t k = 0; k < e.at.size(); ++k) {
    const double p = Pedestal_V(e.model.irradiance, e.at[k].t_s);
    if (p < pmin) pmin = p, worst = k;
  }
  if (pmin < -2 * e.sigma_V)
    return "needs a stray-light pedestal of " + Fmt(pmin, 3) +
           " V at t = " + Fmt(e.at[worst].t_s, 6) + " s (light adds, never subtracts)";
  return "";
}

// An angular response: the transmission relative to the axis within [kMinTransmission,
// kMaxTransmission] at every recorded direction. Vignetting can take most of the light: the wall of
// a pinhole of diameter d in a mask of thickness t leaves the overlap of two discs offset by
// t tan(theta), 39 % of the hole at t tan(theta) = d / 2 (a thin wall over a small pinhole at a wide
// angle, as on PSD sensors with a +-60 deg field). Off-axis gain over the axis comes only from a
// tilt (a tilted mask or cover), a few tens of per cent at most.
constexpr double kMinTransmission = 0.3, kMaxTransmission = 1.3;
std::string TransmissionNearOne(const FittedEffect& e) {
  double lowest = 1, highest = 1, lx = 0, ly = 0, hx = 0, hy = 0;
  for (const Eigen::Vector3d& s : e.directions) {
    const double T = e.model.irradiance.angular_response.Factor(s.x() / s.z(), s.y() / s.z());
    if (T < lowest) lowest = T, lx = AlphaX_deg(s), ly = AlphaY_deg(s);
    if (T > highest) highest = T, hx = AlphaX_deg(s), hy = AlphaY_deg(s);
  }
  const bool low = lowest < kMinTransmission;
  const bool high = highest > kMaxTransmission;
  if (!low && !high) return "";
  const double T = low ? lowest : highest, ax = low ? lx : hx, ay = low ? ly : hy;
  return "needs a transmission of " + Fmt(T, 3) + " at (" + Fmt(ax, 3) + ", " + Fmt(ay, 3) +
         ") deg (plausible " + Fmt(kMinTransmission, 3) + " to " + Fmt(kMaxTransmission, 3) +
         " of the axis' over the recorded field)";
}

// The polarity: the output as designed, or inverted on the reference (the row's parameter).
std::vector<Alternative> Polarities(const SensorConfig&, bool) {
  Alternative as_designed;
  as_designed.to_light = [](Channels&, const double*) {};
  Alternative inverted;
  inverted.on = true;
  inverted.to_light = [](Channels& y, const double* v) {
    for (double& c : y) c = v[0] - c;
  };
  inverted.light_differs = true;
  return {as_designed, inverted};
}

namespace {

using Mapping = std::array<int, 4>;  // m[recorded] = true channel

std::vector<Mapping> Permutations() {
  std::vector<Mapping> all;
  Mapping m{0, 1, 2, 3};
  do all.push_back(m);
  while (std::next_permutation(m.begin(), m.end()));
  return all;  // identity first
}

// Whether m keeps the ring A-B-C-D-A (a rotation or reflection of the square).
bool RingSymmetry(const Mapping& m) {
  const int d = (m[1] - m[0] + 4) % 4;
  if (d != 1 && d != 3) return false;
  for (int i = 0; i < 4; ++i)
    if ((m[(i + 1) % 4] - m[i] + 4) % 4 != d) return false;
  return true;
}

// The mappings a free direction cannot tell from m: sigma(m(i)) for the 8 symmetries sigma of the
// square (a rotated or mirrored sun path lights the elements as sigma relabels them). In truthless
// mode the 24 orders fall into 3 such classes: the identity's (which holds the diagonal swaps A-C,
// B-D and the double swap A-B with C-D), that of C-D (and A-B), and that of B-C (and D-A).
std::vector<Mapping> Equivalents(const Mapping& m) {
  std::vector<Mapping> out;
  for (const Mapping& sigma : Permutations())
    if (RingSymmetry(sigma)) out.push_back({sigma[m[0]], sigma[m[1]], sigma[m[2]], sigma[m[3]]});
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

// The harness: the 24 orders of the channels, identity (the switch off) first; truthless, one per
// class a free direction can tell apart.
std::vector<Alternative> HarnessOrders(const SensorConfig&, bool truthless) {
  const Mapping kIdentity{0, 1, 2, 3};
  std::vector<Alternative> out;
  for (const Mapping& m : Permutations()) {
    const bool identity = m == kIdentity;
    if (truthless && !identity) {
      const std::vector<Mapping> eq = Equivalents(m);
      if (eq.front() != m || std::binary_search(eq.begin(), eq.end(), kIdentity)) continue;
    }
    Alternative a;
    a.to_light = [m](Channels& y, const double*) {
      Channels t;
      for (int i = 0; i < 4; ++i) t[m[i]] = y[i];
      y = t;
    };
    if (!identity) {
      a.on = true;
      a.label = ChannelMappingText(m);
      a.text = {{kMappingKey, a.label}};
      a.setting = std::string(kMappingKey) + " = \"" + a.label + "\"";
      if (truthless) {
        a.setting += " or one of its equivalents under a rotation or reflection of the detector (";
        int n = 0;
        for (const Mapping& e : Equivalents(m))
          if (e != m) a.setting += (n++ ? ", " : "") + ChannelMappingText(e);
        a.setting += "): without attitude a rotated or mirrored sun path absorbs the difference";
      }
    }
    out.push_back(std::move(a));
  }
  return out;
}

// The alternative "the detector is of family f" (its configure set by the caller); the
// duo-lateral one stands for the tetra-lateral type too (the same outputs at half the level).
Alternative FamilyAlternative(DetectorFamily f) {
  Alternative a;
  a.on = true;
  a.label = DetectorFamilyName(f);
  a.text = {{"sensor.detector", DetectorFamilyName(f)}};
  a.setting = std::string("sensor.detector = \"") + DetectorFamilyName(f) + "\"";
  if (f == DetectorFamily::kPsdDuoLateral)
    a.setting +=
        " or \"psd_tetralateral\" (the same outputs at half the level: the signal scale G "
        "absorbs the difference)";
  a.to_light = [](Channels&, const double*) {};
  return a;
}

// The nominal family: the first alternative, the row's switch off.
Alternative NominalFamily() {
  Alternative a;
  a.to_light = [](Channels&, const double*) {};
  return a;
}

std::vector<Alternative> DetectorFamilies(const SensorConfig&, bool truthless) {
  std::vector<Alternative> out = {NominalFamily()};
  if (truthless) return out;
  // The tetra-lateral type's outputs are the duo-lateral's at half the level, which the fitted
  // signal scale G absorbs: one alternative for both, its setting saying so.
  for (DetectorFamily f : {DetectorFamily::kPsdPinCushion, DetectorFamily::kPsdDuoLateral}) {
    Alternative a = FamilyAlternative(f);
    a.configure = [](SensorConfig& c) { c.detector.psd.active_size_mm = 2 * c.layout.HalfSize(); };
    out.push_back(a);
  }
  return out;
}

std::vector<Alternative> FamiliesOfAPsd(const SensorConfig& nominal, bool truthless) {
  std::vector<Alternative> out = {NominalFamily()};
  if (truthless) return out;
  const DetectorFamily n = nominal.detector.family;
  const bool lateral = n == DetectorFamily::kPsdDuoLateral || n == DetectorFamily::kPsdTetraLateral;
  for (DetectorFamily f : {DetectorFamily::kQuadrant, DetectorFamily::kPsdPinCushion,
                           DetectorFamily::kPsdDuoLateral}) {
    // The lateral types are one alternative (as in DetectorFamilies); the nominal's own is none.
    if (f == n || (lateral && f == DetectorFamily::kPsdDuoLateral)) continue;
    Alternative a = FamilyAlternative(f);
    if (f == DetectorFamily::kQuadrant)  // the PSD's side is still in c.detector.psd
      a.configure = [](SensorConfig& c) {
        c.layout.element_size_mm = 0.5 * (c.detector.psd.active_size_mm - c.layout.gap_mm);
      };
    out.push_back(a);
  }
  return out;
}

std::string OnlyForAQuadrant(const SensorConfig& nominal, const RecordingFacts&) {
  return IsPsd(nominal.detector.family)
             ? std::string("the nominal detector is a ") +
                   DetectorFamilyName(nominal.detector.family) +
                   ": the other families are alternatives of a quadrant nominal only"
             : "";
}

std::string OnlyForAPsd(const SensorConfig& nominal, const RecordingFacts&) {
  return IsPsd(nominal.detector.family) ? ""
                                        : "a PSD's parameter: the nominal detector is a quadrant";
}

std::string NotOnAPsd(const SensorConfig& nominal, const Candidate& e) {
  if (!IsPsd(nominal.detector.family)) return "";
  const std::string family = DetectorFamilyName(nominal.detector.family);
  auto touches = [&](const std::string& prefix) {
    if (e.switch_key && std::string(e.switch_key).rfind(prefix, 0) == 0) return true;
    for (const CandidateParam& p : e.params)
      if (std::string(p.key).rfind(prefix, 0) == 0) return true;
    return false;
  };
  if (touches("sensor.gap_mm") || touches("sensor.element_size_mm"))
    return "the nominal detector is a " + family + ", which has no gaps between elements";
  if (touches("effects.mask_thickness.") || touches("effects.solar_disc."))
    return "the nominal detector is a " + family +
           ": its electrodes are modelled for a disc spot only (docs/psd.md)";
  return "";
}

}  // namespace quadsun::diagnosis
