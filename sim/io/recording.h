#pragma once
// Recordings: CSV with header t,sun_x,sun_y,sun_z,A,B,C,D (t optional, other columns ignored; the
// sun vector is the truth in the sensor frame, unit, sz > 0; signals in volts or counts).
#include <Eigen/Core>
#include <array>
#include <map>
#include <string>
#include <vector>

#include "models/electronics.h"

namespace quadsun {

struct Recording {
  std::string path;
  std::vector<double> t_s;  // empty when the file has no t column
  // The truth; without sun columns (read with require_sun = false) has_sun is false and every sun
  // vector is +z, a placeholder (truthless diagnosis of in-orbit telemetry t,A,B,C,D).
  bool has_sun = true;
  std::vector<Eigen::Vector3d> sun;
  std::vector<Channels> signals;     // empty when read with require_signals = false
  std::vector<int> line;             // source line of each sample
  std::vector<std::string> skipped;  // rows left out (skip_nan_rows), each "file:line: reason"
  // Other numeric columns (e.g. temp_C), one value per kept sample, by column name. A CSV column
  // with a non-numeric field, or an HDF5 dataset of another length or rank, is not kept.
  std::map<std::string, std::vector<double>> aux;
};

// Column names and polarity of a recording's four channels (calibrate/diagnose --channels,
// --invert): signal_i = invert ? reference_V - raw_i : raw_i.
struct ChannelMap {
  std::array<std::string, 4> columns{"A", "B", "C", "D"};
  bool invert = false;
  double reference_V = 0;
};
// Parses "A=V4,B=V2,C=V3,D=V1" (every channel once); InputError otherwise.
ChannelMap ParseChannelMap(const std::string& spec);
// InputError naming --reference-V when the map inverts without a reference > 0 (every sample would
// read as dark). ReadRecording calls it; so does any other source of recorded signals.
void CheckChannelMap(const ChannelMap& map);

// How a recording is read.
struct RecordingReadOptions {
  // false: the channels are not read (`signals` empty; the sun vectors of an attitude file).
  bool require_signals = true;
  ChannelMap map;  // the channels' columns and polarity
  // Strict (false): any non-numeric, non-finite, non-unit (|norm - 1| > 1e-6) or sz <= 0 row is
  // an error naming file, line and column. true: a row whose used field is empty or NaN is left
  // out and recorded in `skipped` instead (the diagnosis counts them); infinities, text and bad
  // sun vectors stay errors.
  bool skip_nan_rows = false;
  // false: sun columns are optional (has_sun false without them; read and checked as usual when
  // present).
  bool require_sun = true;
};

Recording ReadRecordingCsv(const std::string& path, const RecordingReadOptions& o = {});

// HDF5 recordings: 1-D datasets named like the CSV columns (t optional, sun_x, sun_y, sun_z and the
// channel names), or quadsun simulate's own layout (/sun n x 3, /signals n x 4, /t). The same
// checks as the CSV reader; rows are numbered from 0 in messages.
Recording ReadRecordingHdf5(const std::string& path, const RecordingReadOptions& o = {});
// By extension: .h5/.hdf5 -> HDF5, otherwise CSV. An inverting map needs reference_V > 0
// (InputError naming --reference-V: without it every sample would read as dark).
Recording ReadRecording(const std::string& path, const RecordingReadOptions& o = {});

}  // namespace quadsun
