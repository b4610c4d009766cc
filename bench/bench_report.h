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

// references: the benchmark names every other is compared with (ratio = reference time / time);
// unit: what an item is.
// The medians, by name, go to `medians` when given.
inline int RunWithRatios(int argc, char** argv, const std::vector<std::string>& references,
                         const char* unit, std::map<std::string, double>* medians = nullptr) {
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
      "\nmedians (ns per %s); ratio = reference time / time, references measured in this run:\n",
      unit);
  for (const auto& [name, ns] : rep.ns_per_item) {
    std::printf("  %-40s %12.1f ns", name.c_str(), ns);
    for (const auto& r : references) {
      const auto ref = rep.ns_per_item.find(r);
      if (ref != rep.ns_per_item.end()) std::printf("   %9.3gx vs %s", ref->second / ns, r.c_str());
    }
    std::printf("\n");
  }
  if (medians) *medians = rep.ns_per_item;
  return 0;
}

}  // namespace quadsun::bench
