#pragma once
// Subcommand registry: each src/cli/cmd_<name>.cpp registers itself at static-initialisation time,
// so adding a command never touches main.cpp.
//
// Exit codes: 0 success, 1 runtime failure, 2 bad input (file, usage or value), 3 refused for
// safety (nothing verified to act on).

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace depal::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

/// `setup` adds the options to the subcommand and returns the function that runs it.
using CommandSetup = std::function<std::function<int()>(CLI::App&)>;

bool register_command(std::string name, std::string description, CommandSetup setup);

}  // namespace depal::cli
