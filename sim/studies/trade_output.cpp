// Trade-study files: HDF5 (with merge of shards), CSV, gnuplot plots.
#include <H5Cpp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "sim/calibration/calibration.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_stream.h"
#include "sim/io/hdf5_util.h"
#include "sim/studies/trade.h"

namespace quadsun {
namespace {

std::string Join(const std::vector<std::string>& v, char sep) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? std::string(1, sep) : "") + v[i];
  return out;
}

}  // namespace

void WriteTradeHdf5(const std::string& path, const Scenario& base, const TradeResult& r) {
  WriteHdf5File(path, [&](H5::H5File& f, H5::Group& root) {
    H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
    auto attr_i = [&](const std::string& name, int v) {
      root.createAttribute(name, H5::PredType::NATIVE_INT32, H5::DataSpace(H5S_SCALAR))
          .write(H5::PredType::NATIVE_INT32, &v);
    };
    WriteString(root, "config_toml", ScenarioToToml(base));
    std::vector<std::string> names;
    for (const auto& a : r.spec.axes) names.push_back(a.name);
    WriteString(root, "axis_names", Join(names, ','));
    WriteString(root, "algorithm", AlgorithmName(r.spec.algorithm));
    attr_i("grid_n", r.spec.grid_n);
    attr_i("shard", r.spec.shard);
    attr_i("shards", r.spec.shards);
    const double acc = r.spec.target_accuracy_deg;
    root.createAttribute("target_accuracy_deg", H5::PredType::NATIVE_DOUBLE,
                         H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_DOUBLE, &acc);
    H5::Group axes = CreateGroupNoTimes(root, "axes");
    for (const auto& a : r.spec.axes) {
      const hsize_t n = a.values.size();
      axes.createDataSet(a.name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, &n),
                         NoTimesDataset())
          .write(a.values.data(), H5::PredType::NATIVE_DOUBLE);
    }
    const hsize_t nd = r.designs.size();
    std::vector<uint64_t> idx;
    std::vector<uint8_t> valid;
    std::vector<std::string> reasons;
    for (const auto& d : r.designs) {
      idx.push_back(d.index);
      valid.push_back(d.valid);
      reasons.push_back(d.reason);
    }
    H5::DataSpace sp(1, &nd);
    root.createDataSet("design_index", H5::PredType::NATIVE_UINT64, sp, NoTimesDataset())
        .write(idx.data(), H5::PredType::NATIVE_UINT64);
    root.createDataSet("valid", H5::PredType::NATIVE_UINT8, sp, NoTimesDataset())
        .write(valid.data(), H5::PredType::NATIVE_UINT8);
    WriteString(root, "reasons", Join(reasons, '\n'));
    H5::Group mg = CreateGroupNoTimes(root, "metrics");
    for (size_t k = 0; k < TradeMetricNames().size(); ++k) {
      std::vector<double> col;
      for (const auto& d : r.designs) col.push_back(d.metrics[k]);
      mg.createDataSet(TradeMetricNames()[k], H5::PredType::NATIVE_DOUBLE, sp, NoTimesDataset())
          .write(col.data(), H5::PredType::NATIVE_DOUBLE);
    }
  });
}

void WriteTradeCsv(const std::string& path, const TradeResult& r) {
  WriteAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp);
    out << "# quadsun trade: one row per design; NaN metrics for invalid designs (reason in the "
           "last column)\n";
    out << "design";
    for (const auto& a : r.spec.axes) out << "," << a.name;
    out << ",valid";
    for (const auto& m : TradeMetricNames()) out << "," << m;
    out << ",reason\n";
    out.precision(10);
    for (const auto& d : r.designs) {
      out << d.index;
      for (double v : r.spec.DesignValues(d.index)) out << "," << v;
      out << "," << (d.valid ? 1 : 0);
      for (double v : d.metrics) out << "," << v;
      std::string reason = d.reason;
      std::replace(reason.begin(), reason.end(), ',', ';');
      out << ",\"" << reason << "\"\n";
    }
    if (!out) throw InputError(path + ": write failed");
  });
}

void WriteTradePlots(const std::string& dir, const TradeResult& r) {
  std::vector<int> multi;
  for (size_t a = 0; a < r.spec.axes.size(); ++a)
    if (r.spec.axes[a].values.size() > 1) multi.push_back(static_cast<int>(a));
  std::filesystem::create_directories(dir);
  std::map<size_t, const DesignResult*> by;
  for (const auto& d : r.designs) by[d.index] = &d;
  if (multi.size() >= 2) {
    const int ax = multi[0], ay = multi[1];
    for (size_t k = 0; k < TradeMetricNames().size(); ++k) {
      const std::string& name = TradeMetricNames()[k];
      const std::string dat = dir + "/" + name + ".dat";
      size_t finite = 0;
      {
        std::ofstream d(dat);
        d.precision(10);
        for (size_t q = 0; q < r.spec.NumDesigns(); ++q) {
          const auto v = r.spec.DesignValues(q);
          bool first_others = true;
          for (size_t a = 0; a < v.size(); ++a)
            if (static_cast<int>(a) != ax && static_cast<int>(a) != ay &&
                v[a] != r.spec.axes[a].values[0])
              first_others = false;
          if (!first_others) continue;
          const double m = by.count(q) ? by[q]->metrics[k] : NAN;
          finite += std::isfinite(m);
          d << v[ax] << " " << v[ay] << " " << (std::isfinite(m) ? std::to_string(m) : "NaN")
            << "\n";
          if (v[ay] == r.spec.axes[ay].values.back()) d << "\n";
        }
      }
      if (finite == 0) {  // a metric not computed (gap_gain without --gap-gain): no map
        std::filesystem::remove(dat);
        continue;
      }
      std::ostringstream g;
      g << "set terminal pngcairo size 800,640 noenhanced\nset output '" << dir << "/" << name
        << ".png.tmp'\n"
        << "set title '" << name << " over " << r.spec.axes[ax].name << " x "
        << r.spec.axes[ay].name << "'\n"
        << "set xlabel '" << r.spec.axes[ax].name << "'\nset ylabel '" << r.spec.axes[ay].name
        << "'\n"
        << "set view map\nset pm3d at b\nset contour base\nset cntrparam levels auto 8\nunset "
           "surface\n"
        << "set palette rgb 33,13,10\nset cblabel '" << name << "'\n"
        << "splot '" << dat << "' using 1:2:3 with lines lc rgb 'black' notitle\n";
      RunGnuplot(g.str(), dir + "/" + name + ".png");
      std::filesystem::remove(dat);
    }
  }
  // Pareto front: mean error (lower is better) against fine FOV (higher is better).
  const std::string dat = dir + "/pareto.dat", front = dir + "/front.dat";
  std::vector<std::pair<double, double>> pts;
  for (const auto& d : r.designs)
    if (d.valid && std::isfinite(d.metrics[2])) pts.push_back({d.metrics[0], d.metrics[2]});
  {
    std::ofstream a(dat), b(front);
    for (const auto& p : pts) a << p.first << " " << p.second << "\n";
    std::sort(pts.begin(), pts.end(), [](auto& x, auto& y) {
      return x.first > y.first || (x.first == y.first && x.second < y.second);
    });
    double best = INFINITY;
    for (const auto& p : pts)
      if (p.second < best) {
        best = p.second;
        b << p.first << " " << p.second << "\n";
      }
    if (pts.empty()) a << "0 0\n", b << "0 0\n";
  }
  std::ostringstream g;
  g << "set terminal pngcairo size 800,600 noenhanced\nset output '" << dir << "/pareto.png.tmp'\n"
    << "set title 'designs: mean angle error against fine FOV (Pareto front)'\n"
    << "set xlabel 'fine FOV radius [deg]'\nset ylabel 'mean error over the fine FOV [deg]'\n"
    << "plot '" << dat << "' with points pt 7 ps 0.5 title 'designs', '" << front
    << "' with linespoints lw 2 title 'Pareto front'\n";
  RunGnuplot(g.str(), dir + "/pareto.png");
  std::filesystem::remove(dat);
  std::filesystem::remove(front);
}

void MergeTradeFiles(const std::vector<std::string>& inputs, const std::string& out) {
  std::vector<ShardMember> members;
  for (const auto& path : inputs) {  // the set first: one shard check for every merge
    try {
      H5::Exception::dontPrint();
      if (!H5::H5File::isHdf5(path)) throw InputError(path + ": not an HDF5 file");
      H5::H5File f(path, H5F_ACC_RDONLY);
      H5::Group root = f.openGroup("/");
      ShardMember m{path, root.attrExists("complete"), 0, 0, ""};
      if (m.complete) {
        root.openAttribute("shard").read(H5::PredType::NATIVE_INT32, &m.shard);
        root.openAttribute("shards").read(H5::PredType::NATIVE_INT32, &m.shards);
        m.run = "trade\n" + ReadStringDataset(root, "config_toml") + "\n" +
                ReadStringDataset(root, "axis_names") + "\n" + ReadStringDataset(root, "algorithm");
      }
      members.push_back(m);
    } catch (const H5::Exception& e) {
      throw InputError(path + ": cannot read trade file (" + e.getDetailMsg() + ")");
    }
  }
  CheckShardSet(members);
  std::string config;
  TradeResult all;
  std::map<size_t, DesignResult> designs;
  for (const auto& path : inputs) {
    try {
      H5::Exception::dontPrint();
      if (!H5::H5File::isHdf5(path)) throw InputError(path + ": not an HDF5 file");
      H5::H5File f(path, H5F_ACC_RDONLY);
      H5::Group root = f.openGroup("/");
      H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
      auto str = [&](const std::string& name) {
        std::string s;
        f.openDataSet(name).read(s, st);
        return s;
      };
      const std::string an = str("axis_names"), al = str("algorithm");
      int grid = 0;
      root.openAttribute("grid_n").read(H5::PredType::NATIVE_INT32, &grid);
      if (config.empty()) {
        config = str("config_toml");
        all.spec.grid_n = grid;
        all.spec.algorithm = AlgorithmNamed(al, path + ": dataset ");
        root.openAttribute("target_accuracy_deg")
            .read(H5::PredType::NATIVE_DOUBLE, &all.spec.target_accuracy_deg);
        std::stringstream ss(an);
        for (std::string name; std::getline(ss, name, ',');) {
          H5::DataSet ds = f.openDataSet("axes/" + name);
          hsize_t n;
          ds.getSpace().getSimpleExtentDims(&n);
          TradeAxis a{name, std::vector<double>(n)};
          ds.read(a.values.data(), H5::PredType::NATIVE_DOUBLE);
          all.spec.axes.push_back(a);
        }
      }
      H5::DataSet di = f.openDataSet("design_index");
      hsize_t nd;
      di.getSpace().getSimpleExtentDims(&nd);
      std::vector<uint64_t> idx(nd);
      std::vector<uint8_t> valid(nd);
      if (nd) {
        di.read(idx.data(), H5::PredType::NATIVE_UINT64);
        f.openDataSet("valid").read(valid.data(), H5::PredType::NATIVE_UINT8);
      }
      std::vector<std::string> reasons;
      std::stringstream rs(str("reasons"));
      for (std::string t; std::getline(rs, t, '\n');) reasons.push_back(t);
      std::vector<std::vector<double>> cols;
      for (const auto& m : TradeMetricNames()) {
        std::vector<double> col(nd);
        if (nd) f.openDataSet("metrics/" + m).read(col.data(), H5::PredType::NATIVE_DOUBLE);
        cols.push_back(col);
      }
      for (size_t k = 0; k < nd; ++k) {
        DesignResult d;
        d.index = idx[k];
        d.valid = valid[k];
        d.reason = k < reasons.size() ? reasons[k] : "";
        for (const auto& col : cols) d.metrics.push_back(col[k]);
        designs[d.index] = d;
      }
    } catch (const H5::Exception& e) {
      throw InputError(path + ": cannot read trade file (" + e.getDetailMsg() + ")");
    }
  }
  const size_t total = all.spec.NumDesigns();
  if (designs.size() != total)
    throw InputError("merge: the shards cover " + std::to_string(designs.size()) + " of " +
                     std::to_string(total) + " designs");
  for (auto& [q, d] : designs) all.designs.push_back(d);
  // Write with the original scenario text.
  WriteTradeHdf5(out, ParseScenario(config, out + " (stored scenario)"), all);
}

}  // namespace quadsun
