// quadsun calibrate SCENARIO.toml [--recording REC.csv] [--algorithm poly|poly_gap|poly2d|lut]
// --out CAL.toml
#include <fstream>
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "cli/progress.h"
#include "cli/recording_options.h"
#include "sim/calibration/calibration.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/recording.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"

namespace quadsun::cli {

void AddCalibrationOptions(CLI::App* sub, CalibrationOptions& o, std::string& algorithm) {
  sub->add_option("--algorithm", algorithm, "poly | poly_gap | poly2d | lut")->default_val("poly");
  sub->add_option("--order", o.order, "Odd polynomial order (poly, poly_gap)")->default_val(7);
  sub->add_option("--order-2d", o.order_2d, "2-D polynomial order (poly2d)")->default_val(5);
  sub->add_flag("--compensate-saturation", o.compensate,
                "Fit the saturation compensation (eq. 19-26)");
  sub->add_flag(
      "--gap-aware-sum", o.gap_aware_sum,
      "Compensate with U_max at the estimated position (exact gap losses) instead of a constant");
  sub->add_option("--saturation-level", o.saturation_level_V,
                  "Saturation detection level [V] (default: from data)");
  sub->add_option("--k", o.k, "Crosstalk coefficient k (default: fitted)");
  sub->add_option("--k-G", o.k_G, "Gap coefficient k_G (default: fitted)");
}

Action AddCalibrate(CLI::App& app) {
  struct Opts {
    std::string scenario, recording, out, algorithm;
    std::vector<std::string> sets;
    CalibrationOptions cal;
    RecordingOptions rec;
    int threads = 0;
    bool quiet = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand(
      "calibrate", "Fit the flight algorithm's constants; write a calibration file");
  sub->add_option("scenario", o->scenario,
                  "Scenario TOML (the sensor design; the calibration set when no recording)")
      ->required();
  sub->add_option("--set", o->sets, "Override a scenario key: dotted.key=value (repeatable)");
  sub->add_option(
      "--recording", o->recording,
      "Calibrate from a recording (CSV t,sun_x,sun_y,sun_z,A,B,C,D, or HDF5 with those datasets)");
  AddRecordingOptions(sub, o->rec, SplitRole::kTrain);
  sub->add_option("--out", o->out, "Calibration file to write (TOML)")->required();
  sub->add_option("--threads", o->threads, "OpenMP threads (0: default)");
  sub->add_flag("--quiet", o->quiet, "No progress line and no summary on stderr");
  AddCalibrationOptions(sub, o->cal, o->algorithm);
  return [o]() {
    const Scenario sc = LoadScenario(ShippedScenario(o->scenario), o->sets);
    o->cal.algorithm = AlgorithmNamed(o->algorithm, "--");
    ProgressLine line("quadsun calibrate", o->quiet);
    CalibrationSet set;
    if (!o->recording.empty()) {
      line.Stage("reading " + o->recording);
      Recording rec = ReadRecording(o->recording, {.map = o->rec.Map()});
      SelectRows(rec, o->rec.rows, SplitRole::kTrain);
      set.sun = rec.sun;
      set.signals = rec.signals;
      set.source = o->recording;
    } else {
      if (!o->rec.rows.Empty() || o->rec.invert || !o->rec.channels.empty())
        throw InputError("--where, --split, --channels and --invert apply to --recording");
      line.Stage("simulating the calibration set");
      set = SimulateCalibrationSet(sc, sc.seed, o->threads);
    }
    line.Stage("fitting " + o->algorithm + " on " + std::to_string(set.sun.size()) + " samples");
    const Calibration cal = Calibrate(set, Design::Of(sc.sensor), o->cal);
    const std::string text = CalibrationToToml(cal);
    WriteAtomically(o->out, [&](const std::string& tmp) {
      std::ofstream f(tmp);
      f << text;
      if (!f) throw InputError(o->out + ": cannot write");
    });
    size_t used = 0;
    const double err = MeanAngleError_deg(cal, set, &used);
    line.Done();
    if (o->quiet) return 0;
    std::cerr << "quadsun calibrate: " << AlgorithmName(cal.algorithm) << " from " << set.sun.size()
              << " samples (" << cal.fit.samples << " in the "
              << (cal.algorithm == Algorithm::kLut ? "table" : "fit") << "): ";
    if (cal.algorithm == Algorithm::kLut)
      std::cerr << "a look-up table of " << cal.lut.xs.size() << " x " << cal.lut.ys.size()
                << " nodes (no fit residual)";
    else
      std::cerr << "residual RMS " << cal.fit.rms_mm * 1e3 << " um, condition number "
                << cal.fit.condition;
    std::cerr << ", mean angle error " << err << " deg over " << used << " samples";
    if (used < set.sun.size()) std::cerr << " (" << set.sun.size() - used << " got no angle)";
    if (cal.algorithm == Algorithm::kPolyGap) std::cerr << ", k_G " << cal.k_G;
    if (cal.compensation.enabled)
      std::cerr << ", U_max " << cal.compensation.U_max_V << " V, U_sat "
                << cal.compensation.U_sat_V << " V, k " << cal.compensation.k;
    std::cerr << " -> " << o->out << "\n";
    for (const auto& w : cal.warnings) std::cerr << "quadsun calibrate: warning: " << w << "\n";
    return 0;
  };
}

}  // namespace quadsun::cli
