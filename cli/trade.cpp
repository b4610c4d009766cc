// quadsun trade SCENARIO.toml --diameter 0.5:1.5:32 --height 1.5:7.5:32 ... --out trade.h5
// quadsun merge OUT.h5 SHARD.h5...
#include "sim/studies/trade.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "cli/progress.h"
#include "sim/calibration/calibration.h"
#include "sim/calibration/errormap_stream.h"
#include "sim/io/errors.h"
#include "sim/pipeline/sweep_stream.h"
#include "sim/run/merge.h"

namespace quadsun::cli {
Action AddTrade(CLI::App& app) {
  struct Opts {
    std::string scenario, out, csv, plots, shard, algorithm = "poly";
    std::vector<std::string> sets;
    std::string diameter, height, gap, element, usat, noise, psd_length;
    int grid = 101, threads = 0;
    double target = 0.1;
    bool resume = false, quiet = false, gap_gain = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand("trade", "Design trade study over a grid of sensor designs");
  sub->add_option("scenario", o->scenario, "Base scenario TOML (grid attitude set)")->required();
  sub->add_option("--set", o->sets, "Override a scenario key: dotted.key=value (repeatable)");
  sub->add_option("--diameter", o->diameter, "Pinhole diameters [mm]: min:max:n or v1,v2,...");
  sub->add_option("--height", o->height, "Pinhole heights [mm]");
  sub->add_option("--gap", o->gap, "Gap widths [mm]");
  sub->add_option("--element-size", o->element, "Element sizes [mm]");
  sub->add_option("--saturation", o->usat, "Saturation levels U_sat / G (0: off)");
  sub->add_option("--noise", o->noise, "Noise sigma [V] (0: off)");
  sub->add_option("--psd-length", o->psd_length,
                  "PSD resistance lengths L [mm] (a PSD scenario: sensor.detector = psd_*)");
  sub->add_option("--algorithm", o->algorithm, "poly | poly_gap | poly2d | lut")
      ->default_val("poly");
  sub->add_option("--grid", o->grid, "Attitude grid points per axis")->default_val(101);
  sub->add_option("--target-accuracy", o->target, "Accuracy for 'FOV at accuracy' [deg]")
      ->default_val(0.1);
  sub->add_option("--out", o->out, "HDF5 output")->required();
  sub->add_option("--csv", o->csv, "CSV summary");
  sub->add_option("--plots", o->plots, "Folder for PNG heat maps and the Pareto front");
  sub->add_option("--shard", o->shard, "i/N: compute designs q with q % N == i");
  sub->add_flag("--gap-gain", o->gap_gain,
                "Also report the gap-accounting gain (poly vs poly_gap) per design");
  sub->add_flag("--resume", o->resume, "Continue from <out>.partial (designs already finished)");
  sub->add_option("--threads", o->threads, "OpenMP threads across designs (0: default)");
  sub->add_flag("--quiet", o->quiet, "No progress on stderr");
  return [o]() {
    TradeSpec spec;
    if (!o->shard.empty()) ParseShard(o->shard, spec.shard, spec.shards);
    if (o->grid < 3 || o->grid > 2001) throw InputError("--grid must be in [3, 2001]");
    if (!(o->target > 0)) throw InputError("--target-accuracy must be > 0");
    spec.algorithm = AlgorithmNamed(o->algorithm, "--");
    std::vector<std::string> sets = o->sets;
    sets.push_back("attitudes.alpha_x_deg.n=" + std::to_string(o->grid));
    sets.push_back("attitudes.alpha_y_deg.n=" + std::to_string(o->grid));
    const Scenario base = LoadScenario(ShippedScenario(o->scenario), sets);
    if (!base.attitudes.As<GridAttitudes>())
      throw InputError(o->scenario + ": trade studies need attitudes.kind = \"grid\"");
    auto axis = [&](const char* name, const std::string& spec_text, double fallback,
                    const char* option) {
      return spec_text.empty() ? TradeAxis{name, {fallback}}
                               : ParseTradeAxis(name, spec_text, option);
    };
    const auto& S = base.sensor;
    spec.axes = {
        axis("diameter_mm", o->diameter, S.optics.pinhole.diameter_mm, "--diameter"),
        axis("height_mm", o->height, S.optics.pinhole.height_mm, "--height"),
        axis("gap_mm", o->gap, S.layout.gap_mm, "--gap"),
        axis("element_size_mm", o->element, S.layout.element_size_mm, "--element-size"),
        axis("usat_fraction", o->usat,
             S.electronics.saturation.enabled ? S.electronics.saturation.U_sat_V / S.irradiance.G_V
                                              : 0.0,
             "--saturation"),
        axis("noise_V", o->noise, S.electronics.noise.enabled ? S.electronics.noise.sigma_V : 0.0,
             "--noise")};
    if (IsPsd(S.detector.family))  // a quadrant's study keeps its six axes
      spec.axes.push_back(axis("psd_length_mm", o->psd_length, S.detector.psd.resistance_length_mm,
                               "--psd-length"));
    else if (!o->psd_length.empty())
      throw InputError("--psd-length: " + o->scenario +
                       " has a quadrant detector (sensor.detector = \"quadrant\")");
    spec.grid_n = o->grid;
    spec.target_accuracy_deg = o->target;
    spec.gap_gain = o->gap_gain;
    if (spec.NumDesigns() > 10000000) throw InputError("the design grid exceeds 1e7 designs");
    const std::string partial = o->out + ".partial";
    std::vector<DesignResult> done;
    FILE* ck = OpenCheckpoint(partial, TradeRunIdentity(base, spec), o->resume, done);
    const std::atomic<bool>& g_stop = StopOnSignal();
    const auto t0 = std::chrono::steady_clock::now();
    ProgressLine line("quadsun trade", o->quiet);
    PointRate rate("designs", 1, "");
    auto progress = [&](size_t d, size_t total) { line.Stage(rate(d, total)); };
    auto on_design = [&](const DesignResult& d) {
      std::fputs(DesignToLine(d).c_str(), ck);
      std::fflush(ck);
    };
    const TradeResult r = RunTrade(base, spec, o->threads, done, progress, on_design, g_stop);
    std::fclose(ck);
    line.Done();
    if (g_stop.load())  // as the streams stop: exit status 130, the checkpoint kept
      throw Interrupted("trade interrupted; " + std::to_string(r.designs.size()) +
                        " designs kept in " + partial + " (continue with --resume)");
    WriteTradeHdf5(o->out, base, r);
    if (!o->csv.empty()) WriteTradeCsv(o->csv, r);
    if (!o->plots.empty()) WriteTradePlots(o->plots, r);
    std::filesystem::remove(partial);
    size_t invalid = 0;
    for (const auto& d : r.designs) invalid += !d.valid;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!o->quiet)
      std::cerr << "quadsun trade: " << r.designs.size() << " designs (" << invalid
                << " invalid) in " << s << " s -> " << o->out << "\n";
    return 0;
  };
}

Action AddMerge(CLI::App& app) {
  struct Opts {
    std::string out, compression = "gzip", png;
    std::vector<std::string> inputs;
    int threads = 0;
    bool quiet = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand(
      "merge", "Combine the shards of a trade study, a simulation or an error map into one file");
  sub->add_option("out", o->out, "Merged HDF5 output")->required();
  sub->add_option("shards", o->inputs,
                  "Shard files (quadsun trade, simulate or errormap --shard i/N), in any order")
      ->required();
  sub->add_option("--compression", o->compression,
                  "Simulations and error maps: none, gzip (level 1), gzip:N, optional ,shuffle")
      ->default_val("gzip");
  sub->add_option("--threads", o->threads, "OpenMP threads for the compression (0: default)");
  sub->add_option("--png", o->png, "Error maps on a grid: also the merged map's error PNG");
  sub->add_flag("--quiet", o->quiet, "No summary on stderr");
  return [o]() {
    const std::string kind = QuadsunFileKind(o->inputs.at(0));
    const Compression c = Compression::Parse(o->compression);
    if (!o->png.empty() && kind != "errormap")
      throw InputError("--png: only error-map shards have a picture to draw (" + o->inputs[0] +
                       " is a " + kind + " file)");
    if (kind == "trade") {
      MergeTradeFiles(o->inputs, o->out);
    } else if (kind == "errormap") {
      const ErrorMap m = MergeErrorMapShards(o->inputs, o->out, o->threads, c, o->png);
      std::cout << ReadStringDataset(H5::H5File(o->out, H5F_ACC_RDONLY).openGroup("/"),
                                     "stats_json")
                << "\n";
      if (!o->quiet)
        std::cerr << "quadsun merge: error map of " << m.points << " points -> " << o->out << "\n";
    } else {
      const size_t n = MergeSweepShards(o->inputs, o->out, o->threads, c);
      if (!o->quiet) std::cerr << "quadsun merge: " << n << " points -> " << o->out << "\n";
    }
    return 0;
  };
}

}  // namespace quadsun::cli
