#pragma once
// Scratch folders and file reading for the CLI tests.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace depal::test {

/// A fresh folder under the system temp dir, unique per process and tag.
inline std::filesystem::path scratch_dir(const std::string& tag) {
  const auto d =
      std::filesystem::temp_directory_path() / ("depal_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace depal::test
