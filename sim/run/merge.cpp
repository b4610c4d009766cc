#include "sim/run/merge.h"

#include <H5Cpp.h>

#include <algorithm>
#include <map>
#include <memory>
#include <set>

#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_util.h"
#include "sim/pipeline/sweep_output.h"

namespace quadsun {

std::string QuadsunFileKind(const std::string& path) {
  try {
    H5::Exception::dontPrint();
    if (!H5::H5File::isHdf5(path)) throw InputError(path + ": not an HDF5 file");
    H5::H5File f(path, H5F_ACC_RDONLY);
    H5::Group root = f.openGroup("/");
    if (root.nameExists("design_index")) return "trade";
    if (root.nameExists("calibration_toml") && root.nameExists("error")) return "errormap";
    if (root.nameExists("signals") && root.nameExists("config_toml")) return "simulate";
  } catch (const H5::Exception& e) {
    throw InputError(path + ": cannot read (" + e.getDetailMsg() + ")");
  }
  throw InputError(path + ": not a file of quadsun simulate, errormap or trade");
}

namespace {

// Copies root attribute `name` of `from` to `to` (numeric arrays and strings).
void CopyAttribute(const H5::Group& from, H5::Group& to, const std::string& name) {
  H5::Attribute a = from.openAttribute(name);
  H5::DataType t = a.getDataType();
  if (t.getClass() == H5T_STRING) {
    std::string s;
    a.read(t, s);
    H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
    to.createAttribute(name, st, H5::DataSpace(H5S_SCALAR)).write(st, s);
    return;
  }
  std::vector<unsigned char> buf(a.getStorageSize());
  a.read(t, buf.data());
  to.createAttribute(name, t, a.getSpace()).write(t, buf.data());
}

}  // namespace

size_t MergeSweepShards(const std::vector<std::string>& inputs, const std::string& out, int threads,
                        const Compression& c, const std::vector<std::string>& replaced,
                        const MergeFinish& finish) {
  if (inputs.empty()) throw InputError("merge: no input files");
  struct Shard {
    std::string path;
    std::unique_ptr<H5::H5File> file;
    ShardInfo info;
  };
  std::map<int, Shard> shards;
  std::string run;  // the run's options without the shard
  int count = 0;
  uint64_t total = 0;
  try {
    H5::Exception::dontPrint();
    std::vector<Shard> files;
    std::vector<ShardMember> members;
    std::vector<std::string> runs;  // each file's run without its shard
    for (const std::string& path : inputs) {
      const std::string kind = QuadsunFileKind(path);
      Shard s{path, std::make_unique<H5::H5File>(path, H5F_ACC_RDONLY), {}};
      H5::Group root = s.file->openGroup("/");
      ShardMember m{path, root.attrExists("complete"), 0, 0, ""};
      std::string r;
      if (root.attrExists("shards") && m.complete) {
        s.info = ReadShardInfo(root, 0);
        // The run's options but its shard must agree.
        const std::string full = ReadRunAttribute(root);
        r = full.substr(0, full.find(" shard="));
        m.shard = s.info.shard;
        m.shards = s.info.shards;
        m.run = kind + "\n" + r + "\n" + std::to_string(s.info.total) + "\n" +
                ReadStringDataset(root, "config_toml") +
                ReadStringDataset(root, "calibration_toml");
      }
      members.push_back(m);
      runs.push_back(r);
      files.push_back(std::move(s));
    }
    const std::vector<size_t> order = CheckShardSet(members);
    run = runs[order[0]];
    for (size_t i : order) shards.emplace(files[i].info.shard, std::move(files[i]));
    count = shards[0].info.shards;
    total = shards[0].info.total;
    const Scenario sc =
        ParseScenario(ReadStringDataset(shards[0].file->openGroup("/"), "config_toml"),
                      inputs[0] + " (stored scenario)");
    WriteHdf5File(out, [&](H5::H5File& f, H5::Group& root) {
      H5::Group r0 = shards[0].file->openGroup("/");
      const std::set<std::string> skip_attrs = {"created_utc",     "complete",     "rows_done",
                                                "shard",           "shards",       "first_index",
                                                "points_in_shard", "points_total", "run"};
      const uint64_t rows0 = shards[0].info.count;
      std::vector<std::string> tables;
      for (hsize_t i = 0; i < r0.getNumObjs(); ++i) {
        const std::string name = r0.getObjnameByIdx(i);
        if (std::find(replaced.begin(), replaced.end(), name) != replaced.end()) continue;
        bool table = false;
        if (r0.childObjType(name) == H5O_TYPE_DATASET) {
          H5::DataSpace sp = r0.openDataSet(name).getSpace();
          hsize_t dims[2] = {0, 0};
          table =
              sp.getSimpleExtentNdims() >= 1 && (sp.getSimpleExtentDims(dims), dims[0]) == rows0;
        }
        if (table) {
          tables.push_back(name);
        } else {  // the scenario, the axes ...: as they are
          H5Ocopy(r0.getId(), name.c_str(), root.getId(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
        }
      }
      for (const std::string& name : tables) {
        const StreamedDataset in0(r0, name, c);
        H5::DataSet d0 = r0.openDataSet(name);
        std::string units, columns;
        H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
        if (d0.attrExists("units")) d0.openAttribute("units").read(st, units);
        if (d0.attrExists("columns")) d0.openAttribute("columns").read(st, columns);
        StreamedDataset dst(root, name, d0.getDataType(), total, in0.cols(), units, columns, c);
        std::vector<unsigned char> buf;
        for (int i = 0; i < count; ++i) {
          H5::Group ri = shards[i].file->openGroup("/");
          const StreamedDataset in(ri, name, c);
          if (in.rows() != shards[i].info.count || in.cols() != in0.cols())
            throw InputError(shards[i].path + ": dataset " + name + " has the wrong shape");
          if (in.elem() != in0.elem())  // e.g. a float32 shard among float64 ones
            throw InputError(shards[i].path + ": dataset " + name + " has another type");
          for (size_t k = 0; k < in.rows(); k += kReadRows) {
            const size_t m = std::min<size_t>(kReadRows, in.rows() - k);
            buf.resize(m * in.cols() * in.elem());
            in.Read(k, m, buf.data());
            dst.Write(shards[i].info.first + k, m, buf.data(), threads);
          }
        }
      }
      for (unsigned i = 0; i < static_cast<unsigned>(r0.getNumAttrs()); ++i) {
        const std::string name = r0.openAttribute(i).getName();
        if (!skip_attrs.count(name)) CopyAttribute(r0, root, name);
      }
      WriteRunAttribute(root, run);  // without the shard
      if (finish) finish(f, root, sc);
    });
  } catch (const H5::Exception& e) {
    throw InputError("merge: cannot read the shards (" + e.getDetailMsg() + ")");
  }
  return total;
}

}  // namespace quadsun
