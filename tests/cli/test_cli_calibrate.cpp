#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/cli_files.hpp"
#include "support/shared_data.hpp"

namespace depal::test {
namespace {

namespace fs = std::filesystem;

// Sensor points and the same points in the tool frame: a rotation of 90 deg about z and a shift.
const char* kPairs =
    "sx_mm,sy_mm,sz_mm,tx_mm,ty_mm,tz_mm\n"
    "0,0,0,10,20,30\n"
    "100,0,0,10,120,30\n"
    "0,100,0,-90,20,30\n"
    "0,0,100,10,20,130\n"
    "100,100,50,-90,120,80\n";

TEST(CliCalibrate, PrintsTheTransformAsJson) {
  const fs::path d = scratch_dir("cli_calibrate");
  std::ofstream(d / "PAIRS.csv") << kPairs;
  const int rc = run_shell(cli_path() + " calibrate --pairs " + (d / "PAIRS.csv").string() +
                           " --json > " + (d / "out.json").string());
  ASSERT_EQ(rc, 0);
  const auto j = nlohmann::json::parse(read_text(d / "out.json"));
  const auto& T = j.at("T_tool_sensor");
  EXPECT_NEAR(T.at("position_mm")[0].get<double>(), 10.0, 1e-6);
  EXPECT_NEAR(T.at("position_mm")[1].get<double>(), 20.0, 1e-6);
  EXPECT_NEAR(T.at("position_mm")[2].get<double>(), 30.0, 1e-6);
  const double s = std::sqrt(0.5);
  EXPECT_NEAR(T.at("quaternion_wxyz")[0].get<double>(), s, 1e-6);
  EXPECT_NEAR(T.at("quaternion_wxyz")[3].get<double>(), s, 1e-6);
  ASSERT_EQ(T.at("matrix").size(), 16u);
  EXPECT_NEAR(T.at("matrix")[1].get<double>(), -1.0, 1e-9);  // R(0,1) of Rz(90)
  EXPECT_NEAR(T.at("matrix")[3].get<double>(), 10.0, 1e-6);
  EXPECT_NEAR(T.at("matrix")[15].get<double>(), 1.0, 1e-12);
  EXPECT_LT(j.at("rms_mm").get<double>(), 1e-6);
  EXPECT_EQ(j.at("residuals_mm").size(), 5u);
  EXPECT_EQ(j.at("leave_one_out_mm").size(), 5u);
  fs::remove_all(d);
}

TEST(CliCalibrate, BadFilesExitTwoNamingFileAndLine) {
  const fs::path d = scratch_dir("cli_calibrate");
  std::ofstream(d / "bad.csv") << "sx_mm,sy_mm,sz_mm,tx_mm,ty_mm,tz_mm\n1,2,3,4,5,6\n1,2,x,4,5,6\n";
  const std::string err = (d / "err.txt").string();
  EXPECT_EQ(run_shell(cli_path() + " calibrate --pairs " + (d / "bad.csv").string() +
                      " --json 2> " + err),
            2);
  EXPECT_NE(read_text(err).find("bad.csv:3: bad sz_mm 'x'"), std::string::npos) << read_text(err);

  std::ofstream(d / "line.csv")
      << "sx_mm,sy_mm,sz_mm,tx_mm,ty_mm,tz_mm\n0,0,0,0,0,0\n100,0,0,100,0,0\n"
         "200,0,0,200,0,0\n";
  EXPECT_EQ(run_shell(cli_path() + " calibrate --pairs " + (d / "line.csv").string() +
                      " --json 2> " + err),
            2);
  EXPECT_NE(read_text(err).find("collinear"), std::string::npos) << read_text(err);

  EXPECT_EQ(
      run_shell(cli_path() + " calibrate --pairs " + (d / "missing.csv").string() + " 2> " + err),
      2);
  fs::remove_all(d);
}

}  // namespace
}  // namespace depal::test
