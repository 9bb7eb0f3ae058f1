#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  // The process id keeps parallel test runs (other build trees on this machine) apart.
  const fs::path dir =
      fs::temp_directory_path() / ("depal_text_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

size_t files_in(const fs::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(Text, SplitKeepsEmptyFields) {
  const auto f = split(",a,,b,", ',');
  ASSERT_EQ(f.size(), 5u);
  EXPECT_EQ(f[0], "");
  EXPECT_EQ(f[1], "a");
  EXPECT_EQ(f[2], "");
  EXPECT_EQ(f[3], "b");
  EXPECT_EQ(f[4], "");
}

TEST(Text, ParseDoubleIsStrict) {
  EXPECT_DOUBLE_EQ(*parse_double(" 12.5 "), 12.5);
  EXPECT_DOUBLE_EQ(*parse_double("+3"), 3.0);
  EXPECT_TRUE(std::isnan(*parse_double("nan")));
  EXPECT_FALSE(parse_double("12.5mm").has_value());
  EXPECT_FALSE(parse_double("+-5").has_value());
  EXPECT_FALSE(parse_double("").has_value());
  EXPECT_EQ(*parse_int("-42"), -42);
  EXPECT_FALSE(parse_int("4.2").has_value());
}

TEST(Text, WriteThenReadRoundTripsAndLeavesNoTemporary) {
  const fs::path dir = fresh_dir("roundtrip");
  const std::string path = (dir / "sub" / "out.bin").string();
  std::string content = "first";
  content.push_back('\0');
  content += "binary\n";
  write_file_atomic(path, content);
  EXPECT_EQ(read_file(path), content);
  write_file_atomic(path, "second");
  EXPECT_EQ(read_file(path), "second");
  EXPECT_EQ(files_in(dir / "sub"), 1u) << "a temporary file was left behind";
  fs::remove_all(dir);
}

TEST(Text, FailedWriteKeepsTheOldFileAndNamesThePath) {
  const fs::path dir = fresh_dir("fail");
  const fs::path target = dir / "report.json";
  write_file_atomic(target.string(), "saved");
  // A folder where the new file should go: the rename must fail and the saved file survive.
  const fs::path blocked = dir / "blocked";
  fs::create_directories(blocked / "inside");
  try {
    write_file_atomic(blocked.string(), "new");
    FAIL() << "writing over a non-empty folder must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("blocked"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_file(target.string()), "saved");
  EXPECT_EQ(files_in(dir), 2u) << "a temporary file was left behind";
  fs::remove_all(dir);
}

TEST(Text, ConcurrentWritersNeverTearTheFile) {
  const fs::path dir = fresh_dir("concurrent");
  const std::string path = (dir / "shared.txt").string();
  const std::string a(100000, 'a');
  const std::string b(100000, 'b');
  std::vector<std::thread> writers;
  for (int t = 0; t < 4; ++t)
    writers.emplace_back([&, t] {
      for (int i = 0; i < 20; ++i) write_file_atomic(path, t % 2 ? a : b);
    });
  for (auto& w : writers) w.join();
  const std::string final_content = read_file(path);
  EXPECT_TRUE(final_content == a || final_content == b);
  EXPECT_EQ(files_in(dir), 1u);
  fs::remove_all(dir);
}

TEST(Text, ReadingAMissingFileIsAnInputError) {
  EXPECT_THROW(read_file("/nonexistent/depal/file.csv"), InputError);
}

}  // namespace
}  // namespace depal::io
