// Where a scenario named on the command line is: the path as given when it exists, else a
// scenario shipped with quadsun of that name (cli/commands.h, ShippedScenario).
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "cli/commands.h"

namespace quadsun::cli {
namespace {

namespace fs = std::filesystem;

// The folders that hold the shipped scenarios, in the order searched: the installed share folder
// beside the executable (P/bin/quadsun -> P/share/quadsun/scenarios), then the source tree's (a
// binary run from its build tree).
std::vector<fs::path> ScenarioFolders() {
  std::vector<fs::path> out;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec)
    out.push_back(exe.parent_path() / ".." / QUADSUN_INSTALL_DATADIR / "quadsun" / "scenarios");
  out.push_back(QUADSUN_SOURCE_SCENARIOS);
  return out;
}

}  // namespace

std::string ShippedScenario(const std::string& arg) {
  std::error_code ec;
  if (arg.empty() || fs::exists(arg, ec)) return arg;
  // "horyu4", "horyu4.toml", "diagnosis/grid" or the checkout's "scenarios/horyu4.toml".
  std::string name = arg;
  if (name.rfind("scenarios/", 0) == 0) name = name.substr(10);
  if (fs::path(name).is_absolute() || name.find("..") != std::string::npos) return arg;
  if (fs::path(name).extension() != ".toml") name += ".toml";
  for (const fs::path& dir : ScenarioFolders()) {
    const fs::path p = dir / name;
    if (fs::is_regular_file(p, ec)) return fs::weakly_canonical(p, ec).string();
  }
  return arg;  // the reader then says the file cannot be opened
}

}  // namespace quadsun::cli
