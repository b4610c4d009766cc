#pragma once
// One function per subcommand: each registers its options on the app and returns the action.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace quadsun::cli {

using Action = std::function<int()>;
Action AddSimulate(CLI::App& app);
Action AddGeometry(CLI::App& app);
Action AddCalibrate(CLI::App& app);
Action AddErrormap(CLI::App& app);
Action AddReproduce(CLI::App& app);
Action AddTrade(CLI::App& app);
Action AddMerge(CLI::App& app);
Action AddTestvectors(CLI::App& app);
Action AddDiagnose(CLI::App& app);
Action AddConceal(CLI::App& app);
Action AddProcess(CLI::App& app);

// A scenario argument: the path as given when it exists, else the scenario shipped with quadsun of
// that name ("horyu4", "horyu4.toml", "diagnosis/grid", or a checkout-relative
// "scenarios/horyu4.toml" run from another folder) from the installed share folder
// (P/share/quadsun/scenarios beside P/bin/quadsun) or the source tree's; else as given (the reader
// then reports it).
std::string ShippedScenario(const std::string& arg);

}  // namespace quadsun::cli
