#pragma once
// A progress line on stderr for the long commands (diagnose, simulate, errormap, calibrate,
// process): "quadsun diagnose: round 2: detector_offset (3/14), 4.2 s", rewritten in place every
// quarter second once the command has run for a second. Only on a terminal and without --quiet
// (a log or a pipe gets the one summary line the command prints at its end); the line is cleared
// when the command ends.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace quadsun::cli {

class ProgressLine {
 public:
  ProgressLine(std::string command, bool quiet);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  void Stage(const std::string& stage);  // thread-safe
  void Done();  // stops and clears the line (before the command's own summary); idempotent

 private:
  void Loop();
  std::string command_, stage_;
  bool active_ = false, stop_ = false, printed_ = false, done_ = false;
  std::chrono::steady_clock::time_point t0_;
  std::mutex m_;
  std::condition_variable cv_;
  std::thread ticker_;
};

// "done/total points, R M points/s, ETA T s" for the streamed sweeps (or "designs, R designs/s"
// for a trade study): the rate over the blocks this run computed (a resumed run's first report is
// its origin).
class PointRate {
 public:
  PointRate() = default;
  // The unit counted, and the rate's scale and its prefix (1e6, "M " for points).
  PointRate(std::string unit, double scale, std::string prefix)
      : unit_(std::move(unit)), scale_(scale), prefix_(std::move(prefix)) {}
  std::string operator()(size_t done, size_t total);

 private:
  std::string unit_ = "points";
  double scale_ = 1e6;
  std::string prefix_ = "M ";
  bool started_ = false;
  size_t done0_ = 0;
  std::chrono::steady_clock::time_point t0_;
};

// Installs handlers for SIGINT and SIGTERM that set the returned flag (the long runs stop after
// the block or design in progress and keep what they finished for --resume).
const std::atomic<bool>& StopOnSignal();

}  // namespace quadsun::cli
