// The streamed error map (sim/calibration/errormap_stream.h) against the map in memory
// (ComputeErrorMap): every column and every statistic bit for bit, whatever the block size,
// thread count, shard split or interruption; the streamed statistics (streamed_stats.h) against
// ComputeStats on sets large and narrow enough to need several selection passes.
#include "sim/calibration/errormap_stream.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "sim/calibration/calibration.h"
#include "sim/calibration/streamed_stats.h"
#include "sim/io/errors.h"

namespace quadsun {
namespace {

const std::string kScenarios = QUADSUN_SOURCE_DIR "/scenarios/";
namespace fs = std::filesystem;

std::string Temp(const std::string& name) {
  return (fs::temp_directory_path() / ("quadsun_emstream_" + std::to_string(getpid()) + "_" + name))
      .string();
}

template <class T>
std::vector<T> Read(const std::string& path, const std::string& name, const H5::PredType& t) {
  H5::H5File f(path, H5F_ACC_RDONLY);
  H5::DataSet ds = f.openDataSet(name);
  std::vector<T> v(ds.getSpace().getSimpleExtentNpoints());
  ds.read(v.data(), t);
  return v;
}

// Bitwise equality, NaN equal to NaN.
bool Same(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k)
    if (!(a[k] == b[k] || (std::isnan(a[k]) && std::isnan(b[k])))) return false;
  return true;
}
bool SameStats(const ErrorStats& a, const ErrorStats& b) {
  return a.n == b.n && a.failed == b.failed &&
         Same({a.mean, a.rms, a.max, a.p95, a.p997}, {b.mean, b.rms, b.max, b.p95, b.p997});
}

void ExpectFileIsTheMap(const std::string& path, const ErrorMap& m) {
  // A grid's angles are its axis values (point k = j n0 + i), within 1e-12 deg of the sun
  // vector's; any other set's are the sun vector's.
  std::vector<double> ax, ay;
  const size_t n0 = m.set.axis0.size();
  const bool grid = m.set.axis0_name == "alpha_x_deg" && n0 > 0;
  for (size_t k = 0; k < m.set.Size(); ++k) {
    ax.push_back(grid ? m.set.axis0[k % n0] : AlphaX_deg(m.set.sun[k]));
    ay.push_back(grid ? m.set.axis1[k / n0] : AlphaY_deg(m.set.sun[k]));
    EXPECT_NEAR(ax.back(), AlphaX_deg(m.set.sun[k]), 1e-12);
    EXPECT_NEAR(ay.back(), AlphaY_deg(m.set.sun[k]), 1e-12);
  }
  using P = H5::PredType;
  auto d = [&](const char* n) { return Read<double>(path, n, P::NATIVE_DOUBLE); };
  EXPECT_TRUE(Same(d("alpha_x"), ax));
  EXPECT_TRUE(Same(d("alpha_y"), ay));
  EXPECT_TRUE(Same(d("error"), {m.error_deg.begin(), m.error_deg.end()}));
  EXPECT_TRUE(Same(d("estimate_alpha_x"), {m.est_alpha_x.begin(), m.est_alpha_x.end()}));
  EXPECT_TRUE(Same(d("estimate_alpha_y"), {m.est_alpha_y.begin(), m.est_alpha_y.end()}));
  EXPECT_TRUE(Read<uint32_t>(path, "flags", P::NATIVE_UINT32) ==
              std::vector<uint32_t>(m.est_flags.begin(), m.est_flags.end()));
  EXPECT_TRUE(Read<uint32_t>(path, "status", P::NATIVE_UINT32) ==
              std::vector<uint32_t>(m.sweep.status.begin(), m.sweep.status.end()));
  EXPECT_TRUE(Read<uint8_t>(path, "fine", P::NATIVE_UINT8) ==
              std::vector<uint8_t>(m.fine.begin(), m.fine.end()));
}

void ExpectSameStatistics(const ErrorMap& got, const ErrorMap& want) {
  EXPECT_TRUE(SameStats(got.fine_stats, want.fine_stats));
  EXPECT_TRUE(SameStats(got.radius_stats, want.radius_stats));
  EXPECT_EQ(got.fov_at_accuracy_deg, want.fov_at_accuracy_deg);
  EXPECT_EQ(got.points, want.points);
}

// The preview of a grid kept whole (what the PNGs draw): the map's errors, fine flags, signals.
void ExpectPreviewIsTheMap(const ErrorMap& got, const ErrorMap& want) {
  EXPECT_TRUE(Same({got.error_deg.begin(), got.error_deg.end()},
                   {want.error_deg.begin(), want.error_deg.end()}));
  EXPECT_TRUE(std::vector<uint8_t>(got.fine.begin(), got.fine.end()) ==
              std::vector<uint8_t>(want.fine.begin(), want.fine.end()));
  EXPECT_TRUE(Same({got.sweep.signals_V.begin(), got.sweep.signals_V.end()},
                   {want.sweep.signals_V.begin(), want.sweep.signals_V.end()}));
  EXPECT_EQ(got.set.axis0, want.set.axis0);
  EXPECT_EQ(got.set.axis1, want.set.axis1);
}

class MapStream : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("SOURCE_DATE_EPOCH", "1700000000", 1);
    sc_ = LoadScenario(kScenarios + "horyu4.toml",
                       {"attitudes.alpha_x_deg.n=230", "attitudes.alpha_y_deg.n=190"});
    cal_ = Calibrate(SimulateCalibrationSet(sc_, sc_.seed + 1, 2), Design::Of(sc_.sensor),
                     CalibrationOptions{});
    want_ = ComputeErrorMap(sc_, cal_, 5.0, 0.1, 2);  // 43 700 points: three chunks
  }
  Scenario sc_;
  Calibration cal_;
  ErrorMap want_;
};

TEST_F(MapStream, ColumnsStatisticsAndPreviewEqualTheMapInMemory) {
  for (int threads : {1, 2})
    for (size_t block : {size_t{16384}, size_t{1} << 18}) {
      ErrorMapStreamOptions o;
      o.threads = threads;
      o.block_points = block;
      const std::string path = Temp("map.h5");
      const ErrorMap got = StreamErrorMap(path, sc_, cal_, o);
      ExpectFileIsTheMap(path, want_);
      ExpectSameStatistics(got, want_);
      // A grid within preview_max per axis is kept whole: the PNG's arrays are the map's.
      ExpectPreviewIsTheMap(got, want_);
      fs::remove(path);
    }
  // A preview of at most 100 points per axis: every third column, every second row.
  ErrorMapStreamOptions o;
  o.preview_max = 100;
  const ErrorMap small = StreamErrorMap(Temp("map.h5"), sc_, cal_, o);
  fs::remove(Temp("map.h5"));
  ASSERT_EQ(small.set.axis0.size(), 77u);  // ceil(230 / 3)
  ASSERT_EQ(small.set.axis1.size(), 95u);  // ceil(190 / 2)
  for (size_t j = 0; j < 95; j += 13)
    for (size_t i = 0; i < 77; i += 7) {
      const size_t p = j * 77 + i, k = (2 * j) * 230 + 3 * i;
      EXPECT_TRUE(Same({small.error_deg[p]}, {want_.error_deg[k]})) << i << " " << j;
      EXPECT_EQ(small.fine[p], want_.fine[k]);
    }
}

TEST_F(MapStream, ShardsMergeAndAResumedRunEqualTheWholeMap) {
  std::vector<std::string> parts;
  for (int i = 0; i < 3; ++i) {
    ErrorMapStreamOptions o;
    o.shard = std::to_string(i) + "/3";
    parts.push_back(Temp("part" + std::to_string(i) + ".h5"));
    const ErrorMap part = StreamErrorMap(parts.back(), sc_, cal_, o);
    EXPECT_EQ(part.shard, o.shard);
    EXPECT_LT(part.points, want_.points);
  }
  const std::string merged = Temp("merged.h5");
  const ErrorMap m = MergeErrorMapShards({parts[1], parts[2], parts[0]}, merged, 2, Compression{});
  ExpectFileIsTheMap(merged, want_);
  ExpectSameStatistics(m, want_);
  for (const auto& p : parts) fs::remove(p);
  fs::remove(merged);

  const std::string path = Temp("resumed.h5");
  std::atomic<bool> stop{true};
  ErrorMapStreamOptions o;
  o.block_points = 16384;
  o.stop = &stop;
  EXPECT_THROW(StreamErrorMap(path, sc_, cal_, o), Interrupted);
  ASSERT_TRUE(fs::exists(path + ".tmp"));
  o.stop = nullptr;
  o.resume = true;
  Calibration other = cal_;
  other.lit_threshold_V *= 1.5;
  EXPECT_THROW(StreamErrorMap(path, sc_, other, o), InputError);  // another calibration
  EXPECT_TRUE(fs::exists(path + ".tmp"));
  ResumeInfo info;
  const ErrorMap got = StreamErrorMap(path, sc_, cal_, o, &info);
  EXPECT_EQ(info.resumed_from, 16384u);
  EXPECT_EQ(info.restarted, "");
  ExpectFileIsTheMap(path, want_);
  ExpectSameStatistics(got, want_);
  // The preview's points of the rows done before the interruption were computed again.
  ExpectPreviewIsTheMap(got, want_);
  fs::remove(path);
}

// ComputeStats and FovAtAccuracy_deg's definitions, on the values given whole.
MapStats Direct(const std::vector<double>& e, const std::vector<uint8_t>& fine,
                const std::vector<double>& theta, double radius, double threshold) {
  std::vector<double> fe, re;
  size_t ff = 0, rf = 0;
  double bad = INFINITY, maxt = 0;
  for (size_t k = 0; k < e.size(); ++k) {
    const bool ok = !std::isnan(e[k]);
    if (fine[k]) (ok ? fe.push_back(e[k]) : void(++ff));
    if (theta[k] <= radius) (ok ? re.push_back(e[k]) : void(++rf));
    maxt = std::max(maxt, theta[k]);
    if (!ok || e[k] >= threshold) bad = std::min(bad, theta[k]);
  }
  return {ComputeStats(fe, ff), ComputeStats(re, rf), std::isfinite(bad) ? bad : maxt};
}

// --precision float32: error and the estimated angles are floats, each the nearest float to the
// map's value; the statistics are those of the stored values (the definitions on the rounded
// errors); everything else is the float64 map's.
TEST_F(MapStream, Float32StoresTheErrorsRoundedAndItsStatisticsAreOfThem) {
  ErrorMapStreamOptions o;
  o.precision = Precision::kFloat32;
  o.block_points = 16384;
  const std::string path = Temp("map32.h5");
  const ErrorMap got = StreamErrorMap(path, sc_, cal_, o);
  auto rounded = [](const BigVector<double>& v) {
    std::vector<double> r;
    for (double x : v) r.push_back(static_cast<float>(x));
    return r;
  };
  using P = H5::PredType;
  const std::vector<double> e = rounded(want_.error_deg);
  EXPECT_TRUE(Same(Read<double>(path, "error", P::NATIVE_DOUBLE), e));
  EXPECT_TRUE(
      Same(Read<double>(path, "estimate_alpha_x", P::NATIVE_DOUBLE), rounded(want_.est_alpha_x)));
  EXPECT_TRUE(
      Same(Read<double>(path, "estimate_alpha_y", P::NATIVE_DOUBLE), rounded(want_.est_alpha_y)));
  {
    H5::H5File f(path, H5F_ACC_RDONLY);
    EXPECT_EQ(f.openDataSet("error").getDataType().getSize(), 4u);
    EXPECT_EQ(f.openDataSet("alpha_x").getDataType().getSize(), 8u);
  }
  std::vector<double> theta;
  for (const auto& s : want_.set.sun) theta.push_back(OffAxis_deg(s));
  const MapStats direct =
      Direct(e, std::vector<uint8_t>(want_.fine.begin(), want_.fine.end()), theta, 5.0, 0.1);
  EXPECT_TRUE(SameStats(got.fine_stats, direct.fine));
  EXPECT_TRUE(SameStats(got.radius_stats, direct.radius));
  EXPECT_EQ(got.fov_at_accuracy_deg, direct.fov_at_accuracy_deg);
  EXPECT_NEAR(got.fine_stats.mean, want_.fine_stats.mean, 1e-7 * want_.fine_stats.mean);
  EXPECT_NE(got.fine_stats.mean, want_.fine_stats.mean);  // rounded, not the float64 values
  fs::remove(path);
}

TEST(StreamedStats, EqualComputeStatsWhenSeveralSelectionPassesAreNeeded) {
  std::mt19937_64 rng(7);
  struct Case {
    const char* what;
    std::function<double()> draw;
    int min_passes;
  };
  std::uniform_real_distribution<double> wide(0, 2), narrow(1.0, 1.0 + 1e-9);
  std::uniform_int_distribution<int> few(0, 5);
  const std::vector<Case> cases = {
      {"wide", [&] { return wide(rng); }, 2},
      // 3e6 values sharing their top 30 key bits: candidates stay above 2^20 after one pass.
      {"narrow", [&] { return narrow(rng); }, 3},
      {"ties", [&] { return few(rng) * 0.25; }, 2},  // a handful of distinct values
  };
  for (const Case& c : cases) {
    const size_t n = 3000000;
    std::vector<double> e(n), theta(n);
    std::vector<uint8_t> fine(n);
    std::uniform_real_distribution<double> th(0, 10);
    for (size_t k = 0; k < n; ++k) {
      e[k] = k % 997 == 0 ? NAN : c.draw();
      theta[k] = th(rng);
      fine[k] = k % 3 != 0;
    }
    int passes = 0;
    const MapStats got = StatsByPasses(
        [&](const MapBlockVisitor& visit) {
          for (size_t k = 0; k < n; k += 100000)
            visit(e.data() + k, fine.data() + k, theta.data() + k, std::min<size_t>(100000, n - k));
        },
        5.0, 1.5, &passes);
    const MapStats want = Direct(e, fine, theta, 5.0, 1.5);
    EXPECT_TRUE(SameStats(got.fine, want.fine)) << c.what;
    EXPECT_TRUE(SameStats(got.radius, want.radius)) << c.what;
    EXPECT_EQ(got.fov_at_accuracy_deg, want.fov_at_accuracy_deg) << c.what;
    EXPECT_GE(passes, c.min_passes) << c.what;
    EXPECT_LE(passes, 5) << c.what;
  }
  // An empty set: NaN statistics, as ComputeStats.
  const std::vector<double> e = {NAN, 0.5}, theta = {9, 9};
  const std::vector<uint8_t> fine = {1, 0};
  const MapStats got = StatsByPasses(
      [&](const MapBlockVisitor& v) { v(e.data(), fine.data(), theta.data(), 2); }, 5.0, 1.0);
  EXPECT_TRUE(SameStats(got.fine, ComputeStats({}, 1)));
  EXPECT_TRUE(SameStats(got.radius, ComputeStats({}, 0)));
}

}  // namespace
}  // namespace quadsun
