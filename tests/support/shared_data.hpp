#pragma once
// Locating ../shared/data for tests that use real recordings; they skip with a clear message when
// it is absent.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace depal::test {

inline std::filesystem::path shared_data_dir() {
  if (const char* env = std::getenv("DEPAL_SHARED_DATA")) return env;
  return DEPAL_SHARED_DATA_DIR;
}

/// Path of ../shared/data/<sub>; empty when it does not exist.
inline std::filesystem::path shared_data(const std::string& sub) {
  const auto p = shared_data_dir() / sub;
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

/// The whole content of a text file ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The depal CLI built alongside the tests.
inline std::string cli_path() {
  return DEPAL_CLI_PATH;
}

/// Runs a shell command, returns its exit status (0..255).
inline int run_shell(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 255;
}

}  // namespace depal::test

/// Skips the current test when ../shared/data/<sub> is missing.
#define DEPAL_REQUIRE_SHARED_DATA(var, sub)                          \
  const std::filesystem::path var = ::depal::test::shared_data(sub); \
  if (var.empty())                                                   \
  GTEST_SKIP() << "shared data '" << (sub) << "' not found under "   \
               << ::depal::test::shared_data_dir() << "; skipping"
