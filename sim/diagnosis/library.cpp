#include "sim/diagnosis/library.h"

#include <algorithm>
#include <stdexcept>

#include "models/effects.h"

namespace quadsun::diagnosis {
namespace {

constexpr double kNominal = NAN;  // start_when_off: the nominal model's own value
using P = PlantStep;

double Get(const SensorConfig& c, const std::string& key) {
  double v = 0;
  if (!GetSensorNumber(c, key, &v)) throw std::logic_error("diagnosis library: no key " + key);
  return v;
}
void Set(SensorConfig& c, const std::string& key, double v) {
  if (!SetSensorNumber(c, key, v)) throw std::logic_error("diagnosis library: no key " + key);
}

// Mean of the parameters and the dependent element (the normalisation of a mean-1 array).
double ArrayMean(const Candidate& e, const SensorConfig& c) {
  double sum = Get(c, e.dependent_key);
  for (const CandidateParam& p : e.params) sum += Get(c, p.key);
  return sum / double(e.params.size() + 1);
}

// The rows, in the order they are tried.
const std::vector<Candidate> kRows = {
    {"inverted_output",
     "the front end inverts: each channel is recorded as reference_V - V (an inverting "
     "transimpedance stage on a reference voltage)",
     "effects.inverted_output.enabled",
     nullptr,
     false,
     {{"effects.inverted_output.reference_V",
       0.005,
       0.01,
       100,
       kNominal,
       {Plausible::kTimesFullScale, 0.05, 1.0}}},
     nullptr,
     true,
     {{"effects.inverted_output.reference_V", P::kSet, 2.5}},
     {},
     nullptr,
     false,
     false,
     true},
    {"channel_swap",
     "two or more channels are swapped in the harness: a recorded channel carries another "
     "element's signal (a permutation of A-D, tried as discrete alternatives)",
     "effects.channel_swap.enabled",
     nullptr,
     false,
     {},
     nullptr,
     false,
     {},
     {},
     nullptr,
     false,
     false,
     true,
     RowCheck::kNone,
     {{"effects.channel_swap.mapping", "A=A,B=D,C=C,D=B"}}},
    {"detector_offset",
     "the detector is displaced from the pinhole axis (assembly tolerance)",
     "effects.detector_offset.enabled",
     nullptr,
     true,
     {{"effects.detector_offset.dx_mm", 0.01, -2, 2, 0, {Plausible::kAbsolute, -0.3, 0.3}},
      {"effects.detector_offset.dy_mm", 0.01, -2, 2, 0, {Plausible::kAbsolute, -0.3, 0.3}}},
     nullptr,
     false,
     {{"effects.detector_offset.dx_mm", P::kSet, 0.03},
      {"effects.detector_offset.dy_mm", P::kSet, -0.02}}},
    {"detector_rotation",
     "the detector is clocked about the boresight relative to the sensor axes",
     "effects.detector_rotation.enabled",
     nullptr,
     true,
     {{"effects.detector_rotation.psi_deg", 0.5, -45, 45, 0, {Plausible::kAbsolute, -5, 5}}},
     nullptr,
     false,
     {{"effects.detector_rotation.psi_deg", P::kSet, 2.0}}},
    {"height",
     "the pinhole sits at another height above the detector than designed",
     nullptr,
     nullptr,
     true,
     {{"sensor.height_mm", 0.05, 0.05, 50, kNominal, {Plausible::kTimesNominal, 0.85, 1.15}}},
     nullptr,
     false,
     {{"sensor.height_mm", P::kTimes, 1.04}}},
    {"gap_width",
     "the gap between the elements is wider or narrower than designed",
     nullptr,
     nullptr,
     false,
     {{"sensor.gap_mm", 0.005, 0, 1, kNominal, {Plausible::kTimesNominal, 0.5, 2.0}}},
     nullptr,
     false,
     {{"sensor.gap_mm", P::kPlus, 0.03}}},
    {"pinhole_diameter",
     "the pinhole is larger or smaller than designed",
     nullptr,
     nullptr,
     false,
     {{"sensor.pinhole_diameter_mm",
       0.01,
       0.01,
       20,
       kNominal,
       {Plausible::kTimesNominal, 0.85, 1.15}}},
     nullptr,
     false,
     {{"sensor.pinhole_diameter_mm", P::kTimes, 1.06}}},
    {"refraction",
     "a window (index n fixed at the nominal value) bends the rays onto the detector",
     "effects.refraction.enabled",
     nullptr,
     true,
     {{"effects.refraction.window_thickness_mm",
       0.05,
       0,
       50,
       0,
       {Plausible::kTimesHeight, 0, 0.5},
       "sensor.height_mm"}},
     nullptr,
     false,
     {{"effects.refraction.window_thickness_mm", P::kSet, 0.8},
      {"effects.refraction.index", P::kSet, 1.5}}},
    {"refraction_index",
     "the window's refractive index differs from the nominal one (fitted with its thickness; a "
     "wide field separates them)",
     "effects.refraction.enabled",
     nullptr,
     true,
     {{"effects.refraction.index", 0.02, 1.0, 3.0, kNominal, {Plausible::kAbsolute, 1.3, 2.0}}},
     nullptr,
     false,
     {{"effects.refraction.window_thickness_mm", P::kSet, 0.8},
      {"effects.refraction.index", P::kSet, 1.8}},
     {},
     "refraction"},
    {"mask_thickness",
     "the mask has a thickness: the hole is a short cylinder and vignettes off axis",
     "effects.mask_thickness.enabled",
     nullptr,
     false,
     {{"effects.mask_thickness.thickness_mm", 0.01, 0, 5, 0, {Plausible::kAbsolute, 0, 0.5}}},
     nullptr,
     false,
     {{"effects.mask_thickness.thickness_mm", P::kSet, 0.08}}},
    {"solar_disc",
     "the sun is a disc (limb darkening fixed), not a point: the spot edge is blurred",
     "effects.solar_disc.enabled",
     nullptr,
     false,
     {{"effects.solar_disc.angular_radius_deg",
       0.05,
       0.01,
       5,
       kNominal,
       {Plausible::kTimesSunRadius, 0.85, 1.15}}},
     nullptr,
     false,
     {{"effects.solar_disc.angular_radius_deg", P::kSet, 0.2666}}},
    {"angular_response",
     "the optical signal varies smoothly over the field, T = 1 + c10 tan(alpha_x) + c01 "
     "tan(alpha_y) (vignetting by the pinhole wall, a cover's transmission, a tilted mask)",
     "effects.angular_response.enabled",
     nullptr,
     false,
     {{"effects.angular_response.coefficients[0]",
       0.01,
       -10,
       10,
       0,
       {Plausible::kAbsolute, -10, 10}},
      {"effects.angular_response.coefficients[1]",
       0.01,
       -10,
       10,
       0,
       {Plausible::kAbsolute, -10, 10}}},
     nullptr,
     false,
     {{"effects.angular_response.coefficients[0]", P::kSet, 0.8},
      {"effects.angular_response.coefficients[1]", P::kSet, -0.5}},
     {},
     nullptr,
     false,
     false,
     false,
     RowCheck::kTransmission30},
    {"angular_response2",
     "the angular response has a curvature over the field: second-order terms c20 tan^2(alpha_x) + "
     "c11 tan(alpha_x) tan(alpha_y) + c02 tan^2(alpha_y)",
     "effects.angular_response.enabled",
     nullptr,
     false,
     {{"effects.angular_response.coefficients[2]",
       0.05,
       -50,
       50,
       0,
       {Plausible::kAbsolute, -50, 50}},
      {"effects.angular_response.coefficients[3]",
       0.05,
       -50,
       50,
       0,
       {Plausible::kAbsolute, -50, 50}},
      {"effects.angular_response.coefficients[4]",
       0.05,
       -50,
       50,
       0,
       {Plausible::kAbsolute, -50, 50}}},
     nullptr,
     false,
     {{"effects.angular_response.coefficients[0]", P::kSet, 0.8},
      {"effects.angular_response.coefficients[1]", P::kSet, -0.5},
      {"effects.angular_response.coefficients[2]", P::kSet, -4.0},
      {"effects.angular_response.coefficients[4]", P::kSet, 3.0}},
     {},
     "angular_response",
     false,
     false,
     false,
     RowCheck::kTransmission30},
    {"gain_mismatch",
     "the four channels have different gains (responsivity, transimpedance); mean 1",
     "effects.gain_mismatch.enabled",
     nullptr,
     false,
     {{"effects.gain_mismatch.gains[0]", 0.005, 0.2, 2, 1, {Plausible::kAbsolute, 0.8, 1.25}},
      {"effects.gain_mismatch.gains[1]", 0.005, 0.2, 2, 1, {Plausible::kAbsolute, 0.8, 1.25}},
      {"effects.gain_mismatch.gains[2]", 0.005, 0.2, 2, 1, {Plausible::kAbsolute, 0.8, 1.25}}},
     "effects.gain_mismatch.gains[3]",
     false,
     {{"effects.gain_mismatch.gains[0]", P::kSet, 1.03},
      {"effects.gain_mismatch.gains[1]", P::kSet, 0.98},
      {"effects.gain_mismatch.gains[2]", P::kSet, 1.01},
      {"effects.gain_mismatch.gains[3]", P::kSet, 0.98}}},
    {"gain_temperature",
     "the responsivity or the amplifier gain follows the temperature: every channel x (1 + tc (T - "
     "T_ref)), T_ref the nominal's",
     "effects.gain_temperature.enabled",
     nullptr,
     false,
     {{"effects.gain_temperature.tc_per_K",
       1e-4,
       -0.09,
       0.09,
       0,
       {Plausible::kAbsolute, -0.01, 0.01}}},
     nullptr,
     false,
     {{"effects.gain_temperature.tc_per_K", P::kSet, -0.004}},
     {},
     nullptr,
     true},
    {"dark_offset",
     "each channel carries its own constant offset (dark current)",
     "effects.dark_offset.enabled",
     nullptr,
     false,
     {{"effects.dark_offset.offsets_V[0]", 0.001, -1, 1, 0, {Plausible::kAbsolute, -0.05, 0.05}},
      {"effects.dark_offset.offsets_V[1]", 0.001, -1, 1, 0, {Plausible::kAbsolute, -0.05, 0.05}},
      {"effects.dark_offset.offsets_V[2]", 0.001, -1, 1, 0, {Plausible::kAbsolute, -0.05, 0.05}},
      {"effects.dark_offset.offsets_V[3]", 0.001, -1, 1, 0, {Plausible::kAbsolute, -0.05, 0.05}}},
     nullptr,
     false,
     {{"effects.dark_offset.offsets_V[0]", P::kSet, 0.006},
      {"effects.dark_offset.offsets_V[1]", P::kSet, 0.003},
      {"effects.dark_offset.offsets_V[2]", P::kSet, 0.008},
      {"effects.dark_offset.offsets_V[3]", P::kSet, 0.004}},
     {"stray_light", "stray_light_orbit"}},
    {"dark_temperature",
     "each channel's dark current follows the temperature, doubling every doubling_K kelvin: "
     "offsets d_i 2^((T - T_ref) / doubling_K), T_ref the nominal's",
     "effects.dark_temperature.enabled",
     nullptr,
     false,
     {{"effects.dark_temperature.offsets_V[0]",
       0.001,
       -1,
       1,
       0,
       {Plausible::kAbsolute, -0.05, 0.05}},
      {"effects.dark_temperature.offsets_V[1]",
       0.001,
       -1,
       1,
       0,
       {Plausible::kAbsolute, -0.05, 0.05}},
      {"effects.dark_temperature.offsets_V[2]",
       0.001,
       -1,
       1,
       0,
       {Plausible::kAbsolute, -0.05, 0.05}},
      {"effects.dark_temperature.offsets_V[3]",
       0.001,
       -1,
       1,
       0,
       {Plausible::kAbsolute, -0.05, 0.05}},
      {"effects.dark_temperature.doubling_K", 0.5, 1, 100, 8, {Plausible::kAbsolute, 5, 15}}},
     nullptr,
     false,
     {{"effects.dark_temperature.offsets_V[0]", P::kSet, 0.004},
      {"effects.dark_temperature.offsets_V[1]", P::kSet, 0.002},
      {"effects.dark_temperature.offsets_V[2]", P::kSet, 0.005},
      {"effects.dark_temperature.offsets_V[3]", P::kSet, 0.003},
      {"effects.dark_temperature.doubling_K", P::kSet, 8}},
     {},
     nullptr,
     true},
    {"stray_light",
     "a diffuse pedestal common to all four channels (albedo, internal reflections)",
     "effects.stray_light.enabled",
     nullptr,
     false,
     {{"effects.stray_light.pedestal_V", 0.001, -1, 1, 0, {Plausible::kTimesG, 0, 0.1}}},
     nullptr,
     false,
     {{"effects.stray_light.pedestal_V", P::kSet, 0.01}},
     {"dark_offset", "stray_light_orbit"},
     nullptr,
     false,
     false,
     false,
     RowCheck::kPedestalNonNegative},
    {"stray_light_orbit",
     "a pedestal common to all four channels that follows the orbit (Earth albedo, sunlit "
     "structure): p(t) = p0 + a cos(2 pi t / P) + b sin(2 pi t / P), P the nominal period_s",
     "effects.stray_light.enabled",
     nullptr,
     false,
     {{"effects.stray_light.pedestal_V", 0.001, -1, 1, 0, {Plausible::kTimesG, 0, 0.1}},
      {"effects.stray_light.cos_V[0]", 0.001, -1, 1, 0, {Plausible::kTimesG, -0.1, 0.1}},
      {"effects.stray_light.sin_V[0]", 0.001, -1, 1, 0, {Plausible::kTimesG, -0.1, 0.1}}},
     nullptr,
     false,
     {{"effects.stray_light.pedestal_V", P::kSet, 0.01},
      {"effects.stray_light.cos_V[0]", P::kSet, 0.006},
      {"effects.stray_light.sin_V[0]", P::kSet, -0.004}},
     {"dark_offset", "stray_light"},
     nullptr,
     false,
     1,
     false,
     RowCheck::kPedestalNonNegative},
    {"stray_light_orbit2",
     "the orbit stray light has a second harmonic (two bright arcs per orbit)",
     "effects.stray_light.enabled",
     nullptr,
     false,
     {{"effects.stray_light.cos_V[1]", 0.001, -1, 1, 0, {Plausible::kTimesG, -0.1, 0.1}},
      {"effects.stray_light.sin_V[1]", 0.001, -1, 1, 0, {Plausible::kTimesG, -0.1, 0.1}}},
     nullptr,
     false,
     {{"effects.stray_light.pedestal_V", P::kSet, 0.012},
      {"effects.stray_light.cos_V[0]", P::kSet, 0.006},
      {"effects.stray_light.sin_V[0]", P::kSet, -0.004},
      {"effects.stray_light.cos_V[1]", P::kSet, 0.003},
      {"effects.stray_light.sin_V[1]", P::kSet, 0.002}},
     {},
     "stray_light_orbit",
     false,
     1,
     false,
     RowCheck::kPedestalNonNegative},
    {"stray_light_period",
     "the orbit stray light's period differs from the nominal period_s (fitted when the recording "
     "spans two periods)",
     "effects.stray_light.enabled",
     nullptr,
     false,
     {{"effects.stray_light.period_s",
       10,
       100,
       1e6,
       kNominal,
       {Plausible::kTimesNominal, 0.8, 1.25}}},
     nullptr,
     false,
     {{"effects.stray_light.pedestal_V", P::kSet, 0.01},
      {"effects.stray_light.cos_V[0]", P::kSet, 0.006},
      {"effects.stray_light.sin_V[0]", P::kSet, -0.004},
      {"effects.stray_light.period_s", P::kTimes, 0.95}},
     {},
     "stray_light_orbit",
     false,
     2,
     false,
     RowCheck::kPedestalNonNegative},
    {"saturation",
     "an element saturates at its reverse-bias limit U_sat (paper sec. 4, eq. 18)",
     "effects.saturation.enabled",
     nullptr,
     false,
     {{"effects.saturation.U_sat_V", 0.005, 1e-3, 100, kNominal, {Plausible::kTimesG, 0.1, 3}}},
     nullptr,
     true,
     {{"effects.saturation.U_sat_V", P::kTimesG, 0.85},
      {"effects.saturation.crosstalk_k", P::kSet, 0.0}}},
    {"crosstalk",
     "a saturated element leaks k/2 of its excess into each neighbour (eq. 18)",
     "effects.saturation.enabled",
     "effects.saturation.crosstalk_k",
     false,
     {{"effects.saturation.crosstalk_k", 0.02, 0, 0.99, 0.05, {Plausible::kAbsolute, 0, 0.99}}},
     nullptr,
     false,
     {{"effects.saturation.U_sat_V", P::kTimesG, 0.85},
      {"effects.saturation.crosstalk_k", P::kSet, 0.08}},
     {},
     "saturation"},
    {"cosine",
     "the aperture's projected area falls as cos(theta) off axis",
     "effects.cosine.enabled",
     nullptr,
     false,
     {},
     nullptr,
     false,
     {}},
};

}  // namespace

const std::vector<Candidate>& Candidates() { return kRows; }

const Candidate* FindCandidate(const std::string& name) {
  for (const Candidate& e : Candidates())
    if (name == e.name) return &e;
  return nullptr;
}

const std::vector<std::pair<std::string, std::string>>& ExcludedSwitches() {
  static const std::vector<std::pair<std::string, std::string>> x = {
      {"noise",
       "the noise level is measured from the data (repeated sun vectors, second differences) or "
       "given, not fitted as an effect"},
      {"adc",
       "quantisation and clipping are taken from the nominal model: the fit predicts the expected "
       "clipped value of each sample"},
  };
  return x;
}

bool InNominal(const Candidate& e, const SensorConfig& n) {
  if (!e.switch_key) return false;  // a design value: always in the model, a value to refine
  if (Get(n, e.switch_key) == 0) return false;
  return !e.present_key || Get(n, e.present_key) > 0;
}

void StartValues(const Candidate& e, const SensorConfig& n, double largest_recorded_V, double* v) {
  const bool on = InNominal(e, n);
  const double norm = on && e.dependent_key ? ArrayMean(e, n) : 1.0;
  for (size_t j = 0; j < e.params.size(); ++j) {
    const CandidateParam& p = e.params[j];
    if (on)
      v[j] = Get(n, p.key) / norm;
    else if (e.start_at_largest_recorded)
      v[j] = largest_recorded_V;
    else
      v[j] = std::isnan(p.start_when_off) ? Get(n, p.key) : p.start_when_off;
  }
}

void Apply(const Candidate& e, SensorConfig& c, const double* v) {
  if (e.switch_key) Set(c, e.switch_key, 1);
  for (size_t j = 0; j < e.params.size(); ++j) {
    const CandidateParam& p = e.params[j];
    Set(c, p.key, p.at_most ? std::min(v[j], Get(c, p.at_most)) : v[j]);
  }
  if (e.dependent_key) Set(c, e.dependent_key, DependentValue(e, v));
}

void Read(const Candidate& e, const SensorConfig& c, double* v) {
  const double norm = e.dependent_key ? ArrayMean(e, c) : 1.0;
  for (size_t j = 0; j < e.params.size(); ++j) v[j] = Get(c, e.params[j].key) / norm;
}

double DependentValue(const Candidate& e, const double* v) {
  double rest = double(e.params.size() + 1);
  for (size_t j = 0; j < e.params.size(); ++j) rest -= v[j];
  return rest;
}

void Plant(const Candidate& e, SensorConfig& c) {
  if (e.switch_key) Set(c, e.switch_key, 1);
  for (const auto& [key, text] : e.plant_text)
    if (!SetSensorText(c, key, text))
      throw std::logic_error("diagnosis library: no text key " + std::string(key));
  for (const PlantStep& s : e.plant) {
    const double now = Get(c, s.key);
    switch (s.op) {
      case PlantStep::kSet:
        Set(c, s.key, s.value);
        break;
      case PlantStep::kTimes:
        Set(c, s.key, now * s.value);
        break;
      case PlantStep::kPlus:
        Set(c, s.key, now + s.value);
        break;
      case PlantStep::kTimesG:
        Set(c, s.key, s.value * c.irradiance.G_V);
        break;
    }
  }
}

std::pair<double, double> PlausibleRange(const Candidate& e, size_t j, const SensorConfig& n,
                                         double G_V) {
  const CandidateParam& p = e.params[j];
  double f = 1;
  switch (p.plausible.basis) {
    case Plausible::kAbsolute:
      break;
    case Plausible::kTimesNominal:
      f = Get(n, p.key);
      break;
    case Plausible::kTimesG:
      f = G_V;
      break;
    case Plausible::kTimesSunRadius:
      f = 0.2666 / n.irradiance.sun_distance_au;
      break;
    case Plausible::kTimesHeight:
      f = n.optics.pinhole.height_mm;
      break;
    case Plausible::kTimesFullScale:
      f = n.electronics.adc.full_scale_V;
      break;
  }
  return {std::min(f * p.plausible.lo, f * p.plausible.hi),
          std::max(f * p.plausible.lo, f * p.plausible.hi)};
}

}  // namespace quadsun::diagnosis
