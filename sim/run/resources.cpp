#include "sim/run/resources.h"

#include <malloc.h>
#include <sys/resource.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/hdf5_stream.h"

namespace quadsun {

namespace {
std::string Bytes(double b) {
  std::ostringstream o;
  o.precision(3);
  if (b >= 1e9)
    o << b / 1e9 << " GB";
  else if (b >= 1e6)
    o << b / 1e6 << " MB";
  else
    o << b / 1e3 << " kB";
  return o.str();
}
}  // namespace

std::string SweepEstimate::Summary() const {
  std::ostringstream o;
  o.precision(3);
  o << points << " points, ~" << Bytes(memory_bytes) << " of memory, <= " << Bytes(output_bytes)
    << " of output, ~" << seconds << " s";
  return o.str();
}

SweepEstimate EstimateSweep(const AttitudeSpec& spec, double points, SweepJob job, bool areas,
                            const std::string& out) {
  SweepEstimate e;
  e.points = points;
  const bool h5 = IsHdf5Path(out);
  if (job == SweepJob::kSimulate) {
    e.memory_bytes = 170e6 + (BlockwiseAttitudes(spec) ? 0.0 : 40 * points);
    e.output_bytes = points * (h5 ? (areas ? 232 : 152) : (areas ? 520 : 290));
    e.seconds = points * (areas ? 0.8e-6 : 0.6e-6);
  } else {
    // Streamed (sim/calibration/errormap_stream.h): block buffers, the PNG preview (<= 1024^2
    // points), the statistics' selection (<= 34 MB); 49 B per point of uncompressed output.
    e.memory_bytes = 250e6 + (BlockwiseAttitudes(spec) ? 0.0 : 40 * points);
    e.output_bytes = points * 49;
    e.seconds = points * 0.4e-6;  // 0.36 us at 4e6, 0.38 us at 1e8 and 4e8 (stream_bench)
  }
  return e;
}

void KeepLargeFreedBlocks() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

double PeakResidentMemory_MB() {
  rusage ru{};
  return getrusage(RUSAGE_SELF, &ru) == 0 ? ru.ru_maxrss / 1024.0 : 0.0;
}

double ShardPoints(double points, const std::string& shard) {
  if (shard.empty()) return points;
  int i = 0, n = 1;
  ParseShard(shard, i, n);
  return std::ceil(points / n);
}

double AvailableMemoryBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key, unit;
  double kb = 0;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb * 1024;
  return 0;
}

void CheckSweepResources(const SweepEstimate& e, const std::string& out, bool force) {
  if (force) return;
  const std::string head = "the sweep would need " + e.Summary() + ": ";
  const std::string tail = " (reduce the attitude set, or --force to try anyway)";
  if (e.points > kMaxSweepPoints) {
    std::ostringstream m;
    m << head << "more than the limit of " << kMaxSweepPoints << " points" << tail;
    throw InputError(m.str());
  }
  if (const double avail = AvailableMemoryBytes(); avail > 0 && e.memory_bytes > 0.9 * avail)
    throw InputError(head + "more memory than the " + Bytes(avail) + " available" + tail);
  std::error_code ec;
  const std::filesystem::path dir =
      std::filesystem::absolute(std::filesystem::path(out), ec).parent_path();
  const auto space = std::filesystem::space(dir, ec);
  if (!ec && e.output_bytes > double(space.available))
    throw InputError(head + "more than the " + Bytes(double(space.available)) + " free in " +
                     dir.string() + tail);
}

}  // namespace quadsun
