#pragma once
// One function per subcommand: each registers its options on the app and returns the action.
#include <CLI/CLI.hpp>
#include <functional>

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

}  // namespace quadsun::cli
