#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "support/cli_files.hpp"
#include "support/shared_data.hpp"

namespace depal::test {
namespace {

namespace fs = std::filesystem;

TEST(CliRun, UnloadsASimulatedLayeredPalletWithReport) {
  const fs::path d = scratch_dir("cli_run_layer");
  const std::string scene = (d / "SCENE.json").string();
  ASSERT_EQ(run_shell(cli_path() + " simulate-pallet --mode layer2d --seed 3 --out " + scene +
                      " > /dev/null"),
            0);
  const auto s = nlohmann::json::parse(read_text(scene));
  const size_t boxes = s.at("boxes").size();
  ASSERT_GT(boxes, 3u);
  ASSERT_EQ(run_shell(cli_path() + " run --scene " + scene +
                      " --mode layer2d --perception oracle --json --report " +
                      (d / "rep").string() + " > " + (d / "out.json").string()),
            0);
  const auto j = nlohmann::json::parse(read_text(d / "out.json"));
  EXPECT_EQ(j.at("picked").get<size_t>(), boxes);
  EXPECT_EQ(j.at("failed").get<int>(), 0);
  EXPECT_EQ(j.at("interventions").get<int>(), 0);
  EXPECT_TRUE(j.at("left").empty());
  EXPECT_GT(j.at("picks_per_hour").get<double>(), 100.0);
  EXPECT_GT(j.at("time_s").get<double>(), 0.0);
  std::set<int> seen;
  for (const auto& p : j.at("picks")) {
    EXPECT_TRUE(p.at("ok").get<bool>());
    seen.insert(p.at("box").get<int>());
    EXPECT_EQ(p.at("grasp").at("position_mm").size(), 3u);
    EXPECT_EQ(p.at("grasp").at("quaternion_wxyz").size(), 4u);
    EXPECT_GT(p.at("cycle_s").get<double>(), 0.0);
  }
  EXPECT_EQ(seen.size(), boxes);  // every box exactly once
  const std::string html = read_text(d / "rep" / "report.html");
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("picks per hour"), std::string::npos);
  fs::remove_all(d);
}

// Real perception is the default: the 2D detector on the simulated LMS200 scans.
TEST(CliRun, LayerModeWithTheRealDetectorByDefault) {
  const fs::path d = scratch_dir("cli_run_layer_real");
  const std::string scene = (d / "SCENE.json").string();
  ASSERT_EQ(run_shell(cli_path() + " simulate-pallet --mode layer2d --seed 5 --out " + scene +
                      " > /dev/null"),
            0);
  const size_t boxes = nlohmann::json::parse(read_text(scene)).at("boxes").size();
  ASSERT_EQ(run_shell(cli_path() + " run --scene " + scene + " --mode layer2d --json > " +
                      (d / "out.json").string()),
            0);
  const auto j = nlohmann::json::parse(read_text(d / "out.json"));
  EXPECT_EQ(j.at("picked").get<size_t>(), boxes);
  EXPECT_EQ(j.at("interventions").get<int>(), 0);
  EXPECT_TRUE(j.at("left").empty());
  for (const auto& p : j.at("picks")) EXPECT_LT(p.at("grasp_offset_mm").get<double>(), 15.0);
  fs::remove_all(d);
}

TEST(CliRun, SweepModeUnloadsAMixedPallet) {
  const fs::path d = scratch_dir("cli_run_sweep");
  const std::string scene = (d / "SCENE.json").string();
  ASSERT_EQ(run_shell(cli_path() + " simulate-pallet --mode sweep3d --seed 4 --out " + scene +
                      " > /dev/null"),
            0);
  ASSERT_EQ(run_shell(cli_path() + " run --scene " + scene +
                      " --mode sweep3d --perception oracle --json > " + (d / "out.json").string()),
            0);
  const auto j = nlohmann::json::parse(read_text(d / "out.json"));
  EXPECT_TRUE(j.at("left").empty());
  EXPECT_EQ(j.at("interventions").get<int>(), 0);
  fs::remove_all(d);
}

// Piles of other box types (simulate-pallet / eval-cell --models) unloaded by the real detector
// that knows them: nothing grasped wrong, nothing dropped; --models with layer2d is bad input.
TEST(CliRun, SweepModeUnloadsAPileOfOtherModels) {
  const fs::path d = scratch_dir("cli_run_models");
  const std::string scene = (d / "SCENE.json").string(), models = (d / "MODELS.json").string();
  std::ofstream(models) << R"({"models": [{"name": "big", "size_mm": [500, 350, 250]},
                                          {"name": "small", "size_mm": [320, 240, 150]}]})";
  ASSERT_EQ(run_shell(cli_path() + " simulate-pallet --mode sweep3d --seed 2 --models " + models +
                      " --out " + scene + " > /dev/null"),
            0);
  ASSERT_EQ(run_shell(cli_path() + " run --scene " + scene + " --mode sweep3d --models " + models +
                      " --json > " + (d / "out.json").string()),
            0);
  const auto j = nlohmann::json::parse(read_text(d / "out.json"));
  EXPECT_GT(j.at("picked").get<int>(), 3);
  EXPECT_EQ(j.at("failed").get<int>(), 0);
  // Cubes: a square top maps onto itself by quarter turns, so no grasp's yaw error is near 90 deg.
  const std::string cubes = (d / "CUBES.json").string();
  std::ofstream(cubes) << R"({"models": [{"name": "cube", "size_mm": [300, 300, 300]}]})";
  ASSERT_EQ(run_shell(cli_path() + " eval-cell --mode sweep3d --count 2 --json --models " + cubes +
                      " > " + (d / "cell.json").string()),
            0);
  const auto cell = nlohmann::json::parse(read_text(d / "cell.json"));
  EXPECT_GT(cell.at("picked").get<int>(), 3);
  EXPECT_EQ(cell.at("failed").get<int>(), 0);
  EXPECT_LT(cell.at("yaw_error_max_deg").get<double>(), 2.0);
  // Boxes on their side whose 250 x 100 mm grasp face alone fixes the normal to ~0.5 deg (the
  // detector's own limit refuses them) are still unloaded by the cell, whose cup takes that.
  const std::string small = (d / "SMALL.json").string();
  std::ofstream(small) << R"({"models": [{"name": "s1", "size_mm": [250, 180, 100]},
                                         {"name": "s2", "size_mm": [350, 250, 200]}]})";
  for (const char* seed : {"11", "23"}) {
    ASSERT_EQ(run_shell(cli_path() + " eval-cell --mode sweep3d --count 1 --json --seed " + seed +
                        " --models " + small + " > " + (d / "cell.json").string()),
              0);
    const auto j = nlohmann::json::parse(read_text(d / "cell.json"));
    EXPECT_EQ(j.at("picked").get<int>(), j.at("boxes").get<int>()) << seed;
    EXPECT_EQ(j.at("failed").get<int>(), 0) << seed;
  }
  EXPECT_EQ(run_shell(cli_path() + " simulate-pallet --mode layer2d --models " + models +
                      " --out " + scene + " 2> " + (d / "err.txt").string()),
            2);
  EXPECT_NE(read_text(d / "err.txt").find("sweep3d only"), std::string::npos);
  fs::remove_all(d);
}

TEST(CliRun, BadInputExitsTwo) {
  const fs::path d = scratch_dir("cli_run_bad");
  std::ofstream(d / "bad.json") << "{\"boxes\": [{\"size_mm\": [1, 2]}]}";
  const std::string err = (d / "err.txt").string();
  EXPECT_EQ(run_shell(cli_path() + " run --scene " + (d / "bad.json").string() +
                      " --mode layer2d --json 2> " + err),
            2);
  EXPECT_NE(read_text(err).find("boxes[0].size_mm"), std::string::npos) << read_text(err);
  std::ofstream(d / "ok.json") << "{}";
  EXPECT_EQ(run_shell(cli_path() + " run --scene " + (d / "ok.json").string() +
                      " --mode layer3d 2> " + err),
            2);
  EXPECT_NE(read_text(err).find("unknown mode"), std::string::npos);
  EXPECT_EQ(run_shell(cli_path() + " simulate-pallet --mode x --out " + (d / "o.json").string() +
                      " 2> " + err),
            2);
  fs::remove_all(d);
}

}  // namespace
}  // namespace depal::test
