#pragma once
// `quadsun reproduce`: regenerates, by simulation, the seed paper's headline results for the
// HORYU-IV sensor and returns them as a Markdown section (docs/reproduction.md, between the markers
// "<!-- BEGIN GENERATED -->" and "<!-- END GENERATED -->").
#include <string>

namespace quadsun {

struct ReproductionOptions {
  std::string scenario;              // base scenario (scenarios/horyu4.toml)
  int grid_n = 121;                  // attitude grid per axis over +-15 deg
  double saturation_fraction = 0.6;  // U_sat / G for results 3-4 (our assumption, see the doc)
  double crosstalk_k = 0.1;          // the paper: "exceeds 10 %"
  int threads = 0;
};

std::string RunReproduction(const ReproductionOptions& opt);

// Replaces the generated section of a Markdown file (atomically); InputError when the markers are
// missing.
void ReplaceGeneratedSection(const std::string& path, const std::string& section);

}  // namespace quadsun
