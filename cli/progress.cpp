#include "cli/progress.h"

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <sstream>

namespace quadsun::cli {

ProgressLine::ProgressLine(std::string command, bool quiet)
    : command_(std::move(command)), t0_(std::chrono::steady_clock::now()) {
  active_ = !quiet && isatty(STDERR_FILENO);
  if (active_) ticker_ = std::thread([this] { Loop(); });
}

ProgressLine::~ProgressLine() { Done(); }

void ProgressLine::Done() {
  if (!active_ || done_) return;
  done_ = true;
  {
    std::lock_guard<std::mutex> l(m_);
    stop_ = true;
  }
  cv_.notify_all();
  ticker_.join();
  if (printed_) std::fputs("\r\033[K", stderr);
}

void ProgressLine::Stage(const std::string& stage) {
  if (!active_) return;
  std::lock_guard<std::mutex> l(m_);
  stage_ = stage;
}

void ProgressLine::Loop() {
  std::unique_lock<std::mutex> l(m_);
  while (!cv_.wait_for(l, std::chrono::milliseconds(250), [this] { return stop_; })) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    if (s < 1.0) continue;
    std::fprintf(stderr, "\r\033[K%s: %s, %.1f s", command_.c_str(), stage_.c_str(), s);
    std::fflush(stderr);
    printed_ = true;
  }
}

std::string PointRate::operator()(size_t done, size_t total) {
  const auto now = std::chrono::steady_clock::now();
  std::ostringstream m;
  m.precision(3);
  m << done << "/" << total << " " << unit_;
  if (!started_) {
    started_ = true;
    done0_ = done;
    t0_ = now;
    return m.str();
  }
  const double s = std::chrono::duration<double>(now - t0_).count();
  const double rate = (done - done0_) / std::max(s, 1e-9);
  m << ", " << rate / scale_ << " " << prefix_ << unit_ << "/s, ETA "
    << (total - done) / std::max(rate, 1e-9) << " s";
  return m.str();
}

namespace {
std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int) { g_stop.store(true); }
}  // namespace

const std::atomic<bool>& StopOnSignal() {
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
  return g_stop;
}

}  // namespace quadsun::cli
