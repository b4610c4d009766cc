#include "cli/recording_options.h"

namespace quadsun::cli {

ChannelMap RecordingOptions::Map() const {
  ChannelMap map = channels.empty() ? ChannelMap{} : ParseChannelMap(channels);
  map.invert = invert;
  map.reference_V = reference_V;
  return map;
}

void AddRecordingOptions(CLI::App* sub, RecordingOptions& o, SplitRole role) {
  sub->add_option("--channels", o.channels, "Recording columns of A..D, e.g. A=V4,B=V2,C=V3,D=V1");
  sub->add_flag("--invert", o.invert, "Recorded channels are inverted: signal = reference - raw");
  sub->add_option("--reference-V", o.reference_V, "Reference voltage for --invert [V]");
  sub->add_option("--where", o.rows.where,
                  "Keep the samples where this expression is true, e.g. 'abs(alpha_x_deg) <= 20 "
                  "&& t > 5' (columns: A..D, t, sun_x..z, alpha_x_deg, alpha_y_deg, theta_deg, "
                  "row, line and the file's other numeric columns)");
  sub->add_option("--split", o.rows.split,
                  std::string("Keep every other line of a column: even:COLUMN, odd:COLUMN, or "
                              "even-odd:COLUMN (") +
                      (role == SplitRole::kTrain ? "here: the even lines, the training half"
                                                 : "here: the odd lines, the held-out half") +
                      ")");
  sub->add_flag("--average-repeats", o.rows.average_repeats,
                "After the selection, average each run of consecutive samples on one direction "
                "(a turntable's repeats) into one sample");
}

}  // namespace quadsun::cli
