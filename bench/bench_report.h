#pragma once
// Shared main for quadsun benchmarks: runs Google Benchmark with repetitions (median quoted), then
// prints each benchmark's median time per item and its ratio to a reference benchmark measured in
// the same run.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace quadsun::bench {

class MedianCollector : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      // The median aggregate when repeated; the single run otherwise (reported first, overwritten).
      if ((r.run_type == Run::RT_Aggregate && r.aggregate_name == "median") ||
          r.run_type == Run::RT_Iteration) {
        const auto it = r.counters.find("items_per_second");
        if (it != r.counters.end() && it->second.value > 0)
          ns_per_item[r.run_name.function_name +
                      (r.run_name.args.empty() ? "" : "/" + r.run_name.args)] =
              1e9 / it->second.value;
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> ns_per_item;
};

// reference: the benchmark name every other is compared with; unit: what an item is.
inline int RunWithRatios(int argc, char** argv, const std::string& reference, const char* unit) {
  std::vector<char*> args(argv, argv + argc);
  bool has_reps = false;
  for (int i = 1; i < argc; ++i)
    has_reps = has_reps || std::string(argv[i]).find("repetitions") != std::string::npos;
  std::string reps = "--benchmark_repetitions=5", agg = "--benchmark_report_aggregates_only=true";
  if (!has_reps) {
    args.push_back(reps.data());
    args.push_back(agg.data());
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  MedianCollector rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  benchmark::Shutdown();
  std::printf(
      "\nmedians (ns per %s) and ratio = reference time / time, reference '%s' in this run:\n",
      unit, reference.c_str());
  const auto ref = rep.ns_per_item.find(reference);
  for (const auto& [name, ns] : rep.ns_per_item) {
    if (ref != rep.ns_per_item.end())
      std::printf("  %-48s %12.1f ns   ratio %10.1fx\n", name.c_str(), ns, ref->second / ns);
    else
      std::printf("  %-48s %12.1f ns\n", name.c_str(), ns);
  }
  return 0;
}

}  // namespace quadsun::bench
