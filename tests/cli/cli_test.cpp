// The command line as a user meets it: bad input gets one line naming the problem, exit status 2
// and no output file; good input writes the file.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "geometry/disc_area.h"
#include "geometry/reference.h"
#include "tests/test_utils/geometry_cases.h"

namespace {

namespace fs = std::filesystem;
const std::string kBin = QUADSUN_BINARY;
const std::string kSrc = QUADSUN_SOURCE_DIR;

struct RunResult {
  int status;
  std::string out, err;
};

// `tag` keeps the capture files of tests that ctest runs in parallel apart.
RunResult Quadsun(const std::string& args, const std::string& tag) {
  const fs::path dir = fs::temp_directory_path();
  const std::string o = (dir / ("quadsun_cli_stdout_" + tag)).string();
  const std::string e = (dir / ("quadsun_cli_stderr_" + tag)).string();
  const int raw = std::system((kBin + " " + args + " >" + o + " 2>" + e).c_str());
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(o), slurp(e)};
}

std::string Slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string Temp(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("quadsun_cli_" + name);
  std::ofstream(p) << text;
  return p.string();
}

struct BadCase {
  std::string name, args, expect_in_message;
};
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, OneLineExitTwoNoOutput) {
  const BadCase& c = GetParam();
  const std::string out =
      (fs::temp_directory_path() / ("quadsun_cli_out_" + c.name + ".h5")).string();
  fs::remove(out);
  std::string args = c.args;
  const auto pos = args.find("OUT");
  if (pos != std::string::npos) args.replace(pos, 3, out);
  const RunResult r = Quadsun(args, c.name);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("quadsun: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(c.expect_in_message), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out)) << out;
  EXPECT_FALSE(fs::exists(out + ".tmp"));
}

std::vector<BadCase> Cases() {
  const std::string h4 = kSrc + "/scenarios/horyu4.toml";
  const std::string hdr = "t,sun_x,sun_y,sun_z\n";
  return {
      {"missing_file", "simulate /no/such.toml --out OUT", "/no/such.toml: cannot open file"},
      {"malformed_toml", "simulate " + Temp("bad.toml", "[sensor\n") + " --out OUT", "bad.toml:1:"},
      {"negative_diameter", "simulate " + h4 + " --set sensor.pinhole_diameter_mm=-1 --out OUT",
       "--set sensor.pinhole_diameter_mm=-1: must be finite and > 0"},
      {"pinhole_wider_than_detector",
       "simulate " + h4 + " --set sensor.pinhole_diameter_mm=3.2 --out OUT",
       "must not exceed the detector width"},
      {"zero_height", "simulate " + h4 + " --set sensor.height_mm=0 --out OUT", "sensor.height_mm"},
      {"nan_value", "simulate " + h4 + " --set sensor.gap_mm=nan --out OUT", "must be finite"},
      {"unknown_key", "simulate " + Temp("unk.toml", "[sensor]\nheigth_mm = 3\n") + " --out OUT",
       "unk.toml:2: unknown key 'sensor.heigth_mm'"},
      {"set_without_equals", "simulate " + h4 + " --set sensor.height_mm --out OUT",
       "expected key=value"},
      {"bad_extension", "simulate " + h4 + " --out OUT.txt", "extension must be"},
      {"sun_behind",
       "simulate " + h4 + " --set attitudes.kind=file --set attitudes.path=" +
           Temp("behind.csv", hdr + "0,0,0.1,-0.99498743710662\n") + " --out OUT",
       "behind.csv:2: column 'sun_z': sun behind the sensor"},
      {"attitude_nan",
       "simulate " + h4 + " --set attitudes.kind=file --set attitudes.path=" +
           Temp("nanrow.csv", hdr + "0,nan,0,1\n") + " --out OUT",
       "nanrow.csv:2: column 'sun_x': not finite"},
      {"bad_kind", "simulate " + h4 + " --set attitudes.kind=spiral --out OUT",
       "--set attitudes.kind=spiral: must be one of"},
      {"missing_out", "simulate " + h4, "--out"},
      {"unknown_subcommand", "frobnicate", "frobnicate"},
      {"geometry_negative_diameter", "geometry --spot-x 0 --spot-y 0 --diameter -1",
       "--diameter must be"},
      {"geometry_nan", "geometry --spot-x nan --spot-y 0 --diameter 1", "must be finite"},
      {"calibrate_missing_out", "calibrate " + h4, "--out"},
      {"calibrate_bad_algorithm", "calibrate " + h4 + " --algorithm spline --out OUT",
       "algorithm must be one of"},
      {"calibrate_missing_column",
       "calibrate " + h4 + " --recording " + Temp("nocol.csv", hdr + "0,0,0,1\n") + " --out OUT",
       "nocol.csv:1: missing column 'A'"},
      {"calibrate_all_dark",
       "calibrate " + h4 + " --recording " +
           Temp("dark.csv", "t,sun_x,sun_y,sun_z,A,B,C,D\n0,0,0,1,0,0,0,0\n1,0,0,1,0,0,0,0\n") +
           " --out OUT",
       "all samples are dark"},
      {"calibrate_too_few",
       "calibrate " + h4 +
           " --set attitudes.alpha_x_deg.n=2 --set attitudes.alpha_y_deg.n=2 --out OUT",
       "too few calibration points"},
      {"calibrate_bad_channels",
       "calibrate " + h4 + " --recording " + kSrc +
           "/tests/data/recordings/dev_null/recording.csv --channels A=B --out OUT",
       "--channels 'A=B'"},
      {"errormap_other_design",
       "errormap " + h4 + " --set sensor.height_mm=6.76 --calibration " +
           Temp("cal.toml",
                "[calibration]\nalgorithm = \"poly\"\n[design]\nelement_size_mm = 1.45\n"
                "gap_mm = 0.1\npinhole_diameter_mm = 1.0\nheight_mm = 3.16\n"
                "[poly]\norder = 1\ncoefficients = [0.4]\n") +
           " --out OUT --png none",
       "calibration made for another sensor design: height_mm 3.16 vs scenario 6.76"},
      {"errormap_not_a_calibration",
       "errormap " + h4 + " --calibration " + h4 + " --out OUT --png none",
       "not a calibration file"},
      {"errormap_png_needs_grid", "errormap " + h4 + " --set attitudes.kind=cone --out OUT",
       "PNG maps need"},
      {"errormap_bad_radius", "errormap " + h4 + " --radius -1 --out OUT",
       "--radius and --threshold must be > 0"},
      {"trade_bad_range", "trade " + h4 + " --diameter 1:x:4 --out OUT",
       "--diameter '1:x:4': 'x' is not a number"},
      {"trade_bad_shard", "trade " + h4 + " --shard 3/2 --out OUT",
       "--shard '3/2': expected i/N with 0 <= i < N"},
      {"trade_needs_grid", "trade " + h4 + " --set attitudes.kind=cone --out OUT",
       "trade studies need attitudes.kind"},
      {"merge_missing_shard", "merge OUT /no/such/shard.h5", "/no/such/shard.h5"},
      {"simulate_bad_shard", "simulate " + h4 + " --shard 2/2 --out OUT.h5",
       "--shard '2/2': expected i/N with 0 <= i < N"},
      {"simulate_empty_shard", "simulate " + h4 + " --shard 0/5 --out OUT.h5",
       "shard 0 is empty: the 3721 points make 1 chunks of 16384; use at most 1 shards"},
      {"simulate_shard_csv", "simulate " + h4 + " --shard 0/1 --out OUT.csv",
       "--shard and --resume need an HDF5 output"},
      {"errormap_shard_needs_calibration", "errormap " + h4 + " --shard 0/2 --png none --out OUT",
       "--shard needs --calibration"},
      {"errormap_bad_compression", "errormap " + h4 + " --compression lzf --out OUT",
       "--compression 'lzf': expected none, gzip"},
      {"merge_not_a_shard", "merge OUT " + kSrc + "/tests/bad_inputs/rec_missing_dataset.h5",
       "rec_missing_dataset.h5: not a file of quadsun simulate, errormap or trade"},
      {"geometry_negative_gap", "geometry --spot-x 0 --spot-y 0 --diameter 1 --gap -0.1",
       "--gap must be"},
  };
}

INSTANTIATE_TEST_SUITE_P(Cli, BadInput, ::testing::ValuesIn(Cases()),
                         [](const auto& info) { return info.param.name; });

TEST(Cli, SimulateWritesHdf5AndCsv) {
  for (const char* ext : {".h5", ".csv"}) {
    const std::string out =
        (fs::temp_directory_path() / (std::string("quadsun_cli_ok") + ext)).string();
    fs::remove(out);
    const RunResult r = Quadsun(
        "simulate " + kSrc + "/scenarios/horyu4.toml --set attitudes.alpha_x_deg.n=11 --out " + out,
        ext + 1);
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(fs::exists(out));
    EXPECT_GT(fs::file_size(out), 1000u);
  }
}

TEST(Cli, CalibrateThenErrormapWritesMapsAndStatistics) {
  const fs::path dir = fs::temp_directory_path();
  const std::string cal =
                        (dir / "quadsun_cli_calibrated_ok.toml").string(),  // not Temp("cal.toml")
      h5 = (dir / "quadsun_cli_map.h5").string(), png = (dir / "quadsun_cli_map.png").string();
  for (const auto& f : {cal, h5, png}) fs::remove(f);
  const std::string h4 = kSrc + "/scenarios/horyu4.toml";
  RunResult r = Quadsun("calibrate " + h4 + " --algorithm poly_gap --out " + cal, "calibrate_ok");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("condition number"), std::string::npos) << r.err;
  r = Quadsun("errormap " + h4 + " --calibration " + cal + " --out " + h5 + " --png " + png +
                  " --maps ratios",
              "errormap_ok");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["algorithm"], "poly_gap");
  EXPECT_GT(j["fine_fov"]["n"].get<int>(), 500);
  EXPECT_LT(j["within_radius"]["mean_deg"].get<double>(), 0.1);
  std::ifstream in(png, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  EXPECT_TRUE(fs::exists((dir / "quadsun_cli_map_x0.png").string()));
  EXPECT_TRUE(fs::exists(h5));
}

TEST(Cli, CalibrateFromARecordingWithTheChannelMap) {
  const std::string cal = (fs::temp_directory_path() / "quadsun_cli_rec_cal.toml").string();
  fs::remove(cal);
  const RunResult r = Quadsun(
      "calibrate " + kSrc + "/scenarios/horyu4.toml --recording " + kSrc +
          "/tests/data/recordings/dev_null/recording.csv --channels A=A,B=B,C=C,D=D --out " + cal,
      "calibrate_rec");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(cal));
}

TEST(Cli, TestVectorsAreByteIdenticalWhenRegenerated) {
  const fs::path a = fs::temp_directory_path() / "quadsun_tv_a",
                 b = fs::temp_directory_path() / "quadsun_tv_b";
  const std::string h4 = kSrc + "/scenarios/horyu4.toml";
  ASSERT_EQ(Quadsun("testvectors " + h4 + " --out-dir " + a.string(), "tv_a").status, 0);
  std::system("sleep 1.1");  // a timestamp stored anywhere would now differ
  ASSERT_EQ(Quadsun("testvectors " + h4 + " --out-dir " + b.string(), "tv_b").status, 0);
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  for (const char* f : {"test_vectors.csv", "test_vectors.h5", "test_vectors.h"}) {
    const std::string x = slurp(a / f), y = slurp(b / f);
    EXPECT_GT(x.size(), 1000u) << f;
    EXPECT_TRUE(x == y) << f << " differs between runs";
  }
}

// Shards of simulate and errormap merged in any order are the unsharded run's file: h5diff
// (hdf5-tools) finds no difference in any dataset or attribute; merge prints the map's statistics,
// the unsharded run's exactly, and draws its PNG.
TEST(Cli, ShardsMergeIntoTheUnshardedFile) {
  const fs::path d = fs::temp_directory_path() / "quadsun_cli_shards";
  fs::create_directories(d);
  const std::string base = kSrc +
                           "/scenarios/horyu4.toml --set attitudes.alpha_x_deg.n=230 --set "
                           "attitudes.alpha_y_deg.n=200 --quiet ";
  setenv("SOURCE_DATE_EPOCH", "1700000000", 1);
  const std::string cal = (d / "cal.toml").string();
  ASSERT_EQ(Quadsun("calibrate " + kSrc + "/scenarios/horyu4.toml --out " + cal, "sh_cal").status,
            0);
  for (const std::string cmd : {"simulate", "errormap"}) {
    const std::string args =
        cmd + " " + base + (cmd == "errormap" ? "--calibration " + cal + " " : "");
    const std::string no_png = cmd == "errormap" ? "--png none " : "";
    const std::string whole = (d / (cmd + "_whole.h5")).string();
    const std::string whole_png = (d / "whole.png").string(),
                      merged_png = (d / "merged.png").string();
    const RunResult w =
        Quadsun(args + (cmd == "errormap" ? "--png " + whole_png + " " : "") + "--out " + whole,
                "sh_" + cmd);
    ASSERT_EQ(w.status, 0) << w.err;
    std::string parts;
    for (int i : {2, 0, 1}) {
      const std::string p = (d / (cmd + "_" + std::to_string(i) + ".h5")).string();
      const RunResult r =
          Quadsun(args + no_png + "--shard " + std::to_string(i) + "/3 --out " + p, "sh_" + cmd);
      ASSERT_EQ(r.status, 0) << r.err;
      parts += " " + p;
    }
    const std::string merged = (d / (cmd + "_merged.h5")).string();
    const RunResult m =
        Quadsun("merge " + merged + parts + (cmd == "errormap" ? " --png " + merged_png : ""),
                "sh_merge_" + cmd);
    ASSERT_EQ(m.status, 0) << m.err;
    if (cmd == "errormap") {  // the merged map's picture is the unsharded run's, byte for byte
      EXPECT_FALSE(Slurp(whole_png).empty());
      EXPECT_EQ(Slurp(merged_png), Slurp(whole_png));
    }
    EXPECT_EQ(std::system(("h5diff " + whole + " " + merged + " >/dev/null").c_str()), 0)
        << cmd << ": the merged file differs from the unsharded one";
    if (cmd == "errormap") {
      EXPECT_EQ(m.out, w.out);  // the statistics JSON
    } else {                    // a simulation has no picture to draw
      const RunResult bad =
          Quadsun("merge " + (d / "bad.h5").string() + parts + " --png " + (d / "bad.png").string(),
                  "sh_merge_bad");
      EXPECT_EQ(bad.status, 2);
      EXPECT_NE(bad.err.find("--png: only error-map shards have a picture"), std::string::npos)
          << bad.err;
      EXPECT_FALSE(fs::exists(d / "bad.h5"));
    }
  }
  unsetenv("SOURCE_DATE_EPOCH");
  fs::remove_all(d);
}

TEST(Cli, GeometryPrintsJsonThatSumsToTheSpot) {
  const RunResult r =
      Quadsun("geometry --spot-x 0.1 --spot-y -0.2 --diameter 1.0 --element-size 1.45 --gap 0.1",
              "geometry");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\"elements\""), std::string::npos);
  EXPECT_NE(r.out.find("\"ABCD\""), std::string::npos);
  EXPECT_NE(r.out.find("\"spot_area\": 0.7853981633974483"), std::string::npos) << r.out;
}

TEST(Cli, GeometryMatchesHighPrecisionReferenceOnAdversarialCases) {
  for (const auto& c : quadsun::test::AdversarialDiscCases()) {
    std::ostringstream args;
    args << std::setprecision(17) << "geometry --spot-x " << c.cx << " --spot-y " << c.cy
         << " --diameter " << 2 * c.r << " --element-size " << c.layout.element_size_mm << " --gap "
         << c.layout.gap_mm;
    const RunResult r = Quadsun(args.str(), "geometry_adversarial");
    ASSERT_EQ(r.status, 0) << c.regime << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    const quadsun::SpotPieces ref =
        quadsun::ReferencePieces(quadsun::DiscSpot{c.cx, c.cy, c.r}, c.layout);
    const double tol = quadsun::test::kAreaRelTol * quadsun::DiscArea(c.r);
    const char* el[4] = {"A", "B", "C", "D"};
    const char* gp[5] = {"AB", "BC", "CD", "DA", "ABCD"};
    for (int i = 0; i < 4; ++i)
      EXPECT_NEAR(j["elements"][el[i]].get<double>(), ref.area_mm2[i], tol) << c.regime;
    for (int i = 0; i < 5; ++i)
      EXPECT_NEAR(j["gaps"][gp[i]].get<double>(), ref.area_mm2[4 + i], tol) << c.regime;
    EXPECT_NEAR(j["outside"].get<double>(), ref.area_mm2[9], tol) << c.regime;
  }
}

}  // namespace

TEST(Cli, ConcealThenDiagnoseWritesTheReportAndARunnableFittedModel) {
  const std::string grid = kSrc + "/scenarios/diagnosis/grid.toml";
  const fs::path dir = fs::temp_directory_path() / "quadsun_cli_diagnose";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string rec = (dir / "rec.csv").string(), truth = (dir / "truth.toml").string();
  const std::string small = " --set attitudes.alpha_x_deg.n=21 --set attitudes.alpha_y_deg.n=21";
  RunResult r = Quadsun(
      "conceal " + grid + small + " --effect detector_offset --out " + rec + " --truth " + truth,
      "conceal");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("plausible"), std::string::npos) << r.err;
  const std::string report = (dir / "report").string();
  r = Quadsun("diagnose " + grid + " " + rec + " --report " + report, "diagnose");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f :
       {"report.json", "report.md", "fitted.toml", "residuals_before.png", "residuals_after.png"})
    EXPECT_TRUE(fs::exists(report + "/" + f)) << f;
  std::ifstream in(report + "/report.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* key : {"noise_sigma", "baseline", "effects", "ambiguous", "regions", "final",
                          "samples_used", "samples_skipped"})
    EXPECT_TRUE(j.contains(key)) << key;
  ASSERT_EQ(j["effects"].size(), 1u);
  EXPECT_EQ(j["effects"][0]["name"], "detector_offset");
  EXPECT_NEAR(j["effects"][0]["parameters"]["effects.detector_offset.dx_mm"].get<double>(), 0.03,
              0.003);
  EXPECT_TRUE(j["baseline"].contains("rms") && j["baseline"].contains("chi2_dof"));
  // `simulate` accepts the fitted model and runs it over the recording's sun vectors.
  const std::string sim = (dir / "fitted.h5").string();
  r = Quadsun("simulate " + report + "/fitted.toml --out " + sim, "fitted");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(sim));
}

// In-orbit telemetry t,A,B,C,D: truthless mode needs no sun columns, and the nominal scenario's
// attitude file need not exist; the same file in truth mode is refused with a hint.
TEST(Cli, TruthlessDiagnoseReadsTelemetryWithoutSunColumns) {
  const fs::path dir = fs::temp_directory_path() / "quadsun_cli_truthless";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string orbit = kSrc + "/scenarios/diagnosis/orbit.toml";
  const std::string rec = (dir / "orbit.csv").string();
  RunResult r =
      Quadsun("simulate " + orbit + " --set attitudes.duration_s=200 --out " + rec, "sim");
  ASSERT_EQ(r.status, 0) << r.err;
  // Keep t and the four channels only.
  std::ifstream in(rec);
  std::string header, line;
  while (std::getline(in, header) && header.rfind("#", 0) == 0) {  // comment lines first
  }
  std::vector<std::string> cols;
  for (std::stringstream hs(header); std::getline(hs, line, ',');) cols.push_back(line);
  const std::string tel = (dir / "telemetry.csv").string();
  std::ofstream out(tel);
  out << "t,A,B,C,D\n";
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    for (std::stringstream ls(line); std::getline(ls, header, ',');) f.push_back(header);
    std::string row;
    for (const char* want : {"t", "A", "B", "C", "D"})
      for (size_t c = 0; c < cols.size(); ++c)
        if (cols[c] == want) row += (row.empty() ? "" : ",") + f[c];
    out << row << "\n";
  }
  out.close();
  // A nominal whose attitude set is a file that does not exist: not needed without truth.
  const std::string nominal = (dir / "nominal.toml").string();
  {
    std::ifstream src(orbit);
    std::stringstream ss;
    ss << src.rdbuf();
    std::ofstream(nominal) << ss.str();
  }
  const std::string sets =
      " --set attitudes.kind=file --set attitudes.path=" + (dir / "missing.csv").string();
  const std::string report = (dir / "report").string();
  r = Quadsun("diagnose " + nominal + " " + tel + " --truthless --report " + report + sets,
              "truthless");
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream j(report + "/report.json");
  const nlohmann::json rj = nlohmann::json::parse(j);
  EXPECT_TRUE(rj["truthless"].get<bool>());
  EXPECT_TRUE(rj["explained"].get<bool>()) << rj["verdict"];
  r = Quadsun("diagnose " + orbit + " " + tel + " --report " + (dir / "r2").string(), "truth");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--truthless"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "r2" / "report.json"));
}

TEST(Cli, TradePlotsWriteAHeatMapPerComputedMetricAndTheParetoFront) {
  // Without --gap-gain the gap_gain metric is NaN everywhere: it gets no map (it used to make
  // gnuplot fail and the whole command exit 2).
  const fs::path dir = fs::temp_directory_path() / "quadsun_cli_trade_plots";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const RunResult r = Quadsun("trade " + kSrc +
                                  "/scenarios/horyu4.toml --grid 31 --diameter 0.8:1.2:3 --height "
                                  "2:4:3 --quiet --out " +
                                  (dir / "t.h5").string() + " --plots " + (dir / "plots").string(),
                              "trade_plots");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f : {"mean_error_deg.png", "fine_fov_deg.png", "pareto.png"})
    EXPECT_TRUE(fs::exists(dir / "plots" / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "plots" / "gap_gain.png"));
  for (const auto& f : fs::directory_iterator(dir / "plots"))
    EXPECT_EQ(f.path().extension(), ".png") << f.path();  // no scripts or data left behind
}
