// quadsun simulate SCENARIO.toml [--set key=value ...] --out FILE.h5|FILE.csv
#include <chrono>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/commands.h"
#include "cli/progress.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/pipeline/scenario.h"
#include "sim/pipeline/sweep.h"
#include "sim/pipeline/sweep_output.h"
#include "sim/pipeline/sweep_stream.h"
#include "sim/run/resources.h"

namespace quadsun::cli {

Action AddSimulate(CLI::App& app) {
  struct Opts {
    std::string scenario, out, compression = "gzip", shard, precision = "float64";
    std::vector<std::string> sets;
    int threads = 0;
    bool no_areas = false, quiet = false, force = false, resume = false;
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
  sub->add_option("--compression", o->compression,
                  "HDF5 compression: none, gzip (level 1), gzip:N (level 1-9), each gzip with an "
                  "optional ,shuffle")
      ->default_val("gzip");
  sub->add_option("--precision", o->precision,
                  "float64 | float32: the type of the areas, ideal, signals and spot_centre "
                  "columns (HDF5; float32 halves them, ~7 significant digits)")
      ->default_val("float64");
  sub->add_flag("--force", o->force,
                "Run even when the estimated memory, output size or point count exceeds the limit");
  sub->add_option("--shard", o->shard,
                  "i/N: simulate only shard i of N (chunk-aligned point ranges; HDF5; combine "
                  "the N files with quadsun merge)");
  sub->add_flag("--resume", o->resume,
                "Continue an interrupted run from the last block it finished (<out>.tmp; HDF5)");
  return [o]() {
    const bool h5 = IsHdf5Path(o->out);
    const bool csv = o->out.size() >= 4 && o->out.compare(o->out.size() - 4, 4, ".csv") == 0;
    if (!h5 && !csv)
      throw InputError("--out '" + o->out + "': extension must be .h5, .hdf5 or .csv");
    const Precision precision = ParsePrecision(o->precision);
    if (csv && precision != Precision::kFloat64)
      throw InputError("--precision " + o->precision + " is for HDF5 files (a CSV is text)");
    const Scenario sc = LoadScenario(ShippedScenario(o->scenario), o->sets);
    const auto t0 = std::chrono::steady_clock::now();
    ProgressLine line("quadsun simulate", o->quiet);
    // Refused before anything is generated when it cannot be done (sim/run/resources.h).
    const SweepEstimate est =
        EstimateSweep(sc.attitudes, ShardPoints(AttitudeCount(sc.attitudes), o->shard),
                      SweepJob::kSimulate, !o->no_areas, o->out);
    CheckSweepResources(est, o->out, o->force);
    line.Stage(BlockwiseAttitudes(sc.attitudes) ? "estimated " + est.Summary() : "attitudes");
    StreamOptions so;
    so.threads = o->threads;
    so.store_areas = !o->no_areas;
    so.compression = Compression::Parse(o->compression);
    so.precision = precision;
    so.shard = o->shard;
    so.resume = o->resume;
    so.stop = &StopOnSignal();
    PointRate rate;
    so.progress = [&](size_t done, size_t total) { line.Stage(rate(done, total)); };
    const StreamSummary sum = StreamSimulate(o->out, sc, so);
    line.Done();
    if (!sum.resume.restarted.empty())
      std::cerr << "quadsun simulate: " << sum.resume.restarted << "\n";
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!o->quiet) {
      std::cerr << "quadsun simulate: " << sum.points << " points";
      if (sum.shard.Sharded())
        std::cerr << " (shard " << sum.shard.shard << "/" << sum.shard.shards << ": points "
                  << sum.shard.first << " to " << sum.shard.first + sum.shard.count - 1 << " of "
                  << sum.shard.total << ")";
      std::cerr << " (" << sum.fine << " fine, " << sum.saturated << " saturated) in " << sec
                << " s";
      if (sum.resume.resumed_from)
        std::cerr << ", resumed after " << sum.resume.resumed_from << " points";
      std::cerr << " -> " << o->out << "\n";
    }
    return 0;
  };
}

}  // namespace quadsun::cli
