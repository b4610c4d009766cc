// quadsun process CAL.toml RECORDING --out angles.csv|.h5 [--channels ...] [--invert --reference-V V]
// [--where EXPR] [--split even-odd:COLUMN] [--png errors.png]: a calibration applied to a recording.
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "cli/progress.h"
#include "cli/recording_options.h"
#include "sim/calibration/calibration.h"
#include "sim/calibration/process_recording.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"

namespace quadsun::cli {

Action AddProcess(CLI::App& app) {
  struct Opts {
    std::string calibration, recording, out, png;
    RecordingOptions rec;
    double radius = 5.0, threshold = 0.1;
    int threads = 0;
    bool quiet = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand(
      "process",
      "Run a calibration's flight algorithm on a recording: angles per sample, and the angle "
      "error with statistics when the recording has sun vectors");
  sub->add_option("calibration", o->calibration, "Calibration file (quadsun calibrate)")
      ->required();
  sub->add_option("recording", o->recording,
                  "Recording: CSV or HDF5 with A..D (sun_x, sun_y, sun_z optional: the truth)")
      ->required();
  sub->add_option("--out", o->out, "Per-sample angles (and errors): .csv or .h5")->required();
  sub->add_option("--png", o->png,
                  "PNG of the error over the field (against the angle for a line scan)");
  sub->add_option("--radius", o->radius, "Statistics within this off-axis angle [deg]")
      ->default_val(5.0);
  sub->add_option("--threshold", o->threshold, "Accuracy threshold for 'FOV at accuracy' [deg]")
      ->default_val(0.1);
  sub->add_option("--threads", o->threads, "OpenMP threads (0: default)");
  sub->add_flag("--quiet", o->quiet, "No progress line on stderr");
  AddRecordingOptions(sub, o->rec, SplitRole::kTest);
  return [o]() {
    ProgressLine line("quadsun process", o->quiet);
    const Calibration cal = ReadCalibration(o->calibration);
    line.Stage("reading " + o->recording);
    Recording rec = ReadRecording(o->recording, {.map = o->rec.Map(), .require_sun = false});
    SelectRows(rec, o->rec.rows, SplitRole::kTest);
    if (!o->png.empty() && !rec.has_sun)
      throw InputError(o->recording +
                       ": --png needs sun vectors (sun_x, sun_y, sun_z) in the recording");
    line.Stage("processing " + std::to_string(rec.signals.size()) + " samples");
    const ProcessedRecording p = ProcessRecording(cal, rec, o->radius, o->threshold, o->threads);
    WriteProcessed(o->out, p, cal, rec);
    if (!o->png.empty())
      WriteProcessedPng(o->png, p, rec,
                        o->recording + ": angle error, " + AlgorithmName(cal.algorithm));
    line.Done();
    std::cout << ProcessedStatsJson(p, cal, rec) << "\n";
    return 0;
  };
}

}  // namespace quadsun::cli
