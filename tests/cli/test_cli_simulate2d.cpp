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

TEST(CliSimulate2d, WritesScansAndTruthDeterministically) {
  const fs::path d = fs::temp_directory_path() / ("depal_cli_sim2d_" + std::to_string(::getpid()));
  fs::remove_all(d);
  for (const char* run : {"a", "b"})
    ASSERT_EQ(run_shell(cli_path() + " simulate2d --out-dir " + (d / run).string() +
                        " --count 3 --seed 9 > /dev/null"),
              0);
  const auto truth = nlohmann::json::parse(slurp(d / "a" / "truth.json"));
  EXPECT_EQ(truth["count"], 3);
  ASSERT_EQ(truth["scans"].size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const std::string name = truth["scans"][i]["scan"];
    const std::string a = slurp(d / "a" / name);
    EXPECT_EQ(a.rfind("angle_deg,range_mm\n", 0), 0u);
    EXPECT_EQ(a, slurp(d / "b" / name)) << "same seed, same scan";
    for (const auto& c : truth["scans"][i]["corners"]) {
      EXPECT_TRUE(c.contains("x_mm") && c.contains("sides_deg") && c.contains("seen_mm"));
      EXPECT_DOUBLE_EQ(c["magnitude_deg"].get<double>(), 90.0);
    }
  }
  EXPECT_EQ(slurp(d / "a" / "truth.json"), slurp(d / "b" / "truth.json"));
  EXPECT_EQ(run_shell(cli_path() + " simulate2d --count 3 2> /dev/null"), 2);  // --out-dir missing
  fs::remove_all(d);
}

}  // namespace
}  // namespace depal::test
