// quadsun reproduce [--scenario scenarios/horyu4.toml] [--doc docs/reproduction.md]
#include "sim/studies/reproduce.h"

#include <iostream>
#include <memory>

#include "cli/commands.h"

namespace quadsun::cli {

Action AddReproduce(CLI::App& app) {
  struct Opts {
    ReproductionOptions r;
    std::string doc;
  };
  auto o = std::make_shared<Opts>();
  o->r.scenario = "scenarios/horyu4.toml";
  CLI::App* sub =
      app.add_subcommand("reproduce", "Regenerate the paper's headline results by simulation");
  sub->add_option("--scenario", o->r.scenario, "Base scenario")
      ->default_val("scenarios/horyu4.toml");
  sub->add_option("--doc", o->doc,
                  "Markdown file whose generated section to rewrite (e.g. docs/reproduction.md)");
  sub->add_option("--grid", o->r.grid_n, "Attitude grid points per axis over +-15 deg")
      ->default_val(121);
  sub->add_option("--threads", o->r.threads, "OpenMP threads (0: default)");
  return [o]() {
    o->r.scenario = ShippedScenario(o->r.scenario);  // the default from any folder
    const std::string md = RunReproduction(o->r);
    if (!o->doc.empty()) ReplaceGeneratedSection(o->doc, md);
    std::cout << md;
    return 0;
  };
}

}  // namespace quadsun::cli
