#pragma once
// A SQLite database path in the temporary folder that is removed (with its -wal and -shm files)
// before and after the test.

#include <unistd.h>

#include <filesystem>
#include <string>

namespace depal::test {

struct TempDb {
  std::filesystem::path path;
  explicit TempDb(const std::string& name) {
    path = std::filesystem::temp_directory_path() /
           ("depal_" + name + "_" + std::to_string(::getpid()) + ".sqlite");
    clear();
  }
  ~TempDb() { clear(); }
  TempDb(const TempDb&) = delete;
  TempDb& operator=(const TempDb&) = delete;
  void clear() {
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + suffix);
  }
};

}  // namespace depal::test
