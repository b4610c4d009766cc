// quadsun testvectors SCENARIO.toml [--calibration CAL.toml] --out-dir DIR
#include "sim/studies/testvectors.h"

#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "sim/calibration/calibration.h"
#include "sim/io/errors.h"

namespace quadsun::cli {

Action AddTestvectors(CLI::App& app) {
  struct Opts {
    std::string scenario, calibration, out_dir;
    std::vector<std::string> sets;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub =
      app.add_subcommand("testvectors", "Flight-software test vectors: CSV, HDF5 and a C header");
  sub->add_option("scenario", o->scenario, "Scenario TOML (the sensor)")->required();
  sub->add_option("--set", o->sets, "Override a scenario key: dotted.key=value (repeatable)");
  sub->add_option(
      "--calibration", o->calibration,
      "Calibration file (default: the polynomial calibrated on the scenario, noise seed + 1)");
  sub->add_option("--out-dir", o->out_dir, "Folder for test_vectors.csv, .h5, .h")->required();
  return [o]() {
    const Scenario sc = LoadScenario(ShippedScenario(o->scenario), o->sets);
    Calibration cal;
    if (!o->calibration.empty()) {
      cal = ReadCalibration(o->calibration);
      CheckDesign(cal, Design::Of(sc.sensor), o->calibration);
    } else {
      cal = Calibrate(SimulateCalibrationSet(sc, sc.seed + 1, 0), Design::Of(sc.sensor),
                      CalibrationOptions{});
    }
    std::error_code ec;
    std::filesystem::create_directories(o->out_dir, ec);
    if (ec) throw InputError(o->out_dir + ": cannot create folder (" + ec.message() + ")");
    const auto v = MakeTestVectors(sc, cal);
    const std::string base = (std::filesystem::path(o->out_dir) / "test_vectors").string();
    WriteTestVectorsCsv(base + ".csv", sc, cal, v);
    WriteTestVectorsHdf5(base + ".h5", sc, cal, v);
    WriteTestVectorsHeader(base + ".h", sc, cal, v);
    std::cerr << "quadsun testvectors: " << v.size() << " cases -> " << base << ".{csv,h5,h}\n";
    return 0;
  };
}

}  // namespace quadsun::cli
