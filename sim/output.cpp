#include "sim/output.h"

#include <H5Cpp.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "sim/errors.h"
#include "sim/hdf5_util.h"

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

std::vector<double> Column(const AttitudeSet& set, int which) {
  std::vector<double> v(set.Size());
  for (size_t k = 0; k < set.Size(); ++k)
    v[k] = which == 0 ? AlphaX_deg(set.sun[k]) : AlphaY_deg(set.sun[k]);
  return v;
}

}  // namespace

void WriteString(H5::Group& g, const std::string& name, const std::string& text) {
  H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
  g.createDataSet(name, st, H5::DataSpace(H5S_SCALAR), NoTimesDataset()).write(text, st);
}

H5::DSetCreatPropList NoTimesDataset() {
  H5::DSetCreatPropList p;
  H5Pset_obj_track_times(p.getId(), false);
  return p;
}

H5::Group CreateGroupNoTimes(H5::Group& parent, const std::string& name) {
  const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(gcpl, false);
  const hid_t id = H5Gcreate2(parent.getId(), name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  if (id < 0) throw H5::GroupIException("CreateGroupNoTimes", "cannot create group " + name);
  H5::Group g(id);
  H5Gclose(id);  // H5::Group(id) took its own reference
  return g;
}

namespace {
// "YYYY-MM-DDTHH:MM:SSZ": now, or SOURCE_DATE_EPOCH when set (reproducible outputs).
std::string CreatedUtc() {
  std::time_t t = std::time(nullptr);
  if (const char* e = std::getenv("SOURCE_DATE_EPOCH")) t = static_cast<std::time_t>(std::atoll(e));
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}
}  // namespace

bool IsHdf5Path(const std::string& path) {
  auto ends = [&](const std::string& x) {
    return path.size() >= x.size() && path.compare(path.size() - x.size(), x.size(), x) == 0;
  };
  return ends(".h5") || ends(".hdf5");
}

void WriteHdf5File(const std::string& path,
                   const std::function<void(H5::H5File&, H5::Group&)>& fill) {
  WriteAtomically(path, [&](const std::string& tmp) {
    try {
      H5::Exception::dontPrint();
      H5::FileAccPropList fapl;
      fapl.setLibverBounds(H5F_LIBVER_V18, H5F_LIBVER_LATEST);
      H5::FileCreatPropList fcpl;  // the root group without object times
      H5Pset_obj_track_times(fcpl.getId(), false);
      H5::H5File f(tmp, H5F_ACC_TRUNC, fcpl, fapl);
      H5::Group root = f.openGroup("/");
      {
        const std::string when = CreatedUtc();  // the file's one timestamp (fixed length)
        H5::StrType st(H5::PredType::C_S1, when.size());
        root.createAttribute("created_utc", st, H5::DataSpace(H5S_SCALAR)).write(st, when);
      }
      fill(f, root);
      f.flush(H5F_SCOPE_GLOBAL);
      const int32_t one = 1;  // written last: the file is complete
      root.createAttribute("complete", H5::PredType::NATIVE_INT32, H5::DataSpace(H5S_SCALAR))
          .write(H5::PredType::NATIVE_INT32, &one);
      f.close();
    } catch (const H5::Exception& e) {
      throw InputError(path + ": HDF5 write failed: " + e.getDetailMsg());
    }
  });
}

void WriteHdf5(const std::string& path, const Scenario& sc, const AttitudeSet& set,
               const SweepResults& r) {
  WriteHdf5File(path, [&](H5::H5File& f, H5::Group& root) {
    WriteString(root, "config_toml", ScenarioToToml(sc));
    const size_t n = r.n;
    std::vector<double> sun(n * 3);
    for (size_t k = 0; k < n; ++k)
      for (int i = 0; i < 3; ++i) sun[k * 3 + i] = set.sun[k][i];
    Write(root, "sun", sun, n, 3, "1", "sun_x,sun_y,sun_z");
    Write(root, "t", set.t_s, n, 1, "s");
    Write(root, "alpha_x", Column(set, 0), n, 1, "deg");
    Write(root, "alpha_y", Column(set, 1), n, 1, "deg");
    if (!r.areas_mm2.empty())
      Write(root, "areas", r.areas_mm2, n, kNumPieces, "mm^2",
            "A,B,C,D,gap_AB,gap_BC,gap_CD,gap_DA,gap_ABCD,outside");
    Write(root, "ideal", r.ideal_V, n, 4, "V", "A,B,C,D");
    Write(root, "signals", r.signals_V, n, 4, "V", "A,B,C,D");
    if (sc.sensor.electronics.adc.enabled)
      Write(root, "counts", r.counts, n, 4, "count", "A,B,C,D");
    Write(root, "spot_centre", r.spot_mm, n, 2, "mm", "x_D,y_D");
    Write(root, "status", r.status, n, 1, "bits");
    Write(root, "lit", r.lit, n, 1, "elements");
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
  });
}

void WriteCsv(const std::string& path, const Scenario& sc, const AttitudeSet& set,
              const SweepResults& r) {
  WriteAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp);
    if (!out) throw InputError(path + ": cannot write");
    out << "# quadsun simulate: scenario '" << sc.name << "'\n"
        << "# frame: sensor frame, +z boresight; spot centre in the detector frame\n"
        << "# units: t [s], sun [1], alpha [deg], areas [mm^2], signals [V], spot [mm]\n"
        << "# status bits: 1 invalid sun, 2 spot off detector, 4 fewer than 3 lit, 8 saturated, "
           "16 ADC clipped\n";
    out << "t,sun_x,sun_y,sun_z,alpha_x_deg,alpha_y_deg,A,B,C,D,ideal_A,ideal_B,ideal_C,ideal_D";
    if (!r.areas_mm2.empty())
      for (int i = 0; i < kNumPieces; ++i) out << ",area_" << PieceName(Piece(i)) << "_mm2";
    out << ",spot_x_mm,spot_y_mm,lit,status\n";
    out << std::setprecision(17);
    for (size_t k = 0; k < r.n; ++k) {
      const auto& s = set.sun[k];
      out << set.t_s[k] << "," << s.x() << "," << s.y() << "," << s.z() << "," << AlphaX_deg(s)
          << "," << AlphaY_deg(s);
      for (int i = 0; i < 4; ++i) out << "," << r.signals_V[k * 4 + i];
      for (int i = 0; i < 4; ++i) out << "," << r.ideal_V[k * 4 + i];
      if (!r.areas_mm2.empty())
        for (int i = 0; i < kNumPieces; ++i) out << "," << r.areas_mm2[k * kNumPieces + i];
      out << "," << r.spot_mm[k * 2] << "," << r.spot_mm[k * 2 + 1] << "," << r.lit[k] << ","
          << r.status[k] << "\n";
    }
    out.close();
    if (!out) throw InputError(path + ": write failed");
  });
}

void RunGnuplot(const std::string& script, const std::string& png) {
  const std::string gp = png + ".gp", log = png + ".log";
  {
    std::ofstream g(gp);
    g << script;
  }
  const int rc = std::system(("gnuplot '" + gp + "' 2>'" + log + "'").c_str());
  std::error_code ec;
  std::filesystem::remove(gp, ec);
  std::string first;
  {
    std::ifstream l(log);
    std::getline(l, first);
  }
  std::filesystem::remove(log, ec);
  if (rc != 0 || !std::filesystem::exists(png + ".tmp")) {
    std::filesystem::remove(png + ".tmp", ec);
    throw InputError(png + ": gnuplot failed (" +
                     (first.empty() ? "is it installed? scripts/setup.sh installs it" : first) +
                     ")");
  }
  std::filesystem::rename(png + ".tmp", png);
}

}  // namespace quadsun
