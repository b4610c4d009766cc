// quadsun simulate SCENARIO.toml [--set key=value ...] --out FILE.h5|FILE.csv
#include <chrono>
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "cli/progress.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/resources.h"
#include "sim/scenario.h"
#include "sim/sweep.h"
#include "sim/sweep_output.h"

namespace quadsun::cli {

Action AddSimulate(CLI::App& app) {
  struct Opts {
    std::string scenario, out;
    std::vector<std::string> sets;
    int threads = 0;
    bool no_areas = false, quiet = false, force = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub =
      app.add_subcommand("simulate", "Run the forward model over a scenario's attitude set");
  sub->add_option("scenario", o->scenario, "Scenario TOML file")->required();
  sub->add_option("--set", o->sets, "Override a scenario key: dotted.key=value (repeatable)");
  sub->add_option("--out", o->out, "Output file: .h5 (HDF5) or .csv")->required();
  sub->add_option("--threads", o->threads, "OpenMP threads (0: default)");
  sub->add_flag("--no-areas", o->no_areas, "Do not store the per-point piece areas");
  sub->add_flag("--quiet", o->quiet, "No summary on stderr");
  sub->add_flag("--force", o->force,
                "Run even when the estimated memory, output size or point count exceeds the limit");
  return [o]() {
    const bool h5 = IsHdf5Path(o->out);
    const bool csv = o->out.size() >= 4 && o->out.compare(o->out.size() - 4, 4, ".csv") == 0;
    if (!h5 && !csv)
      throw InputError("--out '" + o->out + "': extension must be .h5, .hdf5 or .csv");
    const Scenario sc = LoadScenario(o->scenario, o->sets);
    const auto t0 = std::chrono::steady_clock::now();
    ProgressLine line("quadsun simulate", o->quiet);
    // Refused before anything is generated when it cannot be done (sim/resources.h).
    CheckSweepResources(
        EstimateSweep(AttitudeCount(sc.attitudes), SweepJob::kSimulate, !o->no_areas, o->out),
        o->out, o->force);
    line.Stage("attitudes");
    const AttitudeSet set = GenerateAttitudes(sc.attitudes);
    if (set.Size() == 0) throw InputError(o->scenario + ": the attitude set is empty");
    const SweepEstimate est =
        EstimateSweep(double(set.Size()), SweepJob::kSimulate, !o->no_areas, o->out);
    CheckSweepResources(est, o->out, o->force);
    line.Stage("forward model and output: " + est.Summary());
    const SweepResults r = RunSweep(sc.sensor, set, sc.seed, o->threads, !o->no_areas);
    line.Stage("writing " + o->out);
    if (h5)
      WriteHdf5(o->out, sc, set, r);
    else
      WriteCsv(o->out, sc, set, r);
    line.Done();
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!o->quiet) {
      size_t fine = 0, sat = 0;
      for (size_t k = 0; k < r.n; ++k) {
        fine += (r.status[k] & (kStatusCoarse | kStatusInvalidSun)) == 0;
        sat += (r.status[k] & kStatusSaturated) != 0;
      }
      std::cerr << "quadsun simulate: " << r.n << " points (" << fine << " fine, " << sat
                << " saturated) in " << sec << " s -> " << o->out << "\n";
    }
    return 0;
  };
}

}  // namespace quadsun::cli
