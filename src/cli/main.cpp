// depal command-line entry point: dispatches to the registered subcommands and turns errors into
// messages and exit codes.

#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <vector>

#include "command.hpp"
#include "depal/interfaces/error.hpp"

namespace depal::cli {

namespace {

struct Entry {
  std::string description;
  CommandSetup setup;
};

std::map<std::string, Entry>& registry() {
  static std::map<std::string, Entry> r;
  return r;
}

}  // namespace

bool register_command(std::string name, std::string description, CommandSetup setup) {
  registry().emplace(std::move(name), Entry{std::move(description), std::move(setup)});
  return true;
}

}  // namespace depal::cli

int main(int argc, char** argv) {
  using namespace depal::cli;
  CLI::App app{"depal: range-image depalletizing (2D layer mode and 3D mode)", "depal"};
  app.set_version_flag("--version", std::string("depal ") + DEPAL_VERSION);
  app.require_subcommand(1);
  std::vector<std::pair<CLI::App*, std::function<int()>>> runs;
  for (auto& [name, entry] : registry()) {
    CLI::App* sub = app.add_subcommand(name, entry.description);
    runs.emplace_back(sub, entry.setup(*sub));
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
    app.exit(e);
    return kExitBadInput;
  }
  try {
    for (auto& [sub, run] : runs)
      if (sub->parsed()) return run();
  } catch (const depal::io::InputError& e) {
    std::cerr << "depal: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "depal: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "depal: failure: " << e.what() << "\n";
    return kExitFailure;
  }
  return kExitFailure;
}
