#include "sim/io/recording.h"

#include <H5Cpp.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "models/sensor_model.h"
#include "sim/io/csv_table.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/format.h"

namespace quadsun {

ChannelMap ParseChannelMap(const std::string& spec) {
  ChannelMap m;
  bool seen[4] = {false, false, false, false};
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    if (eq != 1 || item.size() < 3 || item[0] < 'A' || item[0] > 'D')
      throw InputError("--channels '" + spec +
                       "': expected A=<column>,B=<column>,C=<column>,D=<column>");
    const int i = item[0] - 'A';
    if (seen[i])
      throw InputError("--channels '" + spec + "': channel " + item.substr(0, 1) + " given twice");
    seen[i] = true;
    m.columns[i] = item.substr(2);
  }
  for (int i = 0; i < 4; ++i)
    if (!seen[i])
      throw InputError("--channels '" + spec + "': channel " + std::string(1, char('A' + i)) +
                       " missing");
  return m;
}

Recording ReadRecordingCsv(const std::string& path, const RecordingReadOptions& o) {
  const bool require_signals = o.require_signals, skip_nan_rows = o.skip_nan_rows,
             require_sun = o.require_sun;
  const ChannelMap& map = o.map;
  const CsvTable t = ReadCsv(path);
  Recording rec;
  rec.path = path;
  auto need = [&](const char* name) {
    const int c = t.Column(name);
    if (c < 0) throw InputError(path + ":1: missing column '" + std::string(name) + "'");
    return c;
  };
  rec.has_sun =
      require_sun || t.Column("sun_x") >= 0 || t.Column("sun_y") >= 0 || t.Column("sun_z") >= 0;
  const int cx = rec.has_sun ? need("sun_x") : -1, cy = rec.has_sun ? need("sun_y") : -1,
            cz = rec.has_sun ? need("sun_z") : -1;
  const int ct = t.Column("t");
  int ch[4] = {-1, -1, -1, -1};
  if (require_signals) {
    for (int i = 0; i < 4; ++i) ch[i] = need(map.columns[i].c_str());
  }
  if (t.Rows() == 0) throw InputError(path + ": no data rows");
  auto finite = [&](size_t r, int c) {
    const double v = t.Number(r, c);
    if (!std::isfinite(v)) {
      std::ostringstream m;
      m << path << ":" << t.row_line[r] << ": column '" << t.header[c] << "': not finite";
      throw InputError(m.str());
    }
    return v;
  };
  // A row with an empty or NaN field among the used columns (skip_nan_rows): its reason, or "".
  std::vector<int> used;
  if (rec.has_sun) used = {cx, cy, cz};
  if (ct >= 0) used.push_back(ct);
  for (int i = 0; i < 4 && require_signals; ++i) used.push_back(ch[i]);
  auto nan_field = [&](size_t r) -> std::string {
    for (int c : used) {
      const std::string_view cell = t.Cell(r, c);
      const bool empty = cell.find_first_not_of(" \t\r") == std::string_view::npos;
      if (empty || std::isnan(std::strtod(cell.data(), nullptr)))
        return path + ":" + std::to_string(t.row_line[r]) + ": column '" + t.header[c] +
               "': " + (empty ? "empty" : "NaN") + " (row skipped)";
    }
    return "";
  };
  std::vector<size_t> kept;
  for (size_t r = 0; r < t.Rows(); ++r) {
    if (skip_nan_rows) {
      std::string why = nan_field(r);
      if (!why.empty()) {
        rec.skipped.push_back(std::move(why));
        continue;
      }
    }
    const Eigen::Vector3d s = rec.has_sun
                                  ? Eigen::Vector3d(finite(r, cx), finite(r, cy), finite(r, cz))
                                  : Eigen::Vector3d::UnitZ();
    std::ostringstream where;
    where << path << ":" << t.row_line[r] << ": ";
    if (!(s.z() > 0))
      throw InputError(where.str() + "column 'sun_z': sun behind the sensor (sz <= 0)");
    if (std::abs(s.norm() - 1) > kUnitNormTol)
      throw InputError(where.str() + "columns sun_x,sun_y,sun_z: not a unit vector (norm " +
                       FormatShortest(s.norm()) + ")");
    rec.sun.push_back(s);
    kept.push_back(r);
    if (ct >= 0) rec.t_s.push_back(finite(r, ct));
    if (require_signals) {
      Channels c;
      for (int i = 0; i < 4; ++i) {
        c[i] = finite(r, ch[i]);
        if (map.invert) c[i] = map.reference_V - c[i];
      }
      rec.signals.push_back(c);
    }
    rec.line.push_back(t.row_line[r]);
  }
  // Auxiliary columns: every other column numeric and finite in all kept rows.
  for (size_t c = 0; c < t.header.size(); ++c) {
    if (std::find(used.begin(), used.end(), int(c)) != used.end() || t.header[c].empty()) continue;
    std::vector<double> v;
    v.reserve(kept.size());
    for (size_t r : kept) {
      const std::string_view cell = t.Cell(r, c);  // NUL-terminated in place
      char* end = nullptr;
      const double x = std::strtod(cell.data(), &end);
      if (end == cell.data() || end[std::strspn(end, " \t\r")] != '\0' || !std::isfinite(x)) break;
      v.push_back(x);
    }
    if (v.size() == kept.size() && !kept.empty()) rec.aux[t.header[c]] = std::move(v);
  }
  return rec;
}

namespace {

// Reads a dataset of `cols` columns (1-D when cols == 1) into row-major doubles.
bool ReadColumns(H5::H5File& f, const std::string& name, size_t cols, std::vector<double>& out,
                 size_t& rows) {
  if (!f.nameExists(name)) return false;
  H5::DataSet ds = f.openDataSet(name);
  H5::DataSpace sp = ds.getSpace();
  const int rank = sp.getSimpleExtentNdims();
  hsize_t dims[2] = {0, 1};
  sp.getSimpleExtentDims(dims);
  if (!((cols == 1 && rank == 1) || (rank == 2 && dims[1] == cols)))
    throw InputError(f.getFileName() + ": dataset '" + name + "' must have " +
                     std::to_string(cols) + " column(s)");
  rows = dims[0];
  out.resize(rows * cols);
  if (rows > 0) ds.read(out.data(), H5::PredType::NATIVE_DOUBLE);
  return true;
}

}  // namespace

namespace {

// Auxiliary columns of an HDF5 recording: the other 1-D numeric datasets of the root with one value
// per row (n), at the kept rows (rec.line holds their row numbers).
void ReadAuxDatasets(H5::H5File& f, size_t n, const ChannelMap& map, Recording& rec) {
  std::vector<std::string> used = {"sun", "sun_x", "sun_y", "sun_z", "signals", "t"};
  for (const std::string& c : map.columns) used.push_back(c);
  for (hsize_t i = 0; i < f.getNumObjs(); ++i) {
    const std::string name = f.getObjnameByIdx(i);
    if (std::find(used.begin(), used.end(), name) != used.end()) continue;
    if (f.childObjType(name) != H5O_TYPE_DATASET) continue;
    H5::DataSet ds = f.openDataSet(name);
    if (ds.getTypeClass() != H5T_FLOAT && ds.getTypeClass() != H5T_INTEGER) continue;
    H5::DataSpace sp = ds.getSpace();
    hsize_t dims[2] = {0, 0};
    if (sp.getSimpleExtentNdims() != 1) continue;
    sp.getSimpleExtentDims(dims);
    if (dims[0] != n) continue;
    std::vector<double> all(n), v;
    if (n > 0) ds.read(all.data(), H5::PredType::NATIVE_DOUBLE);
    for (int k : rec.line) v.push_back(all[k]);
    if (std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }))
      rec.aux[name] = std::move(v);
  }
}

// The HDF5 reader proper; runs in a child process (ReadRecordingHdf5).
Recording ReadHdf5InProcess(const std::string& path, const RecordingReadOptions& o) {
  const bool require_signals = o.require_signals, skip_nan_rows = o.skip_nan_rows,
             require_sun = o.require_sun;
  const ChannelMap& map = o.map;
  Recording rec;
  rec.path = path;
  try {
    H5::Exception::dontPrint();
    if (!H5::H5File::isHdf5(path)) throw InputError(path + ": not an HDF5 file");
    H5::H5File f(path, H5F_ACC_RDONLY);
    std::vector<double> sun, sig, t, col;
    size_t n = 0, m = 0;
    rec.has_sun = require_sun || f.nameExists("sun") || f.nameExists("sun_x") ||
                  f.nameExists("sun_y") || f.nameExists("sun_z");
    if (!rec.has_sun) {  // the length from the signals
      if (!ReadColumns(f, "signals", 4, col, n) && !ReadColumns(f, map.columns[0], 1, col, n))
        throw InputError(path + ": missing dataset '" + map.columns[0] + "'");
      sun.assign(n * 3, 0);
      for (size_t k = 0; k < n; ++k) sun[k * 3 + 2] = 1;
    } else if (!ReadColumns(f, "sun", 3, sun, n)) {
      const char* names[3] = {"sun_x", "sun_y", "sun_z"};
      for (int c = 0; c < 3; ++c) {
        if (!ReadColumns(f, names[c], 1, col, m))
          throw InputError(path + ": missing dataset '" + names[c] + "'");
        if (c == 0) {
          n = m;
          sun.assign(n * 3, 0);
        }
        if (m != n) throw InputError(path + ": dataset '" + names[c] + "' length differs");
        for (size_t k = 0; k < n; ++k) sun[k * 3 + c] = col[k];
      }
    }
    if (require_signals && !ReadColumns(f, "signals", 4, sig, m)) {
      sig.assign(n * 4, 0);
      for (int c = 0; c < 4; ++c) {
        if (!ReadColumns(f, map.columns[c], 1, col, m))
          throw InputError(path + ": missing dataset '" + map.columns[c] + "'");
        if (m != n) throw InputError(path + ": dataset '" + map.columns[c] + "' length differs");
        for (size_t k = 0; k < n; ++k) sig[k * 4 + c] = col[k];
      }
    } else if (require_signals && m != n) {
      throw InputError(path + ": dataset 'signals' length differs from 'sun'");
    }
    const bool has_t = ReadColumns(f, "t", 1, t, m);
    if (has_t && m != n) throw InputError(path + ": dataset 't' length differs");
    if (n == 0) throw InputError(path + ": no samples");
    const char* cn[3] = {"sun_x", "sun_y", "sun_z"};
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d s(sun[k * 3], sun[k * 3 + 1], sun[k * 3 + 2]);
      const std::string where = path + ": row " + std::to_string(k) + ": ";
      if (skip_nan_rows) {
        std::string why;
        for (int c = 0; c < 3 && why.empty(); ++c)
          if (std::isnan(s[c])) why = cn[c];
        if (has_t && why.empty() && std::isnan(t[k])) why = "t";
        for (int i = 0; i < 4 && require_signals && why.empty(); ++i)
          if (std::isnan(sig[k * 4 + i])) why = map.columns[i];
        if (!why.empty()) {
          rec.skipped.push_back(where + "column '" + why + "': NaN (row skipped)");
          continue;
        }
      }
      for (int c = 0; c < 3; ++c)
        if (!std::isfinite(s[c])) throw InputError(where + "column '" + cn[c] + "': not finite");
      if (!(s.z() > 0)) throw InputError(where + "column 'sun_z': sun behind the sensor (sz <= 0)");
      if (std::abs(s.norm() - 1) > kUnitNormTol)
        throw InputError(where + "sun_x,sun_y,sun_z: not a unit vector");
      rec.sun.push_back(s);
      rec.line.push_back(static_cast<int>(k));
      if (has_t) rec.t_s.push_back(t[k]);
      if (require_signals) {
        Channels c;
        for (int i = 0; i < 4; ++i) {
          c[i] = sig[k * 4 + i];
          if (!std::isfinite(c[i]))
            throw InputError(where + "column '" + map.columns[i] + "': not finite");
          if (map.invert) c[i] = map.reference_V - c[i];
        }
        rec.signals.push_back(c);
      }
    }
    ReadAuxDatasets(f, n, map, rec);
  } catch (const H5::Exception& e) {
    throw InputError(path + ": cannot read HDF5, truncated or corrupt (" + e.getDetailMsg() + ")");
  }
  return rec;
}

// A byte stream over a pipe: what the child sends back.
struct Wire {
  std::string buf;
  size_t at = 0;
  template <class T>
  void Put(const T& v) {
    buf.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void PutString(const std::string& x) {
    Put<uint64_t>(x.size());
    buf += x;
  }
  template <class T>
  T Get() {
    T v{};
    if (at + sizeof v > buf.size()) throw std::out_of_range("short");
    std::memcpy(&v, buf.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
  std::string GetString() {
    const uint64_t n = Get<uint64_t>();
    if (at + n > buf.size()) throw std::out_of_range("short");
    std::string x = buf.substr(at, n);
    at += n;
    return x;
  }
};

std::string Serialise(const Recording& r) {
  Wire w;
  w.Put<uint8_t>(0);
  w.Put<uint64_t>(r.sun.size());
  w.Put<uint8_t>(!r.t_s.empty());
  w.Put<uint8_t>(!r.signals.empty());
  for (size_t k = 0; k < r.sun.size(); ++k) {
    for (int c = 0; c < 3; ++c) w.Put(r.sun[k][c]);
    if (!r.t_s.empty()) w.Put(r.t_s[k]);
    if (!r.signals.empty())
      for (double v : r.signals[k]) w.Put(v);
    w.Put<int32_t>(r.line[k]);
  }
  w.Put<uint64_t>(r.skipped.size());
  for (const auto& x : r.skipped) w.PutString(x);
  w.Put<uint8_t>(r.has_sun);
  w.Put<uint64_t>(r.aux.size());
  for (const auto& [name, v] : r.aux) {
    w.PutString(name);
    for (double x : v) w.Put(x);
  }
  return w.buf;
}

Recording Deserialise(Wire& w, const std::string& path) {
  Recording r;
  r.path = path;
  const uint64_t n = w.Get<uint64_t>();
  const bool has_t = w.Get<uint8_t>(), has_sig = w.Get<uint8_t>();
  for (uint64_t k = 0; k < n; ++k) {
    Eigen::Vector3d s;
    for (int c = 0; c < 3; ++c) s[c] = w.Get<double>();
    r.sun.push_back(s);
    if (has_t) r.t_s.push_back(w.Get<double>());
    if (has_sig) {
      Channels ch;
      for (double& v : ch) v = w.Get<double>();
      r.signals.push_back(ch);
    }
    r.line.push_back(w.Get<int32_t>());
  }
  const uint64_t m = w.Get<uint64_t>();
  for (uint64_t i = 0; i < m; ++i) r.skipped.push_back(w.GetString());
  r.has_sun = w.Get<uint8_t>();
  const uint64_t na = w.Get<uint64_t>();
  for (uint64_t i = 0; i < na; ++i) {
    const std::string name = w.GetString();
    std::vector<double>& v = r.aux[name];
    for (uint64_t k = 0; k < n; ++k) v.push_back(w.Get<double>());
  }
  return r;
}

}  // namespace

Recording ReadRecordingHdf5(const std::string& path, const RecordingReadOptions& o) {
  // libhdf5 1.10 can crash on a corrupt file (fuzzing found a SEGV inside H5Lexists,
  // tests/fuzz/regressions/recording_hdf5/): the file is read in a child process, so a crash there
  // becomes a one-line error instead of taking quadsun down.
  int fd[2];
  if (pipe(fd) != 0) throw InputError(path + ": cannot read HDF5 (pipe failed)");
  const pid_t pid = fork();
  if (pid < 0) {
    close(fd[0]);
    close(fd[1]);
    throw InputError(path + ": cannot read HDF5 (fork failed)");
  }
  if (pid == 0) {  // child: read, send, _exit (no destructors of the parent's state)
    close(fd[0]);
    // Default actions for crash signals: a libhdf5 crash ends the child by the signal, in every
    // build (ASan's or libFuzzer's handlers would report it as their own and write artifacts).
    for (const int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(sig, SIG_DFL);
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) dup2(null, 2);  // the library's own diagnostics stay out of the one-line error
    std::string out;
    try {
      out = Serialise(ReadHdf5InProcess(path, o));
    } catch (const InputError& e) {
      Wire w;
      w.Put<uint8_t>(1);
      w.PutString(e.what());
      out = w.buf;
    } catch (const std::exception& e) {
      Wire w;
      w.Put<uint8_t>(1);
      w.PutString(path + ": cannot read HDF5 (" + e.what() + ")");
      out = w.buf;
    }
    for (size_t done = 0; done < out.size();) {
      const ssize_t k = write(fd[1], out.data() + done, out.size() - done);
      if (k <= 0) _exit(3);
      done += static_cast<size_t>(k);
    }
    _exit(0);
  }
  close(fd[1]);
  Wire w;
  char chunk[1 << 16];
  for (ssize_t k; (k = read(fd[0], chunk, sizeof chunk)) != 0;) {
    if (k < 0) {
      if (errno == EINTR) continue;
      break;
    }
    w.buf.append(chunk, static_cast<size_t>(k));
  }
  close(fd[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  try {
    if (clean && w.Get<uint8_t>() == 0) return Deserialise(w, path);
    if (clean) {
      w.at = 1;
      throw InputError(w.GetString());
    }
  } catch (const std::out_of_range&) {
  }
  throw InputError(path + ": cannot read HDF5, corrupt file (the HDF5 library " +
                   (WIFSIGNALED(status) ? "crashed with signal " + std::to_string(WTERMSIG(status))
                                        : std::string("failed")) +
                   " reading it)");
}

void CheckChannelMap(const ChannelMap& map) {
  if (map.invert && !(map.reference_V > 0))
    throw InputError(
        "--invert needs --reference-V: the reference voltage the raw outputs are subtracted "
        "from (signal = reference - raw), > 0 V");
}

Recording ReadRecording(const std::string& path, const RecordingReadOptions& o) {
  CheckChannelMap(o.map);
  return IsHdf5Path(path) ? ReadRecordingHdf5(path, o) : ReadRecordingCsv(path, o);
}

}  // namespace quadsun
