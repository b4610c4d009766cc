// quadsun: simulator of pinhole sun sensors on a quadrant photodiode.
#include <iostream>
#include <map>
#include <new>
#include <string>

#include "cli/commands.h"
#include "quadsun/version.h"
#include "sim/io/errors.h"
#include "sim/run/resources.h"

int main(int argc, char** argv) {
  quadsun::KeepLargeFreedBlocks();  // sim/run/resources.h
  CLI::App app{"quadsun: physics-based simulator of quadrant-photodiode pinhole sun sensors"};
  app.set_version_flag("--version", std::string("quadsun ") + quadsun::kVersion);
  app.require_subcommand(1);
  std::map<CLI::App*, quadsun::cli::Action> actions;
  auto add = [&](auto adder) {
    const size_t before = app.get_subcommands({}).size();
    auto action = adder(app);
    actions[app.get_subcommands({})[before]] = action;
  };
  add(quadsun::cli::AddSimulate);
  add(quadsun::cli::AddGeometry);
  add(quadsun::cli::AddCalibrate);
  add(quadsun::cli::AddErrormap);
  add(quadsun::cli::AddProcess);
  add(quadsun::cli::AddReproduce);
  add(quadsun::cli::AddTrade);
  add(quadsun::cli::AddMerge);
  add(quadsun::cli::AddTestvectors);
  add(quadsun::cli::AddDiagnose);
  add(quadsun::cli::AddConceal);
  std::string names;
  bool known = false;
  for (const CLI::App* sub : app.get_subcommands({})) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
    known = known || (argc >= 2 && sub->get_name() == argv[1]);
  }
  if (argc >= 2 && argv[1][0] != '-' && !known) {
    std::cerr << "quadsun: error: unknown command '" << argv[1] << "' (commands: " << names
              << ")\n";
    return quadsun::kExitBadInput;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "quadsun: error: " << e.what() << "\n";
    return quadsun::kExitBadInput;
  }
  try {
    for (auto& [sub, action] : actions)
      if (sub->parsed()) return action();
  } catch (const quadsun::Interrupted& e) {
    std::cerr << "quadsun: " << e.what() << "\n";
    return quadsun::kExitInterrupted;
  } catch (const quadsun::InputError& e) {
    std::cerr << "quadsun: error: " << e.what() << "\n";
    return quadsun::kExitBadInput;
  } catch (const std::bad_alloc&) {
    // A resource failure is the request's size, not a bug: one line, exit 2 (outputs are written
    // to a temporary name and removed on the way out, so none is left).
    std::cerr << "quadsun: error: out of memory: the run needs more memory than the machine has "
                 "(reduce the attitude set or the grid)\n";
    return quadsun::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "quadsun: internal error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
