#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/shared_data.hpp"

namespace depal::test {
namespace {

namespace fs = std::filesystem;

TEST(CliEval2d, BothMethodsSideBySide) {
  const fs::path out =
      fs::temp_directory_path() / ("depal_cli_eval2d_" + std::to_string(::getpid()) + ".json");
  ASSERT_EQ(run_shell(cli_path() + " eval2d --count 40 --seed 3 --json > " + out.string()), 0);
  std::ifstream in(out);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["count"], 40);
  for (const char* m : {"paper", "robust"}) {
    const auto& r = j[m];
    EXPECT_EQ(r["scans"], 40);
    EXPECT_GT(r["truth_corners"].get<int>(), 10);
    for (const char* k : {"magnitude_error_deg", "orientation_error_deg", "position_error_x_mm",
                          "position_error_y_mm", "distance_mm"})
      EXPECT_TRUE(r[k].contains("mean")) << k;
    EXPECT_TRUE(j["strict"].contains(m));
    // Every exclusion category is reported; the strict run excludes nothing but short sides.
    for (const char* k : {"short_side", "few_beams", "boundary_band"})
      EXPECT_TRUE(r["excluded_truth"].contains(k)) << k;
    const auto& s = j["strict"][m];
    EXPECT_EQ(s["excluded_truth"]["few_beams"], 0);
    EXPECT_EQ(s["excluded_truth"]["boundary_band"], 0);
    EXPECT_GE(s["truth_corners"].get<int>(), r["truth_corners"].get<int>());
  }
  // The robust method on LMS200 noise: the measured figures, with slack for 40 scans.
  const auto& r = j["robust"];
  EXPECT_GE(r["recall"].get<double>(), 0.85);
  EXPECT_LE(r["false_rate"].get<double>(), 0.05);
  EXPECT_LE(r["distance_mm"]["mean"].get<double>(), 2.5);
  EXPECT_LE(r["orientation_error_deg"]["mean"].get<double>(), 0.6);
  EXPECT_GE(r["recall"].get<double>(), j["paper"]["recall"].get<double>());
  fs::remove(out);
  // Table output names both methods.
  EXPECT_EQ(run_shell(cli_path() + " eval2d --count 5 | grep -q robust"), 0);
  EXPECT_EQ(run_shell(cli_path() + " eval2d --count 0 2> /dev/null"), 2);
}

}  // namespace
}  // namespace depal::test
