// Test-vector files: CSV, HDF5 and the C header for the flight code.
#include <H5Cpp.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "sim/calibration/calibration.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/studies/testvectors.h"

namespace quadsun {
namespace {

std::string G17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

void WriteTestVectorsCsv(const std::string& path, const Scenario& sc, const Calibration& cal,
                         const std::vector<TestVector>& v) {
  const TestVectorTolerances tol;
  WriteAtomically(path, [&](const std::string& tmp) {
    std::ofstream o(tmp);
    o << "# quadsun test vectors: scenario '" << sc.name << "', algorithm "
      << AlgorithmName(cal.algorithm) << "\n"
      << "# frame: sensor frame, +z boresight; sun = unit vector to the sun; spot position in the "
         "detector frame\n"
      << "# units: volts [V], counts [ADC counts, 0 when the ADC is off], x_mm/y_mm [mm], alpha "
         "[deg], ratios [1]\n"
      << "# valid: 1 when the algorithm returns an angle; flags: 1 dark, 2 fewer than 3 lit, 4 "
         "saturated,\n"
      << "#   8 compensated, 16 compensation assumptions fail, 32 not converged\n"
      << "# tolerances (double precision): ratio " << G17(tol.ratio) << ", position_mm "
      << G17(tol.position_mm) << ", angle_deg " << G17(tol.angle_deg) << "\n";
    o << "id,kind,true_sun_x,true_sun_y,true_sun_z,A_V,B_V,C_V,D_V,A_counts,B_counts,C_counts,D_"
         "counts,"
         "x0,y0,x0_gap,y0_gap,x_mm,y_mm,sun_x,sun_y,sun_z,alpha_x_deg,alpha_y_deg,valid,flags\n";
    for (size_t k = 0; k < v.size(); ++k) {
      const auto& t = v[k];
      const auto& e = t.estimate;
      o << k << "," << t.kind;
      for (int i = 0; i < 3; ++i) o << "," << G17(t.sun_true[i]);
      for (double x : t.volts) o << "," << G17(x);
      for (int32_t c : t.counts) o << "," << c;
      o << "," << G17(t.ratios.x0) << "," << G17(t.ratios.y0) << "," << G17(t.gap_ratios.x0) << ","
        << G17(t.gap_ratios.y0) << "," << G17(e.valid ? e.x_mm : NAN) << ","
        << G17(e.valid ? e.y_mm : NAN);
      for (int i = 0; i < 3; ++i) o << "," << G17(e.valid ? e.sun[i] : NAN);
      o << "," << G17(e.valid ? AlphaX_deg(e.sun) : NAN) << ","
        << G17(e.valid ? AlphaY_deg(e.sun) : NAN) << "," << (e.valid ? 1 : 0) << "," << e.flags
        << "\n";
    }
    if (!o) throw InputError(path + ": write failed");
  });
}

void WriteTestVectorsHdf5(const std::string& path, const Scenario& sc, const Calibration& cal,
                          const std::vector<TestVector>& v) {
  WriteAtomically(path, [&](const std::string& tmp) {
    try {
      H5::Exception::dontPrint();
      H5::H5File f(tmp, H5F_ACC_TRUNC);
      H5::Group root = f.openGroup("/");
      H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
      H5::DSetCreatPropList notime;
      H5Pset_obj_track_times(notime.getId(), false);
      root.createDataSet("config_toml", st, H5::DataSpace(H5S_SCALAR), notime)
          .write(ScenarioToToml(sc), st);
      root.createDataSet("calibration_toml", st, H5::DataSpace(H5S_SCALAR), notime)
          .write(CalibrationToToml(cal), st);
      const hsize_t n = v.size();
      auto put = [&](const std::string& name, std::vector<double> data, hsize_t cols,
                     const std::string& units) {
        hsize_t dims[2] = {n, cols};
        H5::DSetCreatPropList pl;
        H5Pset_obj_track_times(pl.getId(),
                               false);  // no timestamps: regenerated files are byte-identical
        H5::DataSet ds = root.createDataSet(name, H5::PredType::NATIVE_DOUBLE,
                                            H5::DataSpace(cols == 1 ? 1 : 2, dims), pl);
        ds.write(data.data(), H5::PredType::NATIVE_DOUBLE);
        ds.createAttribute("units", st, H5::DataSpace(H5S_SCALAR)).write(st, units);
      };
      std::vector<double> volts, counts, sun_true, sun, ratios, gap, pos, alpha, valid, flags;
      std::string kinds;
      for (const auto& t : v) {
        const auto& e = t.estimate;
        for (int i = 0; i < 4; ++i) {
          volts.push_back(t.volts[i]);
          counts.push_back(t.counts[i]);
        }
        for (int i = 0; i < 3; ++i) {
          sun_true.push_back(t.sun_true[i]);
          sun.push_back(e.valid ? e.sun[i] : NAN);
        }
        ratios.insert(ratios.end(), {t.ratios.x0, t.ratios.y0});
        gap.insert(gap.end(), {t.gap_ratios.x0, t.gap_ratios.y0});
        pos.insert(pos.end(), {e.valid ? e.x_mm : NAN, e.valid ? e.y_mm : NAN});
        alpha.insert(alpha.end(),
                     {e.valid ? AlphaX_deg(e.sun) : NAN, e.valid ? AlphaY_deg(e.sun) : NAN});
        valid.push_back(e.valid);
        flags.push_back(e.flags);
        kinds += t.kind + "\n";
      }
      put("volts", volts, 4, "V");
      put("counts", counts, 4, "count");
      put("true_sun", sun_true, 3, "1");
      put("ratios", ratios, 2, "1");
      put("gap_ratios", gap, 2, "1");
      put("position", pos, 2, "mm");
      put("sun", sun, 3, "1");
      put("alpha", alpha, 2, "deg");
      put("valid", valid, 1, "1");
      put("flags", flags, 1, "bits");
      root.createDataSet("kinds", st, H5::DataSpace(H5S_SCALAR), notime).write(kinds, st);
      f.close();
    } catch (const H5::Exception& e) {
      throw InputError(path + ": HDF5 write failed: " + e.getDetailMsg());
    }
  });
}

void WriteTestVectorsHeader(const std::string& path, const Scenario& sc, const Calibration& cal,
                            const std::vector<TestVector>& v) {
  const TestVectorTolerances tol;
  std::ostringstream h;
  const size_t n = v.size();
  h << "/* Generated by quadsun testvectors: scenario '" << sc.name << "', algorithm "
    << AlgorithmName(cal.algorithm)
    << ".\n   Do not edit. Units: volts [V], positions [mm], angles [deg]; sensor frame, +z "
       "boresight.\n"
       "   valid = 1 where the algorithm returns an angle (3-4 elements lit above "
       "lit_threshold_V). */\n"
    << "#ifndef QUADSUN_TEST_VECTORS_H\n#define QUADSUN_TEST_VECTORS_H\n\n"
    << "#define QS_TV_COUNT " << n << "\n"
    << "#define QS_TV_POLY_TERMS " << cal.poly.coeffs.size() << "\n\n"
    << "static const double qs_tv_height_mm = " << G17(cal.height_mm) << ";\n"
    << "static const double qs_tv_lit_threshold_V = " << G17(cal.lit_threshold_V) << ";\n"
    << "static const double qs_tv_tol_ratio = " << G17(tol.ratio) << ";\n"
    << "static const double qs_tv_tol_position_mm = " << G17(tol.position_mm) << ";\n"
    << "static const double qs_tv_tol_angle_deg = " << G17(tol.angle_deg) << ";\n";
  h << "/* odd polynomial x = sum_k c[k] x0^(2k+1) (paper eq. 13-14) */\nstatic const double "
       "qs_tv_poly["
    << std::max<size_t>(1, cal.poly.coeffs.size()) << "] = {";
  for (size_t k = 0; k < cal.poly.coeffs.size(); ++k)
    h << (k ? ", " : "") << G17(cal.poly.coeffs[k]);
  if (cal.poly.coeffs.empty()) h << "0";
  h << "};\n\n";
  auto table = [&](const char* name, int cols, auto get) {
    h << "static const double " << name << "[QS_TV_COUNT][" << cols << "] = {\n";
    for (size_t k = 0; k < n; ++k) {
      h << "  {";
      for (int c = 0; c < cols; ++c) h << (c ? ", " : "") << G17(get(v[k], c));
      h << "},\n";
    }
    h << "};\n";
  };
  const auto nan_if = [](bool ok, double x) { return ok ? x : 0.0; };
  table("qs_tv_volts", 4, [](const TestVector& t, int c) { return t.volts[c]; });
  table("qs_tv_ratios", 2,
        [](const TestVector& t, int c) { return c == 0 ? t.ratios.x0 : t.ratios.y0; });
  table("qs_tv_position_mm", 2, [&](const TestVector& t, int c) {
    return nan_if(t.estimate.valid, c == 0 ? t.estimate.x_mm : t.estimate.y_mm);
  });
  table("qs_tv_sun", 3,
        [&](const TestVector& t, int c) { return nan_if(t.estimate.valid, t.estimate.sun[c]); });
  h << "static const int qs_tv_valid[QS_TV_COUNT] = {";
  for (size_t k = 0; k < n; ++k) h << (k ? ", " : "") << (v[k].estimate.valid ? 1 : 0);
  h << "};\nstatic const unsigned qs_tv_flags[QS_TV_COUNT] = {";
  for (size_t k = 0; k < n; ++k) h << (k ? ", " : "") << v[k].estimate.flags << "u";
  h << "};\n\n#endif /* QUADSUN_TEST_VECTORS_H */\n";
  WriteAtomically(path, [&](const std::string& tmp) {
    std::ofstream o(tmp);
    o << h.str();
    if (!o) throw InputError(path + ": write failed");
  });
}

}  // namespace quadsun
