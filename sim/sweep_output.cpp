#include "sim/sweep_output.h"

#include <H5Cpp.h>

#include <fstream>
#include <iomanip>
#include <sstream>

#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_util.h"

namespace quadsun {
namespace {

void Units(H5::DataSet& ds, const std::string& units) {
  H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
  H5::Attribute a = ds.createAttribute("units", st, H5::DataSpace(H5S_SCALAR));
  a.write(st, units);
}

template <class T>
const H5::PredType& H5TypeOf();
template <>
const H5::PredType& H5TypeOf<double>() {
  return H5::PredType::NATIVE_DOUBLE;
}
template <>
const H5::PredType& H5TypeOf<uint32_t>() {
  return H5::PredType::NATIVE_UINT32;
}
template <>
const H5::PredType& H5TypeOf<int32_t>() {
  return H5::PredType::NATIVE_INT32;
}

template <class T, class A>
void Write(H5::Group& g, const std::string& name, const std::vector<T, A>& data, size_t rows,
           size_t cols, const std::string& units, const std::string& columns = "") {
  hsize_t dims[2] = {rows, cols};
  H5::DataSpace space(cols == 1 ? 1 : 2, dims);
  H5::DSetCreatPropList plist = NoTimesDataset();
  if (rows * cols > 4096) {
    hsize_t chunk[2] = {std::min<hsize_t>(rows, 16384), cols};
    plist.setChunk(cols == 1 ? 1 : 2, chunk);
    plist.setDeflate(4);
  }
  H5::DataSet ds = g.createDataSet(name, H5TypeOf<T>(), space, plist);
  if (rows * cols > 0) ds.write(data.data(), H5TypeOf<T>());
  Units(ds, units);
  if (!columns.empty()) {
    H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
    ds.createAttribute("columns", st, H5::DataSpace(H5S_SCALAR)).write(st, columns);
  }
}

}  // namespace

// WriteHdf5 is in sweep_stream.cpp: it writes through the streamed sweep's dataset list.

void WriteSweepAxes(H5::Group& root, const AttitudeSet& set) {
  {
    if (!set.axis0.empty()) {
      H5::Group axes = CreateGroupNoTimes(root, "axes");
      Write(axes, set.axis0_name, set.axis0, set.axis0.size(), 1, "deg");
      if (!set.axis1.empty()) {
        Write(axes, set.axis1_name, set.axis1, set.axis1.size(), 1, "deg");
        const int32_t shape[2] = {static_cast<int32_t>(set.axis1.size()),
                                  static_cast<int32_t>(set.axis0.size())};
        hsize_t two = 2;
        root.createAttribute("grid_shape", H5::PredType::NATIVE_INT32, H5::DataSpace(1, &two))
            .write(H5::PredType::NATIVE_INT32, shape);
      }
    }
    H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
    root.createAttribute("quadsun_version", st, H5::DataSpace(H5S_SCALAR))
        .write(st, std::string("0.1.0"));
  }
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
    out << set.t_s[k] << "," << s.x() << "," << s.y() << "," << s.z() << "," << AlphaX_deg(s) << ","
        << AlphaY_deg(s);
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
