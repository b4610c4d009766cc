#include "sim/calibration/calibration.h"
#include "sim/diagnosis/fmt.h"
#include "sim/diagnosis/report/report.h"
#include "sim/io/errors.h"

namespace quadsun::diagnosis {

AngleAccuracy ComputeAccuracy(const Data& d, const std::string& recording_path,
                              const SensorConfig& nb, const SensorConfig& fb,
                              const SensorConfig* eb) {
  AngleAccuracy acc;
  try {
    CalibrationSet rs{d.sun, d.y, recording_path};
    auto signals_of = [&](const SensorConfig& c) {
      Data noiseless = d;
      noiseless.adc = false;
      if (EmpiricalUsesRate(c.electronics.empirical) && !d.t.empty() && d.y.size() >= 3) {
        // The rate term's rates along the recording's time stamps, as the sweep fills them
        // (sim/pipeline/sweep.h SignalRates): the model before the empirical stage, differenced.
        SensorConfig before = c;
        before.electronics.empirical.enabled = false;
        Problem pb = MakeProblem(noiseless, before, c.irradiance.G_V, {}, {}, before);
        const std::vector<Channels> rate =
            SignalRatesAlong(ModelValues(pb, {c.irradiance.G_V}), d.t);
        for (size_t k = 0; k < rate.size(); ++k) noiseless.at[k].rate_V_s = rate[k];
      }
      Problem pr = MakeProblem(noiseless, c, c.irradiance.G_V, {}, {}, c);
      return CalibrationSet{d.sun, ModelValues(pr, {c.irradiance.G_V}), "model"};
    };
    auto cal_for = [&](const CalibrationSet& set, const SensorConfig& c) {
      CalibrationOptions co;
      co.compensate = c.electronics.saturation.enabled;
      // Detection level as calibrate estimates it from data: the plateau less 5 sigma.
      if (co.compensate) co.saturation_level_V = c.electronics.saturation.U_sat_V - 5 * d.sigma;
      try {
        return Calibrate(set, Design::Of(c), co);
      } catch (const InputError& e) {
        if (!co.compensate) throw;
        acc.note = std::string("saturation compensation left out (") + e.what() + ")";
        co.compensate = false;
        return Calibrate(set, Design::Of(c), co);
      }
    };
    const CalibrationSet nominal_set = signals_of(nb), fitted_set = signals_of(fb);
    const Calibration nominal_cal = cal_for(nominal_set, nb);
    acc.nominal_predicted = MeanAngleError_deg(nominal_cal, nominal_set);
    acc.recording_nominal = MeanAngleError_deg(nominal_cal, rs, &acc.n);
    acc.fitted_predicted = MeanAngleError_deg(nominal_cal, fitted_set);
    acc.recording_recalibrated = MeanAngleError_deg(cal_for(fitted_set, fb), rs);
    if (eb) {
      const CalibrationSet empirical_set = signals_of(*eb);
      acc.empirical_predicted = MeanAngleError_deg(nominal_cal, empirical_set);
      acc.recording_empirical = MeanAngleError_deg(cal_for(empirical_set, *eb), rs);
    }
    acc.computed = true;
  } catch (const InputError& e) {
    acc.note = std::string("not computed: ") + e.what();
  }
  return acc;
}

}  // namespace quadsun::diagnosis
