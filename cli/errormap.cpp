// quadsun errormap SCENARIO.toml [--calibration CAL.toml | --algorithm A] [--out MAP.h5] [--png
// MAP.png]
#include "sim/calibration/errormap.h"

#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "cli/commands.h"
#include "cli/progress.h"
#include "sim/calibration/calibration.h"
#include "sim/calibration/errormap_stream.h"
#include "sim/io/errors.h"
#include "sim/pipeline/scenario.h"
#include "sim/run/resources.h"

namespace quadsun::cli {

void AddCalibrationOptions(CLI::App* sub, CalibrationOptions& o, std::string& algorithm);

Action AddErrormap(CLI::App& app) {
  struct Opts {
    std::string scenario, calibration, out, png, maps, algorithm, compression = "gzip", shard,
                                                                  precision = "float64";
    std::vector<std::string> sets;
    CalibrationOptions cal;
    double radius = 5.0, threshold = 0.1;
    int threads = 0;
    bool quiet = false, force = false, resume = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand(
      "errormap", "Angle error of a calibrated algorithm over the attitude grid");
  sub->add_option("scenario", o->scenario, "Scenario TOML (grid attitude set for PNG maps)")
      ->required();
  sub->add_option("--set", o->sets, "Override a scenario key: dotted.key=value (repeatable)");
  sub->add_option("--calibration", o->calibration,
                  "Calibration file; without it, calibrate on the scenario with an independent "
                  "noise seed (seed + 1)");
  sub->add_option("--radius", o->radius, "Statistics within this off-axis angle [deg]")
      ->default_val(5.0);
  sub->add_option("--threshold", o->threshold, "Accuracy threshold for 'FOV at accuracy' [deg]")
      ->default_val(0.1);
  sub->add_option("--out", o->out, "HDF5 file (default <scenario name>_errormap.h5)");
  sub->add_option("--png", o->png,
                  "PNG heat map (default <scenario name>_errormap.png; 'none' to skip)");
  sub->add_option("--maps", o->maps, "Extra PNG maps: signals, ratios (comma separated)");
  sub->add_option("--threads", o->threads, "OpenMP threads (0: default)");
  sub->add_flag("--quiet", o->quiet, "No progress line on stderr");
  sub->add_flag("--force", o->force,
                "Run even when the estimated memory, output size or point count exceeds the limit");
  sub->add_option("--compression", o->compression,
                  "HDF5 compression: none, gzip (level 1), gzip:N (level 1-9), each gzip with an "
                  "optional ,shuffle")
      ->default_val("gzip");
  sub->add_option("--precision", o->precision,
                  "float64 | float32: the type of the error and estimate_alpha columns (float32 "
                  "halves them; the statistics are of the stored values)")
      ->default_val("float64");
  sub->add_option("--shard", o->shard,
                  "i/N: map only shard i of N (needs --calibration and --png none; combine the N "
                  "files with quadsun merge)");
  sub->add_flag("--resume", o->resume,
                "Continue an interrupted map from the last block it finished (<out>.tmp)");
  AddCalibrationOptions(sub, o->cal, o->algorithm);
  return [o]() {
    const Scenario sc = LoadScenario(ShippedScenario(o->scenario), o->sets);
    CheckMapLimits(o->radius, o->threshold, "--");
    ProgressLine line("quadsun errormap", o->quiet);
    const std::string out = o->out.empty() ? sc.name + "_errormap.h5" : o->out;
    const Compression compression = Compression::Parse(o->compression);
    const Precision precision = ParsePrecision(o->precision);
    if (!o->shard.empty() && o->calibration.empty())
      throw InputError("--shard needs --calibration: every shard must map the same calibration");
    if (!o->shard.empty() && (o->png != "none" || !o->maps.empty()))
      throw InputError("--shard maps a part of the set: use --png none (and no --maps)");
    SweepEstimate est =
        EstimateSweep(sc.attitudes, ShardPoints(AttitudeCount(sc.attitudes), o->shard),
                      SweepJob::kErrorMap, false, out);
    if (o->calibration.empty()) {  // the calibration on the scenario's set holds that set
      est.memory_bytes += kSelfCalibrationBytesPerPoint * est.points;
      est.seconds += kSelfCalibrationSecondsPerPoint * est.points;
    }
    CheckSweepResources(est, out, o->force);
    std::optional<Calibration> given;
    if (!o->calibration.empty()) {
      given = ReadCalibration(o->calibration);
    } else {
      o->cal.algorithm = AlgorithmNamed(o->algorithm, "--");
      line.Stage("calibrating on seed + 1");
    }
    const Calibration cal =
        MapCalibration(sc, given ? &*given : nullptr, o->calibration, o->cal, o->threads);
    const std::string png = o->png.empty() ? sc.name + "_errormap.png" : o->png;
    std::vector<std::string> maps;
    std::stringstream ss(o->maps);
    for (std::string m; std::getline(ss, m, ',');) {
      if (m != "signals" && m != "ratios")
        throw InputError("--maps: expected signals and/or ratios, got '" + m + "'");
      maps.push_back(m);
    }
    if ((png != "none" || !maps.empty()) && !sc.attitudes.As<GridAttitudes>())
      throw InputError(o->scenario + ": PNG maps need attitudes.kind = \"grid\" (use --png none)");
    line.Stage("error map: " + est.Summary());
    ErrorMapStreamOptions so;
    so.radius_deg = o->radius;
    so.threshold_deg = o->threshold;
    so.threads = o->threads;
    so.compression = compression;
    so.precision = precision;
    so.shard = o->shard;
    so.resume = o->resume;
    so.stop = &StopOnSignal();
    so.preview_max = png == "none" && maps.empty() ? 0 : kPreviewMaxPerAxis;
    PointRate rate;
    so.progress = [&](const std::string& stage, size_t done, size_t total) {
      line.Stage(stage == "map" ? "map " + rate(done, total) : stage);
    };
    ResumeInfo resumed;
    const ErrorMap m = StreamErrorMap(out, sc, cal, so, &resumed);
    line.Stage("figures");
    if (png != "none")
      WriteMapPng(png, m, "error", ErrorMapPngTitle(sc.name, AlgorithmName(cal.algorithm)));
    const std::string stem = png != "none" ? png.substr(0, png.rfind('.')) : sc.name + "_errormap";
    for (const auto& which : maps) {
      const std::vector<std::string> fields = which == "signals"
                                                  ? std::vector<std::string>{"A", "B", "C", "D"}
                                                  : std::vector<std::string>{"x0", "y0"};
      for (const auto& f : fields) WriteMapPng(stem + "_" + f + ".png", m, f, sc.name + ": " + f);
    }
    line.Done();
    if (!resumed.restarted.empty()) std::cerr << "quadsun errormap: " << resumed.restarted << "\n";
    if (resumed.resumed_from > 0 && !o->quiet)
      std::cerr << "quadsun errormap: resumed after " << resumed.resumed_from << " points\n";
    std::cout << ErrorMapStatsJson(m, cal) << "\n";
    return 0;
  };
}

}  // namespace quadsun::cli
