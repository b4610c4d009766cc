#include "sim/studies/testvectors.h"

#include <H5Cpp.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

#include "models/random.h"
#include "models/sensor_model.h"
#include "sim/calibration/calibration.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"

namespace quadsun {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

Eigen::Vector3d FromAlpha(double ax, double ay) {
  return Eigen::Vector3d(std::tan(ax * kDeg), std::tan(ay * kDeg), 1).normalized();
}
Eigen::Vector3d FromCone(double theta, double phi) {
  return Eigen::Vector3d(std::sin(theta * kDeg) * std::cos(phi * kDeg),
                         std::sin(theta * kDeg) * std::sin(phi * kDeg), std::cos(theta * kDeg));
}

}  // namespace

std::vector<TestVector> MakeTestVectors(const Scenario& sc, const Calibration& cal) {
  std::vector<std::pair<std::string, Eigen::Vector3d>> cases;
  for (int j = 0; j < 11; ++j)
    for (int i = 0; i < 11; ++i) cases.push_back({"grid", FromAlpha(-5 + i, -5 + j)});
  for (int k = 0; k < 40; ++k)
    cases.push_back({"random", FromAlpha(-15 + 30 * CounterUniform(sc.seed, k, 100),
                                         -15 + 30 * CounterUniform(sc.seed, k, 101))});
  // Fine-FOV boundary radius along the axes: where the spot leaves the far elements.
  const double r = 0.5 * sc.sensor.optics.pinhole.diameter_mm,
               h = sc.sensor.optics.pinhole.height_mm;
  // A PSD's: where the spot's edge reaches the active square's (along the axes).
  const bool psd = IsPsd(sc.sensor.detector.family);
  const double half = 0.5 * sc.sensor.detector.psd.active_size_mm;
  const double edge = psd ? std::atan((half - r) / h) / kDeg
                          : std::atan((r - sc.sensor.layout.HalfGap()) / h) / kDeg;
  for (double f : {0.98, 1.02})
    for (int a = 0; a < 8; ++a) cases.push_back({"edge", FromCone(f * edge, 45.0 * a + 10)});
  for (int a = 0; a < 16; ++a)
    cases.push_back({"saturated", FromCone(0.6 * edge + 0.02 * a, 22.5 * a)});
  // Out of the field: the quadrant's beyond 20 deg; a PSD's with the spot wholly off its area.
  const double off = psd ? std::atan(std::sqrt(2.0) * (half + r) / h) / kDeg + 1 : 20.0;
  for (int a = 0; a < 8; ++a)
    cases.push_back({"out_of_fov", FromCone(std::min(89.0, off + 1.25 * a), 45.0 * a)});
  SensorConfig sat = sc.sensor;
  sat.electronics.saturation.enabled = true;
  if (!sc.sensor.electronics.saturation.enabled) {
    sat.electronics.saturation.U_sat_V = 0.6 * sc.sensor.irradiance.G_V;
    sat.electronics.saturation.crosstalk_k = sc.sensor.electronics.saturation.crosstalk_k > 0
                                                 ? sc.sensor.electronics.saturation.crosstalk_k
                                                 : 0.1;
  }
  std::vector<TestVector> out;
  for (size_t k = 0; k < cases.size(); ++k) {
    TestVector v;
    v.kind = cases[k].first;
    v.sun_true = cases[k].second;
    const Sample s = Simulate(v.kind == "saturated" ? sat : sc.sensor, v.sun_true, sc.seed, k);
    v.volts = s.volts;
    v.counts = s.counts;
    out.push_back(v);
  }
  for (int d = 0; d < 4; ++d) {  // dark: no light, the electronics' dark level (noise, ADC)
    TestVector v;
    v.kind = "dark";
    v.sun_true = Eigen::Vector3d(0, 0, -1);
    ElectronicsOutput e =
        RunElectronics(sc.sensor.electronics, Channels{0, 0, 0, 0}, 0.0, sc.seed, cases.size() + d);
    v.volts = e.volts;
    v.counts = e.counts;
    out.push_back(v);
  }
  for (auto& v : out) {
    v.ratios = ComputeRatios(v.volts, RatioFormulaOf(cal.family));
    v.estimate = Process(cal, v.volts);
    if (v.ratios.valid && !IsPsd(cal.family))  // the quadrant's gaps
      v.gap_ratios = GapCorrectedRatios(
          v.volts, AreasAt(cal.layout, v.estimate.x_mm, v.estimate.y_mm, r), cal.k_G);
  }
  return out;
}

}  // namespace quadsun
