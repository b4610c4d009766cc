#include "sim/calibration/streamed_stats.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <vector>

namespace quadsun {
namespace {

constexpr int kDigitBits = 16;
constexpr size_t kBuckets = size_t{1} << kDigitBits;
constexpr size_t kCollectMax = size_t{1} << 20;

// Order-preserving key of a double (not NaN): negative values' bits inverted, positive values'
// sign bit set.
uint64_t Key(double v) {
  const uint64_t b = std::bit_cast<uint64_t>(v);
  return (b >> 63) ? ~b : b | (uint64_t{1} << 63);
}
double FromKey(uint64_t k) {
  return std::bit_cast<double>((k >> 63) ? k & ~(uint64_t{1} << 63) : ~k);
}

// The k-th smallest (0-based) of one set's values, found over passes.
struct Target {
  size_t k = 0;
  uint64_t prefix = 0;
  int bits = 0;     // high key bits resolved
  size_t cand = 0;  // values sharing the prefix (known after the first pass)
  bool collect = false, done = false;
  double value = NAN;
  std::vector<size_t> hist;
  std::vector<double> got;

  bool Matches(uint64_t key) const { return bits == 0 || (key >> (64 - bits)) == prefix; }
  void Begin() {
    collect = bits > 0 && cand <= kCollectMax;
    if (collect) {
      got.clear();
      got.reserve(cand);
    } else {
      hist.assign(kBuckets, 0);
    }
  }
  void Feed(double v) {
    const uint64_t key = Key(v);
    if (!Matches(key)) return;
    if (collect)
      got.push_back(v);
    else
      ++hist[(key >> (64 - bits - kDigitBits)) & (kBuckets - 1)];
  }
  void End() {
    if (collect) {
      std::nth_element(got.begin(), got.begin() + k, got.end());
      value = got[k];
      done = true;
      std::vector<double>().swap(got);
      return;
    }
    size_t below = 0, b = 0;
    while (below + hist[b] <= k) below += hist[b++];
    k -= below;
    cand = hist[b];
    prefix = (prefix << kDigitBits) | b;
    bits += kDigitBits;
    std::vector<size_t>().swap(hist);
    if (bits == 64) {  // every candidate has this key
      value = FromKey(prefix);
      done = true;
    }
  }
};

size_t Rank(double q, size_t n) {  // as ComputeStats: nearest rank
  return std::clamp<size_t>(static_cast<size_t>(std::ceil(q * n)), 1, n) - 1;
}

}  // namespace

MapStats StatsByPasses(const std::function<void(const MapBlockVisitor&)>& pass, double radius_deg,
                       double threshold_deg, int* passes) {
  struct Acc {
    size_t n = 0, failed = 0;
    double sum = 0, sq = 0, max = NAN;
    void Add(double v) {
      if (std::isnan(v)) {
        ++failed;
        return;
      }
      max = n == 0 ? v : std::max(max, v);
      ++n;
      sum += v;
      sq += v * v;
    }
  } acc[2];
  double bad_theta = INFINITY, max_theta = 0;
  Target t[4];  // fine P95, fine P99.7, radius P95, radius P99.7
  for (Target& x : t) x.Begin();
  pass([&](const double* e, const uint8_t* fine, const double* theta, size_t m) {
    for (size_t j = 0; j < m; ++j) {
      const bool in[2] = {fine[j] != 0, theta[j] <= radius_deg};
      for (int s = 0; s < 2; ++s) {
        if (!in[s]) continue;
        acc[s].Add(e[j]);
        if (!std::isnan(e[j])) {
          t[2 * s].Feed(e[j]);
          t[2 * s + 1].Feed(e[j]);
        }
      }
      max_theta = std::max(max_theta, theta[j]);
      if (std::isnan(e[j]) || e[j] >= threshold_deg) bad_theta = std::min(bad_theta, theta[j]);
    }
  });
  int count = 1;
  const double q[2] = {0.95, 0.997};
  for (int s = 0; s < 2; ++s)
    for (int i = 0; i < 2; ++i) {
      Target& x = t[2 * s + i];
      if (acc[s].n == 0) {
        x.done = true;
        continue;
      }
      x.k = Rank(q[i], acc[s].n);
      x.End();
    }
  auto open = [&] { return std::any_of(t, t + 4, [](const Target& x) { return !x.done; }); };
  while (open()) {
    for (Target& x : t)
      if (!x.done) x.Begin();
    pass([&](const double* e, const uint8_t* fine, const double* theta, size_t m) {
      for (size_t j = 0; j < m; ++j) {
        if (std::isnan(e[j])) continue;
        const bool in[2] = {fine[j] != 0, theta[j] <= radius_deg};
        for (int s = 0; s < 2; ++s)
          if (in[s])
            for (int i = 0; i < 2; ++i)
              if (!t[2 * s + i].done) t[2 * s + i].Feed(e[j]);
      }
    });
    ++count;
    for (Target& x : t)
      if (!x.done) x.End();
  }
  MapStats out;
  ErrorStats* st[2] = {&out.fine, &out.radius};
  for (int s = 0; s < 2; ++s) {
    st[s]->n = acc[s].n;
    st[s]->failed = acc[s].failed;
    if (acc[s].n == 0) continue;
    st[s]->mean = acc[s].sum / acc[s].n;
    st[s]->rms = std::sqrt(acc[s].sq / acc[s].n);
    st[s]->max = acc[s].max;
    st[s]->p95 = t[2 * s].value;
    st[s]->p997 = t[2 * s + 1].value;
  }
  out.fov_at_accuracy_deg = std::isfinite(bad_theta) ? bad_theta : max_theta;
  if (passes) *passes = count;
  return out;
}

}  // namespace quadsun
