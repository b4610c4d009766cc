#include "sim/scenario.h"

#include <filesystem>
#include <sstream>

#include "sim/errors.h"
#include "sim/toml_reader.h"

namespace quadsun {
namespace {

Range ReadRange(TomlSection& t, const std::string& key, const Range& fallback) {
  if (!t.Has(key)) {
    t.Sub(key);
    return fallback;
  }
  TomlSection& r = t.Sub(key);
  Range out;
  out.min = r.Double("min", fallback.min);
  out.max = r.Double("max", fallback.max);
  const int64_t n = r.Int("n", fallback.n);
  if (n < 1 || n > 100000000)
    throw InputError(r.Where("n") + "key '" + r.Key("n") + "': must be in [1, 1e8]");
  out.n = static_cast<int>(n);
  return out;
}

void ReadSensor(TomlSection& root, SensorConfig& c) {
  TomlSection& s = root.Sub("sensor");
  c.layout.element_size_mm = s.Double("element_size_mm", c.layout.element_size_mm);
  c.layout.gap_mm = s.Double("gap_mm", c.layout.gap_mm);
  const std::string shape = s.String("pinhole_shape", "round");
  if (shape == "round")
    c.optics.pinhole.shape = PinholeShape::kRound;
  else if (shape == "square")
    c.optics.pinhole.shape = PinholeShape::kSquare;
  else
    throw InputError(s.Where("pinhole_shape") +
                     "key 'sensor.pinhole_shape': expected \"round\" or \"square\", got \"" +
                     shape + "\"");
  c.optics.pinhole.diameter_mm = s.Double("pinhole_diameter_mm", c.optics.pinhole.diameter_mm);
  c.optics.pinhole.height_mm = s.Double("height_mm", c.optics.pinhole.height_mm);

  TomlSection& ir = root.Sub("irradiance");
  auto& I = c.irradiance;
  I.G_V = ir.Double("G_V", I.G_V);
  I.derive_G = ir.Bool("derive_G", I.derive_G);
  I.solar_constant_W_m2 = ir.Double("solar_constant_W_m2", I.solar_constant_W_m2);
  I.responsivity_A_W = ir.Double("responsivity_A_W", I.responsivity_A_W);
  I.transimpedance_ohm = ir.Double("transimpedance_ohm", I.transimpedance_ohm);
  I.sun_distance_au = ir.Double("sun_distance_au", I.sun_distance_au);

  TomlSection& fx = root.Sub("effects");
  auto& O = c.optics;
  auto& E = c.electronics;
  {
    TomlSection& t = fx.Sub("detector_offset");
    O.detector_offset.enabled = t.Bool("enabled", O.detector_offset.enabled);
    O.detector_offset.dx_mm = t.Double("dx_mm", O.detector_offset.dx_mm);
    O.detector_offset.dy_mm = t.Double("dy_mm", O.detector_offset.dy_mm);
  }
  {
    TomlSection& t = fx.Sub("detector_rotation");
    O.detector_rotation.enabled = t.Bool("enabled", O.detector_rotation.enabled);
    O.detector_rotation.psi_deg = t.Double("psi_deg", O.detector_rotation.psi_deg);
  }
  {
    TomlSection& t = fx.Sub("refraction");
    O.refraction.enabled = t.Bool("enabled", O.refraction.enabled);
    O.refraction.window_thickness_mm =
        t.Double("window_thickness_mm", O.refraction.window_thickness_mm);
    O.refraction.index = t.Double("index", O.refraction.index);
  }
  {
    TomlSection& t = fx.Sub("mask_thickness");
    O.mask_thickness.enabled = t.Bool("enabled", O.mask_thickness.enabled);
    O.mask_thickness.thickness_mm = t.Double("thickness_mm", O.mask_thickness.thickness_mm);
  }
  {
    TomlSection& t = fx.Sub("solar_disc");
    O.solar_disc.enabled = t.Bool("enabled", O.solar_disc.enabled);
    O.solar_disc.angular_radius_deg =
        t.Double("angular_radius_deg", O.solar_disc.angular_radius_deg);
    O.solar_disc.limb_darkening_u = t.Double("limb_darkening_u", O.solar_disc.limb_darkening_u);
    O.solar_disc.radial_points =
        static_cast<int>(t.Int("radial_points", O.solar_disc.radial_points));
    O.solar_disc.azimuth_points =
        static_cast<int>(t.Int("azimuth_points", O.solar_disc.azimuth_points));
  }
  {
    TomlSection& t = fx.Sub("cosine");
    I.cosine.enabled = t.Bool("enabled", I.cosine.enabled);
  }
  {
    TomlSection& t = fx.Sub("stray_light");
    I.stray_light.enabled = t.Bool("enabled", I.stray_light.enabled);
    I.stray_light.pedestal_V = t.Double("pedestal_V", I.stray_light.pedestal_V);
  }
  {
    TomlSection& t = fx.Sub("gain_mismatch");
    E.gain_mismatch.enabled = t.Bool("enabled", E.gain_mismatch.enabled);
    E.gain_mismatch.gains = t.Double4("gains", E.gain_mismatch.gains);
  }
  {
    TomlSection& t = fx.Sub("dark_offset");
    E.dark_offset.enabled = t.Bool("enabled", E.dark_offset.enabled);
    E.dark_offset.offsets_V = t.Double4("offsets_V", E.dark_offset.offsets_V);
  }
  {
    TomlSection& t = fx.Sub("saturation");
    E.saturation.enabled = t.Bool("enabled", E.saturation.enabled);
    E.saturation.U_sat_V = t.Double("U_sat_V", E.saturation.U_sat_V);
    E.saturation.crosstalk_k = t.Double("crosstalk_k", E.saturation.crosstalk_k);
  }
  {
    TomlSection& t = fx.Sub("noise");
    E.noise.enabled = t.Bool("enabled", E.noise.enabled);
    E.noise.sigma_V = t.Double("sigma_V", E.noise.sigma_V);
    E.noise.shot_V = t.Double("shot_V", E.noise.shot_V);
  }
  {
    TomlSection& t = fx.Sub("adc");
    E.adc.enabled = t.Bool("enabled", E.adc.enabled);
    E.adc.bits = static_cast<int>(t.Int("bits", E.adc.bits));
    E.adc.full_scale_V = t.Double("full_scale_V", E.adc.full_scale_V);
  }
}

void ReadAttitudes(TomlSection& root, AttitudeSpec& a, const std::string& scenario_path) {
  TomlSection& t = root.Sub("attitudes");
  a.kind = t.String("kind", a.kind);
  a.alpha_x_deg = ReadRange(t, "alpha_x_deg", a.alpha_x_deg);
  a.alpha_y_deg = ReadRange(t, "alpha_y_deg", a.alpha_y_deg);
  a.theta_deg = ReadRange(t, "theta_deg", a.theta_deg);
  a.phi_deg = ReadRange(t, "phi_deg", a.phi_deg);
  a.inclination_deg = t.Double("inclination_deg", a.inclination_deg);
  a.rotation_deg = ReadRange(t, "rotation_deg", a.rotation_deg);
  a.spin_period_s = t.Double("spin_period_s", a.spin_period_s);
  a.rate_hz = t.Double("rate_hz", a.rate_hz);
  a.duration_s = t.Double("duration_s", a.duration_s);
  a.axis_tilt_deg = t.Double("axis_tilt_deg", a.axis_tilt_deg);
  a.sun_angle_deg = t.Double("sun_angle_deg", a.sun_angle_deg);
  a.max_off_axis_deg = t.Double("max_off_axis_deg", a.max_off_axis_deg);
  a.t0_s = t.Double("t0_s", a.t0_s);
  a.path = t.String("path", a.path);
  if (!a.path.empty() && std::filesystem::path(a.path).is_relative() && !scenario_path.empty()) {
    // Relative paths are relative to the scenario file's folder.
    a.path =
        (std::filesystem::path(scenario_path).parent_path() / a.path).lexically_normal().string();
  }
}

// Prefix a validator message ("key.path must ...") with file:line of that key.
std::string Locate(const toml::table& root, const std::string& file, const std::string& msg) {
  const std::string key = msg.substr(0, msg.find(' '));
  int line = KeyLine(root, key);
  if (line == 0) {  // e.g. "effects.gain_mismatch.gains[2]": strip the index
    const auto b = key.find('[');
    if (b != std::string::npos) line = KeyLine(root, key.substr(0, b));
  }
  return file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + msg;
}

}  // namespace

Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  toml::table root = ParseTomlFile(path);
  if (root.empty())  // the defaults would run silently: almost always a wrong or truncated file
    throw InputError(path + ":1: empty scenario (no keys)");
  for (const auto& o : overrides) ApplyOverride(root, o);
  auto file = std::make_shared<const std::string>(path);
  TomlSection top(&root, "", file);
  Scenario s;
  s.source = path;
  s.name = top.String("name", std::filesystem::path(path).stem().string());
  const int64_t seed = top.Int("seed", 1);
  if (seed < 0) throw InputError(top.Where("seed") + "key 'seed': must be >= 0");
  s.seed = static_cast<uint64_t>(seed);
  ReadSensor(top, s.sensor);
  ReadAttitudes(top, s.attitudes, path);
  top.CheckAllUsed();
  std::string m = s.sensor.Validate();
  if (m.empty()) m = s.attitudes.Validate();
  if (!m.empty()) throw InputError(Locate(root, path, m));
  return s;
}

std::string ScenarioToToml(const Scenario& s) {
  const auto& L = s.sensor.layout;
  const auto& O = s.sensor.optics;
  const auto& I = s.sensor.irradiance;
  const auto& E = s.sensor.electronics;
  const auto& A = s.attitudes;
  auto arr4 = [](const Channels& c) {
    toml::array a;
    for (double v : c) a.push_back(v);
    return a;
  };
  auto range = [](const Range& r) {
    return toml::table{{"min", r.min}, {"max", r.max}, {"n", static_cast<int64_t>(r.n)}};
  };
  toml::table t{
      {"name", s.name},
      {"seed", static_cast<int64_t>(s.seed)},
      {"sensor",
       toml::table{{"element_size_mm", L.element_size_mm},
                   {"gap_mm", L.gap_mm},
                   {"pinhole_shape", O.pinhole.shape == PinholeShape::kRound ? "round" : "square"},
                   {"pinhole_diameter_mm", O.pinhole.diameter_mm},
                   {"height_mm", O.pinhole.height_mm}}},
      {"irradiance", toml::table{{"G_V", I.G_V},
                                 {"derive_G", I.derive_G},
                                 {"solar_constant_W_m2", I.solar_constant_W_m2},
                                 {"responsivity_A_W", I.responsivity_A_W},
                                 {"transimpedance_ohm", I.transimpedance_ohm},
                                 {"sun_distance_au", I.sun_distance_au}}},
      {"effects",
       toml::table{
           {"detector_offset", toml::table{{"enabled", O.detector_offset.enabled},
                                           {"dx_mm", O.detector_offset.dx_mm},
                                           {"dy_mm", O.detector_offset.dy_mm}}},
           {"detector_rotation", toml::table{{"enabled", O.detector_rotation.enabled},
                                             {"psi_deg", O.detector_rotation.psi_deg}}},
           {"refraction", toml::table{{"enabled", O.refraction.enabled},
                                      {"window_thickness_mm", O.refraction.window_thickness_mm},
                                      {"index", O.refraction.index}}},
           {"mask_thickness", toml::table{{"enabled", O.mask_thickness.enabled},
                                          {"thickness_mm", O.mask_thickness.thickness_mm}}},
           {"solar_disc",
            toml::table{{"enabled", O.solar_disc.enabled},
                        {"angular_radius_deg", O.solar_disc.angular_radius_deg},
                        {"limb_darkening_u", O.solar_disc.limb_darkening_u},
                        {"radial_points", static_cast<int64_t>(O.solar_disc.radial_points)},
                        {"azimuth_points", static_cast<int64_t>(O.solar_disc.azimuth_points)}}},
           {"cosine", toml::table{{"enabled", I.cosine.enabled}}},
           {"stray_light", toml::table{{"enabled", I.stray_light.enabled},
                                       {"pedestal_V", I.stray_light.pedestal_V}}},
           {"gain_mismatch", toml::table{{"enabled", E.gain_mismatch.enabled},
                                         {"gains", arr4(E.gain_mismatch.gains)}}},
           {"dark_offset", toml::table{{"enabled", E.dark_offset.enabled},
                                       {"offsets_V", arr4(E.dark_offset.offsets_V)}}},
           {"saturation", toml::table{{"enabled", E.saturation.enabled},
                                      {"U_sat_V", E.saturation.U_sat_V},
                                      {"crosstalk_k", E.saturation.crosstalk_k}}},
           {"noise", toml::table{{"enabled", E.noise.enabled},
                                 {"sigma_V", E.noise.sigma_V},
                                 {"shot_V", E.noise.shot_V}}},
           {"adc", toml::table{{"enabled", E.adc.enabled},
                               {"bits", static_cast<int64_t>(E.adc.bits)},
                               {"full_scale_V", E.adc.full_scale_V}}},
       }},
      {"attitudes", toml::table{{"kind", A.kind},
                                {"alpha_x_deg", range(A.alpha_x_deg)},
                                {"alpha_y_deg", range(A.alpha_y_deg)},
                                {"theta_deg", range(A.theta_deg)},
                                {"phi_deg", range(A.phi_deg)},
                                {"inclination_deg", A.inclination_deg},
                                {"rotation_deg", range(A.rotation_deg)},
                                {"spin_period_s", A.spin_period_s},
                                {"rate_hz", A.rate_hz},
                                {"duration_s", A.duration_s},
                                {"axis_tilt_deg", A.axis_tilt_deg},
                                {"sun_angle_deg", A.sun_angle_deg},
                                {"max_off_axis_deg", A.max_off_axis_deg},
                                {"t0_s", A.t0_s},
                                {"path", A.path}}},
  };
  std::ostringstream out;
  out << "# quadsun resolved scenario (every key, defaults written out)\n" << t << "\n";
  return out.str();
}

}  // namespace quadsun
