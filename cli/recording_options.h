#pragma once
// The options every command that reads a recording shares (calibrate, process, diagnose): the
// channel columns, the polarity, the row selection.
#include <CLI/CLI.hpp>
#include <string>

#include "sim/io/recording.h"
#include "sim/io/row_filter.h"

namespace quadsun::cli {

struct RecordingOptions {
  std::string channels;
  bool invert = false;
  double reference_V = 0;
  RowSelection rows;
  // The channel map these options describe (InputError for a bad --channels).
  ChannelMap Map() const;
};

// --channels, --invert, --reference-V, --where, --split. `role` says what --split even-odd keeps.
void AddRecordingOptions(CLI::App* sub, RecordingOptions& o, SplitRole role);

}  // namespace quadsun::cli
