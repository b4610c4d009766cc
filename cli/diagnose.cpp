// quadsun diagnose MODEL.toml RECORDING --report DIR
// quadsun conceal NOMINAL.toml --effect NAME [--effect NAME] --out REC.csv|.h5 [--truth T.toml]
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/commands.h"
#include "cli/progress.h"
#include "cli/recording_options.h"
#include "sim/calibration/calibration.h"
#include "sim/diagnosis/diagnosis.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/recording.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"
#include "sim/pipeline/sweep_output.h"
#include "sim/pipeline/sweep_stream.h"

namespace quadsun::cli {

namespace {
std::vector<std::string> SplitList(const std::vector<std::string>& items) {
  std::vector<std::string> out;
  for (const std::string& it : items) {
    std::stringstream ss(it);
    std::string x;
    while (std::getline(ss, x, ','))
      if (!x.empty()) out.push_back(x);
  }
  return out;
}
}  // namespace

Action AddDiagnose(CLI::App& app) {
  struct Opts {
    std::string scenario, recording, report;
    std::vector<std::string> sets, effects;
    DiagnosisOptions d;
    RecordingOptions rec;
    bool quiet = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand(
      "diagnose",
      "Compare a recording with a model: locate the mismatch, name and fit the missing physics");
  sub->add_option("model", o->scenario, "Nominal scenario TOML (what you believe the sensor is)")
      ->required();
  sub->add_option("recording", o->recording,
                  "Recording: CSV t,sun_x,sun_y,sun_z,A,B,C,D (t optional; sun columns optional "
                  "with --truthless) or HDF5")
      ->required();
  sub->add_option("--report", o->report,
                  "Directory for report.json, report.md, figures, "
                  "fitted.toml")
      ->required();
  sub->add_option("--set", o->sets, "Override a scenario key: dotted.key=value (repeatable)");
  AddRecordingOptions(sub, o->rec, SplitRole::kTrain);
  sub->add_flag("--truthless", o->d.truthless,
                "Ignore the sun vectors: fit each sample's direction from its own signals");
  sub->add_flag("--fit-intensity", o->d.fit_intensity,
                "Truthless: also fit a signal scale per sample");
  sub->add_option("--effects", o->effects,
                  "Candidate effects (comma-separated; default: the whole library)");
  sub->add_option("--noise", o->d.noise_sigma_V,
                  "Noise sigma per channel [V] (default: estimated)");
  sub->add_option("--max-effects", o->d.max_effects, "Most effects to add")->default_val(4);
  sub->add_option("--significance", o->d.significance_bic, "delta BIC needed to add an effect")
      ->default_val(10);
  sub->add_option("--threads", o->d.threads, "OpenMP threads (0: default)");
  sub->add_flag("--quiet", o->quiet, "No progress line and no summary on stderr");
  return [o]() {
    // Truthless: the nominal scenario's attitude set is not used (nor its attitude file needed).
    std::vector<std::string> sets = o->sets;
    if (o->d.truthless) sets.push_back("attitudes.kind=grid");
    const Scenario sc = LoadScenario(ShippedScenario(o->scenario), sets);
    const ChannelMap map = o->rec.Map();
    Recording rec = [&] {
      try {
        return ReadRecording(o->recording,
                             {.map = map, .skip_nan_rows = true, .require_sun = !o->d.truthless});
      } catch (const InputError& e) {
        if (o->d.truthless) throw;
        bool without_sun = false;  // telemetry without attitude: say how to diagnose it
        try {
          without_sun = !ReadRecording(o->recording,
                                       {.map = map, .skip_nan_rows = true, .require_sun = false})
                             .has_sun;
        } catch (const InputError&) {
        }
        if (!without_sun) throw;
        throw InputError(std::string(e.what()) +
                         " (no sun vectors: diagnose the recording with --truthless)");
      }
    }();
    SelectRows(rec, o->rec.rows, SplitRole::kTrain);
    o->d.library = SplitList(o->effects);
    o->d.inverted_given = o->rec.invert;
    o->d.selection = o->rec.rows.Describe();
    Diagnosis d = [&] {
      ProgressLine line("quadsun diagnose", o->quiet);
      o->d.progress = [&](const std::string& s) { line.Stage(s); };
      return Diagnose(sc, rec, o->d);
    }();
    WriteDiagnosisReport(o->report, d);
    if (!o->quiet)
      std::cerr << "quadsun diagnose: " << d.verdict << " Report: " << o->report << "/report.md\n"
                << "quadsun diagnose: cost " << DiagnosisCostSummary(d) << "\n";
    return 0;
  };
}

Action AddConceal(CLI::App& app) {
  struct Opts {
    std::string scenario, out, truth;
    std::vector<std::string> sets, effects, truth_sets;
    int threads = 0;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand(
      "conceal", "Write a recording with effects hidden from a nominal model (tests diagnose)");
  sub->add_option("nominal", o->scenario, "Nominal scenario TOML (attitudes, noise, ADC)")
      ->required();
  sub->add_option("--effect", o->effects, "Effect to plant (repeatable or comma-separated)")
      ->required();
  sub->add_option("--set", o->sets, "Override a nominal key: dotted.key=value (repeatable)");
  sub->add_option("--truth-set", o->truth_sets,
                  "Override a key of the true model after planting, e.g. "
                  "effects.saturation.U_sat_V=1.45 (repeatable)");
  sub->add_option("--out", o->out, "Recording to write (.csv or .h5)")->required();
  sub->add_option("--truth", o->truth, "Also write the true scenario (TOML)");
  sub->add_option("--threads", o->threads, "OpenMP threads (0: default)");
  return [o]() {
    const Scenario nominal = LoadScenario(ShippedScenario(o->scenario), o->sets);
    Scenario truth = ConcealEffects(nominal, SplitList(o->effects));
    if (!o->truth_sets.empty())  // re-read the planted model with the overrides applied
      truth = ParseScenario(ScenarioToToml(truth), nominal.source + " (planted)", o->truth_sets);
    // Plausibility: the angles processed with a calibration of the nominal model.
    Scenario clean = nominal;
    clean.sensor.electronics.noise.enabled = false;
    CalibrationSet cal_set = SimulateCalibrationSet(clean, clean.seed, o->threads);
    CalibrationOptions co;
    const Calibration cal = Calibrate(cal_set, Design::Of(nominal.sensor), co);
    // The recording, streamed block by block (bounded memory, the same file as simulate
    // --no-areas); the plausibility error summed in index order as it goes.
    StreamOptions so;
    so.threads = o->threads;
    so.store_areas = false;
    double sum = 0;
    size_t used = 0;
    so.on_block = [&](size_t, const AttitudeSet& b, const SweepResults& r) {
      const Recording recorded = AsRecording(b, r, o->out);
      AddAngleErrors(cal, {recorded.sun, recorded.signals, o->out}, sum, used);
    };
    const StreamSummary written = StreamSimulate(o->out, truth, so);
    if (!o->truth.empty())
      WriteAtomically(o->truth, [&](const std::string& tmp) {
        std::ofstream f(tmp);
        f << "# True model of " << o->out << ": " << o->scenario << " with";
        for (const std::string& e : SplitList(o->effects)) f << " " << e;
        f << " planted (quadsun conceal)\n" << ScenarioToToml(truth);
        if (!f) throw InputError(o->truth + ": cannot write");
      });
    const double err_truth = used ? sum / used : INFINITY;
    std::cerr << "quadsun conceal: " << written.points << " samples -> " << o->out
              << "; processed with the nominal calibration they give a mean angle error of "
              << err_truth << " deg over " << used << " fine samples (plausible angles)\n";
    return 0;
  };
}

}  // namespace quadsun::cli
