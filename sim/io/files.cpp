#include "sim/io/files.h"

#include <H5Cpp.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "sim/io/errors.h"
#include "sim/io/hdf5_stream.h"  // RowsDone
#include "sim/io/hdf5_util.h"

namespace quadsun {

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
  WriteResumableHdf5File(path, false, {},
                         [&](H5::H5File& f, H5::Group& root, bool) { fill(f, root); });
}

void WriteResumableHdf5File(const std::string& path, bool resume,
                            const std::function<void(const H5::Group&)>& check,
                            const std::function<void(H5::H5File&, H5::Group&, bool)>& fill,
                            std::string* restarted) {
  const std::string tmp = path + ".tmp";
  bool resumed = resume && std::filesystem::exists(tmp);
  if (resumed) {  // read first: a run that is not this one's is refused and left in place
    H5::Exception::dontPrint();
    std::string why;
    try {
      if (!H5::H5File::isHdf5(tmp)) {
        why = "not an HDF5 file";
      } else {
        H5::H5File f(tmp, H5F_ACC_RDONLY);
        const H5::Group root = f.openGroup("/");
        if (RowsDone(root) == 0) why = "no block was finished";
        if (check && why.empty()) check(root);
      }
    } catch (const H5::Exception& e) {
      // Killed before its first flush: nothing in it can be used.
      why = "unreadable: " + e.getDetailMsg();
    }
    if (!why.empty()) {
      resumed = false;
      if (restarted) *restarted = tmp + " could not be continued (" + why + "): started afresh";
    }
  }
  WriteAtomically(path, [&](const std::string& tmp) {
    try {
      H5::Exception::dontPrint();
      H5::FileAccPropList fapl;
      fapl.setLibverBounds(H5F_LIBVER_V18, H5F_LIBVER_LATEST);
      H5::FileCreatPropList fcpl;  // the root group without object times
      H5Pset_obj_track_times(fcpl.getId(), false);
      H5::H5File f = resumed ? H5::H5File(tmp, H5F_ACC_RDWR, H5::FileCreatPropList::DEFAULT, fapl)
                             : H5::H5File(tmp, H5F_ACC_TRUNC, fcpl, fapl);
      H5::Group root = f.openGroup("/");
      if (!resumed) {
        const std::string when = CreatedUtc();  // the file's one timestamp (fixed length)
        H5::StrType st(H5::PredType::C_S1, when.size());
        root.createAttribute("created_utc", st, H5::DataSpace(H5S_SCALAR)).write(st, when);
      }
      fill(f, root, resumed);
      f.flush(H5F_SCOPE_GLOBAL);
      const int32_t one = 1;  // written last: the file is complete
      root.createAttribute("complete", H5::PredType::NATIVE_INT32, H5::DataSpace(H5S_SCALAR))
          .write(H5::PredType::NATIVE_INT32, &one);
      f.close();
    } catch (const H5::Exception& e) {
      // A temporary file that cannot be continued is removed (WriteAtomically): the next run
      // starts afresh.
      throw InputError(resumed ? tmp + ": cannot resume (" + e.getDetailMsg() +
                                     "); the temporary file was removed: run again"
                               : path + ": HDF5 write failed: " + e.getDetailMsg());
    }
  });
}

void RunGnuplot(const std::string& script, const std::string& png,
                const std::vector<std::string>& temporaries) {
  const std::string gp = png + ".gp", log = png + ".log";
  {
    std::ofstream g(gp);
    g << script;
  }
  const int rc = std::system(("gnuplot '" + gp + "' 2>'" + log + "'").c_str());
  std::error_code ec;
  std::filesystem::remove(gp, ec);
  for (const std::string& t : temporaries) std::filesystem::remove(t, ec);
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
