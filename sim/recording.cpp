#include "sim/recording.h"

#include <cmath>
#include <sstream>

#include "models/sensor_model.h"
#include "sim/csv_table.h"
#include "sim/errors.h"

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

Recording ReadRecordingCsv(const std::string& path, bool require_signals, const ChannelMap& map) {
  const CsvTable t = ReadCsv(path);
  Recording rec;
  rec.path = path;
  auto need = [&](const char* name) {
    const int c = t.Column(name);
    if (c < 0) throw InputError(path + ":1: missing column '" + std::string(name) + "'");
    return c;
  };
  const int cx = need("sun_x"), cy = need("sun_y"), cz = need("sun_z");
  const int ct = t.Column("t");
  int ch[4] = {-1, -1, -1, -1};
  if (require_signals) {
    for (int i = 0; i < 4; ++i) ch[i] = need(map.columns[i].c_str());
  }
  if (t.rows.empty()) throw InputError(path + ": no data rows");
  auto finite = [&](size_t r, int c) {
    const double v = t.Number(r, c);
    if (!std::isfinite(v)) {
      std::ostringstream m;
      m << path << ":" << t.row_line[r] << ": column '" << t.header[c] << "': not finite";
      throw InputError(m.str());
    }
    return v;
  };
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const Eigen::Vector3d s(finite(r, cx), finite(r, cy), finite(r, cz));
    std::ostringstream where;
    where << path << ":" << t.row_line[r] << ": ";
    if (!(s.z() > 0))
      throw InputError(where.str() + "column 'sun_z': sun behind the sensor (sz <= 0)");
    if (std::abs(s.norm() - 1) > kUnitNormTol)
      throw InputError(where.str() + "columns sun_x,sun_y,sun_z: not a unit vector (norm " +
                       std::to_string(s.norm()) + ")");
    rec.sun.push_back(s);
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
  return rec;
}

}  // namespace quadsun
