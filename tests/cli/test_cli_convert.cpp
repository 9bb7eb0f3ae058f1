#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "depal/interfaces/scan_csv.hpp"
#include "depal/interfaces/text.hpp"
#include "support/shared_data.hpp"

namespace depal::test {
namespace {

namespace fs = std::filesystem;

class CliConvert : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("depal_cli_convert_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  int convert(const std::string& format, const std::string& in, const fs::path& out) const {
    return run_shell(cli_path() + " convert --format " + format + " --in '" + in + "' --out-dir '" +
                     out.string() + "' 2>'" + (dir_ / "stderr.txt").string() + "'");
  }
  std::string stderr_text() const { return io::read_file((dir_ / "stderr.txt").string()); }
  fs::path dir_;
};

TEST_F(CliConvert, CarmenLogToScanFiles) {
  DEPAL_REQUIRE_SHARED_DATA(carmen, "carmen");
  const fs::path out = dir_ / "out";
  ASSERT_EQ(convert("carmen", (carmen / "orebro-corrected.log.gz").string(), out), 0)
      << stderr_text();
  const auto doc = nlohmann::json::parse(io::read_file((out / "scans.json").string()));
  EXPECT_EQ(doc.at("format"), "carmen");
  ASSERT_EQ(doc.at("scan_count"), 237);
  ASSERT_EQ(doc.at("scans").size(), 237u);
  EXPECT_EQ(doc.at("scans")[0].at("file"), "scan_0000.csv");
  EXPECT_EQ(doc.at("scans")[0].at("line"), 2);
  EXPECT_TRUE(fs::exists(out / "scan_0236.csv"));
  EXPECT_FALSE(fs::exists(out / "scan_0237.csv"));
  const PolarScan s = io::read_scan_csv((out / "scan_0000.csv").string());
  ASSERT_EQ(s.beams.size(), 181u);
  EXPECT_NEAR(rad2deg(s.beams[0].angle_rad), -90.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.beams[0].range_mm, 3460.0);
}

TEST_F(CliConvert, BadInputExitsTwoAndNamesTheFile) {
  const fs::path bad = dir_ / "bad.log";
  io::write_file_atomic(bad.string(), "FLASER 180 1 2 3\n");
  EXPECT_EQ(convert("carmen", bad.string(), dir_ / "out"), 2);
  EXPECT_NE(stderr_text().find("bad.log:1: FLASER"), std::string::npos) << stderr_text();
  EXPECT_FALSE(fs::exists(dir_ / "out" / "scans.json"));
  EXPECT_EQ(convert("carmen", (dir_ / "missing.log").string(), dir_ / "out"), 2);
  EXPECT_NE(stderr_text().find("missing.log: cannot open"), std::string::npos) << stderr_text();
  EXPECT_EQ(convert("nosuch", bad.string(), dir_ / "out"), 2);
}

}  // namespace
}  // namespace depal::test
