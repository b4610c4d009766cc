#include "sim/pipeline/scenario.h"

#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "models/effects.h"
#include "sim/io/errors.h"
#include "sim/io/toml_reader.h"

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

// A field of the effect table (models/effects.h) read from its TOML section, the member's value as
// the default.
void ReadField(TomlSection& t, const char* key, bool& m) { m = t.Bool(key, m); }
void ReadField(TomlSection& t, const char* key, int& m) { m = static_cast<int>(t.Int(key, m)); }
void ReadField(TomlSection& t, const char* key, double& m) { m = t.Double(key, m); }
void ReadField(TomlSection& t, const char* key, Channels& m) { m = t.Double4(key, m); }
void ReadField(TomlSection& t, const char* key, std::string& m) { m = t.String(key, m); }
void ReadField(TomlSection& t, const char* key, std::vector<double>& m) {
  if (t.Has(key)) m = t.Doubles(key);
}

void ReadSensor(TomlSection& root, SensorConfig& c) {
  TomlSection& s = root.Sub("sensor");
  const std::string shape = s.String("pinhole_shape", "round");
  if (shape == "round")
    c.optics.pinhole.shape = PinholeShape::kRound;
  else if (shape == "square")
    c.optics.pinhole.shape = PinholeShape::kSquare;
  else
    throw InputError(s.Where("pinhole_shape") +
                     "key 'sensor.pinhole_shape': expected \"round\" or \"square\", got \"" +
                     shape + "\"");
  ForEachDesignField(c, [&](const char* section, const char* key, auto& m, const char*) {
    ReadField(root.Sub(section), key, m);
  });
  // The detector family (models/detector.h); [sensor.psd] only for a PSD.
  const std::string family = s.String("detector", DetectorFamilyName(c.detector.family));
  if (!ParseDetectorFamily(family, c.detector.family))
    throw InputError(s.Where("detector") +
                         "key 'sensor.detector': expected \"quadrant\", \"psd_duolateral\", "
                         "\"psd_tetralateral\" or \"psd_pincushion\", got \"" +
                         family + "\"",
                     InputErrorKind::kBadValue, s.Place("detector"));
  if (IsPsd(c.detector.family) || s.Has("psd")) {
    TomlSection& psd = s.Sub("psd");
    c.detector.psd.Fields([&](const char* key, double& m, const char*) { m = psd.Double(key, m); });
  }
  TomlSection& fx = root.Sub("effects");
  ForEachEffect(c, [&](auto& p) {
    TomlSection& t = fx.Sub(std::decay_t<decltype(p)>::kName);
    p.Fields([&](const char* key, auto& m, const char*) { ReadField(t, key, m); });
  });
}

void ReadAttitudes(TomlSection& root, AttitudeSpec& a, const std::string& scenario_path) {
  TomlSection& t = root.Sub("attitudes");
  // The kind, then its own keys. The keys of the other kinds are accepted and ignored, so that
  // `--set attitudes.kind=...` switches a scenario's kind without removing its old kind's keys.
  const std::string kind = t.String("kind", a.Kind());
  if (!AttitudeKindNamed(kind, a.set)) {
    throw InputError(t.Where("kind") + "attitudes.kind must be one of " + AttitudeKindNames() +
                         " (got \"" + kind + "\")",
                     InputErrorKind::kBadValue, t.Place("kind"));
  }
  auto read = [&](const char* key, auto& m) {
    using M = std::decay_t<decltype(m)>;
    if constexpr (std::is_same_v<M, Range>) {
      m = ReadRange(t, key, m);
    } else if constexpr (std::is_same_v<M, double>) {
      m = t.Double(key, m);
    } else {
      m = t.String(key, m);
    }
  };
  std::visit([&](auto& k) { k.Fields(read); }, a.set);
  AttitudeKind others;  // the other kinds' keys: read (so not unknown), not kept
  for (const char* name : {"grid", "cone", "ground_test", "spin", "file"}) {
    if (name == std::string(a.Kind())) continue;
    AttitudeKindNamed(name, others);
    std::visit([&](auto& k) { k.Fields([&](const char* key, auto&) { t.MarkUsed(key); }); },
               others);
  }
  TomlSection& T = root.Sub("temperature");
  TemperatureLaw& law = a.temperature;
  law.given = T.Has("T_C") || T.Has("amplitude_K") || T.Has("period_s") || T.Has("phase_deg");
  law.T_C = T.Double("T_C", law.T_C);
  law.amplitude_K = T.Double("amplitude_K", law.amplitude_K);
  law.period_s = T.Double("period_s", law.period_s);
  law.phase_deg = T.Double("phase_deg", law.phase_deg);
  FileAttitudes* file = a.As<FileAttitudes>();
  if (file && !file->path.empty() && std::filesystem::path(file->path).is_relative() &&
      !scenario_path.empty()) {
    // Relative paths are relative to the scenario file's folder.
    file->path = (std::filesystem::path(scenario_path).parent_path() / file->path)
                     .lexically_normal()
                     .string();
  }
}

// A validator message ("key.path must ...") as an InputError naming file:line of that key.
InputError Located(const toml::table& root, const std::string& file, const std::string& msg,
                   InputErrorKind kind = InputErrorKind::kBadValue) {
  const std::string key = msg.substr(0, msg.find(' '));
  int line = KeyLine(root, key);
  if (line == 0) {  // e.g. "effects.gain_mismatch.gains[2]": strip the index
    const auto b = key.find('[');
    if (b != std::string::npos) line = KeyLine(root, key.substr(0, b));
  }
  return InputError(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + msg,
                    kind, {file, line, key});
}

std::string KeyOf(const std::string& assignment) {
  return assignment.substr(0, assignment.find('='));
}

// Whether an error about `key` is about the override of `set`: the same key, a key inside the
// table it set, or the table it created.
bool About(const std::string& key, const std::string& set) {
  auto inside = [](const std::string& a, const std::string& b) {
    return a.size() > b.size() && a.compare(0, b.size(), b) == 0 &&
           (a[b.size()] == '.' || a[b.size()] == '[');
  };
  return !key.empty() && (key == set || inside(key, set) || inside(set, key));
}

// An effect parameter set by an override while the effect stays disabled changes nothing: an
// error, so that nothing is silently ignored. `enabled` itself, and the parameters of effects that
// are on, are fine; a scenario file may keep the parameters of a disabled effect.
void CheckOverridesReachEnabledEffects(const SensorConfig& sensor,
                                       const std::vector<std::string>& overrides) {
  for (const std::string& o : overrides) {
    const std::string key = KeyOf(o);
    if (key.rfind("effects.", 0) != 0) continue;
    const auto dot = key.find('.', 8);
    if (dot == std::string::npos) continue;
    const std::string effect = key.substr(8, dot - 8), field = key.substr(dot + 1);
    if (field == "enabled") continue;
    bool disabled = false;
    ForEachEffect(sensor, [&](const auto& p) {
      if (effect == std::decay_t<decltype(p)>::kName) disabled = !p.enabled;
    });
    if (disabled)
      throw InputError("--set " + o + ": effect '" + effect +
                           "' is disabled, so the value changes nothing (also set effects." +
                           effect + ".enabled=true)",
                       InputErrorKind::kBadValue, {"", 0, key});
  }
}

Scenario ReadScenarioUnchecked(toml::table root, const std::string& path, const std::string& anchor,
                               const std::vector<std::string>& overrides) {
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
  ReadAttitudes(top, s.attitudes, anchor);
  top.CheckAllUsed();
  std::string m = s.sensor.Validate();
  if (m.empty()) m = s.attitudes.Validate();
  // A file the scenario names that is not there is a missing file, not a bad value.
  const FileAttitudes* f = s.attitudes.As<FileAttitudes>();
  const bool missing = f && !f->path.empty() && !std::ifstream(f->path);
  if (!m.empty())
    throw Located(root, path, m,
                  missing ? InputErrorKind::kMissingFile : InputErrorKind::kBadValue);
  CheckOverridesReachEnabledEffects(s.sensor, overrides);
  return s;
}

// `path` names the source in messages; relative attitude file paths are taken relative to the
// folder of `anchor` ("" : as they are, relative to the working directory). An error about a key
// an override set names the override ("--set sensor.heigth_mm=4: unknown key ..."), not the file,
// which does not have that key.
Scenario ReadScenario(toml::table root, const std::string& path, const std::string& anchor,
                      const std::vector<std::string>& overrides) {
  try {
    return ReadScenarioUnchecked(std::move(root), path, anchor, overrides);
  } catch (const InputError& e) {
    const InputWhere& w = e.where();
    for (auto o = overrides.rbegin(); o != overrides.rend(); ++o) {
      if (w.file.empty() || !About(w.key, KeyOf(*o))) continue;
      std::string what = e.what();
      if (what.compare(0, w.file.size(), w.file) == 0) {  // "file[:line]: " dropped
        size_t at = w.file.size();
        if (at + 1 < what.size() && what[at] == ':' &&
            std::isdigit(static_cast<unsigned char>(what[at + 1]))) {
          ++at;
          while (at < what.size() && std::isdigit(static_cast<unsigned char>(what[at]))) ++at;
        }
        if (what.compare(at, 2, ": ") == 0) what = what.substr(at + 2);
      }
      // The key once: "--set k=v: must be > 0", not "--set k=v: k must be > 0".
      for (const std::string& said : {w.key + " ", "key '" + w.key + "': "})
        if (what.compare(0, said.size(), said) == 0) what = what.substr(said.size());
      throw InputError("--set " + *o + ": " + what, e.kind(), {"", 0, w.key});
    }
    throw;
  }
}

}  // namespace

Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  return ReadScenario(ParseTomlFile(path), path, path, overrides);
}

Scenario ParseScenario(const std::string& text, const std::string& name,
                       const std::vector<std::string>& overrides) {
  return ReadScenario(ParseTomlText(text, name), name, "", overrides);
}

namespace {

void WriteField(toml::table& t, const char* key, bool m) { t.insert(key, m); }
void WriteField(toml::table& t, const char* key, int m) { t.insert(key, static_cast<int64_t>(m)); }
void WriteField(toml::table& t, const char* key, double m) { t.insert(key, m); }
void WriteField(toml::table& t, const char* key, const Channels& m) {
  toml::array a;
  for (double v : m) a.push_back(v);
  t.insert(key, a);
}
void WriteField(toml::table& t, const char* key, const std::string& m) { t.insert(key, m); }
void WriteField(toml::table& t, const char* key, const std::vector<double>& m) {
  toml::array a;
  for (double v : m) a.push_back(v);
  t.insert(key, a);
}

}  // namespace

std::string ScenarioToToml(const Scenario& s) {
  SensorConfig c = s.sensor;  // the table's visitors take a mutable config
  const auto& A = s.attitudes;
  auto range = [](const Range& r) {
    return toml::table{{"min", r.min}, {"max", r.max}, {"n", static_cast<int64_t>(r.n)}};
  };
  toml::table attitudes{{"kind", A.Kind()}};
  std::visit(
      [&](auto k) {
        k.Fields([&](const char* key, auto& m) {
          using M = std::decay_t<decltype(m)>;
          if constexpr (std::is_same_v<M, Range>) {
            attitudes.insert(key, range(m));
          } else {
            attitudes.insert(key, m);
          }
        });
      },
      A.set);
  toml::table sensor{
      {"pinhole_shape", c.optics.pinhole.shape == PinholeShape::kRound ? "round" : "square"}};
  toml::table irradiance, effects;
  ForEachDesignField(c, [&](const char* section, const char* key, auto& m, const char*) {
    WriteField(std::string(section) == "sensor" ? sensor : irradiance, key, m);
  });
  if (IsPsd(c.detector.family)) {  // a quadrant's file stays as it was
    sensor.insert("detector", DetectorFamilyName(c.detector.family));
    toml::table psd;
    c.detector.psd.Fields([&](const char* key, double& m, const char*) { psd.insert(key, m); });
    sensor.insert("psd", std::move(psd));
  }
  ForEachEffect(c, [&](auto& p) {
    toml::table t;
    p.Fields([&](const char* key, auto& m, const char*) { WriteField(t, key, m); });
    effects.insert(std::decay_t<decltype(p)>::kName, std::move(t));
  });
  toml::table t{
      {"name", s.name},
      {"seed", static_cast<int64_t>(s.seed)},
      {"sensor", std::move(sensor)},
      {"irradiance", std::move(irradiance)},
      {"effects", std::move(effects)},
      {"attitudes", std::move(attitudes)},
  };
  if (A.temperature.given)
    t.insert("temperature", toml::table{{"T_C", A.temperature.T_C},
                                        {"amplitude_K", A.temperature.amplitude_K},
                                        {"period_s", A.temperature.period_s},
                                        {"phase_deg", A.temperature.phase_deg}});
  std::ostringstream out;
  out << "# quadsun resolved scenario (every key, defaults written out)\n" << t << "\n";
  return out.str();
}

}  // namespace quadsun
