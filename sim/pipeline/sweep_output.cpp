#include "sim/pipeline/sweep_output.h"

#include <H5Cpp.h>

#include <fstream>
#include <iomanip>
#include <sstream>

#include "quadsun/version.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_stream.h"
#include "sim/io/hdf5_util.h"

namespace quadsun {
// WriteHdf5 is in sweep_stream.cpp: it writes through the streamed sweep's dataset list.

void WriteGridShape(H5::Group& root, const AttitudeSet& set) {
  if (set.axis1.empty()) return;
  const int32_t shape[2] = {static_cast<int32_t>(set.axis1.size()),
                            static_cast<int32_t>(set.axis0.size())};
  hsize_t two = 2;
  root.createAttribute("grid_shape", H5::PredType::NATIVE_INT32, H5::DataSpace(1, &two))
      .write(H5::PredType::NATIVE_INT32, shape);
}

void WriteSweepAxes(H5::Group& root, const AttitudeSet& set) {
  if (!set.axis0.empty()) {
    H5::Group axes = CreateGroupNoTimes(root, "axes");
    auto axis = [&](const std::string& name, const std::vector<double>& v) {
      StreamedDataset(axes, name, H5::PredType::NATIVE_DOUBLE, v.size(), 1, "deg", "",
                      Compression{})
          .Write(0, v.size(), v.data(), 0);
    };
    axis(set.axis0_name, set.axis0);
    if (!set.axis1.empty()) axis(set.axis1_name, set.axis1);
    WriteGridShape(root, set);
  }
  H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
  root.createAttribute("quadsun_version", st, H5::DataSpace(H5S_SCALAR))
      .write(st, std::string(kVersion));
}

void WriteCsvHeader(std::ostream& out, const Scenario& sc, const AttitudeSet& set, bool areas) {
  out << "# quadsun simulate: scenario '" << sc.name << "'\n"
      << "# frame: sensor frame, +z boresight; spot centre in the detector frame\n"
      << "# units: t [s], sun [1], alpha [deg], areas [mm^2], signals [V], spot [mm], temp_C "
         "[deg C]\n"
      << "# status bits: 1 invalid sun, 2 spot off detector, 4 fewer than 3 lit, 8 saturated, "
         "16 ADC clipped\n";
  out << "t,sun_x,sun_y,sun_z,alpha_x_deg,alpha_y_deg,A,B,C,D,ideal_A,ideal_B,ideal_C,ideal_D";
  if (set.HasTemperature()) out << ",temp_C";
  if (areas)
    for (int i = 0; i < kNumPieces; ++i) out << ",area_" << PieceName(Piece(i)) << "_mm2";
  out << ",spot_x_mm,spot_y_mm,lit,status\n";
}

void WriteCsvRows(std::ostream& out, const AttitudeSet& set, const SweepResults& r) {
  const bool temperature = set.HasTemperature();
  out << std::setprecision(17);
  for (size_t k = 0; k < r.n; ++k) {
    const auto& s = set.sun[k];
    double ax, ay;
    PointAngles(set, k, ax, ay);
    out << set.t_s[k] << "," << s.x() << "," << s.y() << "," << s.z() << "," << ax << "," << ay;
    for (int i = 0; i < 4; ++i) out << "," << r.signals_V[k * 4 + i];
    for (int i = 0; i < 4; ++i) out << "," << r.ideal_V[k * 4 + i];
    if (temperature) out << "," << set.At(k).T_C;
    if (!r.areas_mm2.empty())
      for (int i = 0; i < kNumPieces; ++i) out << "," << r.areas_mm2[k * kNumPieces + i];
    out << "," << r.spot_mm[k * 2] << "," << r.spot_mm[k * 2 + 1] << "," << r.lit[k] << ","
        << r.status[k] << "\n";
  }
}

void WriteCsv(const std::string& path, const Scenario& sc, const AttitudeSet& set,
              const SweepResults& r) {
  WriteAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp);
    if (!out) throw InputError(path + ": cannot write");
    WriteCsvHeader(out, sc, set, !r.areas_mm2.empty());
    WriteCsvRows(out, set, r);
    out.close();
    if (!out) throw InputError(path + ": write failed");
  });
}

}  // namespace quadsun
