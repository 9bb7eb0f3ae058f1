#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "depal/interfaces/text.hpp"
#include "support/shared_data.hpp"

namespace depal::test {
namespace {

namespace fs = std::filesystem;

class CliDetect : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("depal_cli_detect_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "sim");
    fs::create_directories(dir_ / "out");
  }
  void TearDown() override { fs::remove_all(dir_); }
  int run(const std::string& args) const {
    return run_shell(cli_path() + " " + args + " >'" + (dir_ / "stdout.txt").string() + "' 2>'" +
                     (dir_ / "stderr.txt").string() + "'");
  }
  std::string out_text() const { return io::read_file((dir_ / "stdout.txt").string()); }
  std::string err_text() const { return io::read_file((dir_ / "stderr.txt").string()); }
  std::string sim() const { return (dir_ / "sim").string(); }
  fs::path dir_;
};

TEST_F(CliDetect, SimulatedSweepGivesVerifiedBoxesWithTheContractFields) {
  ASSERT_EQ(run("simulate3d --out-dir '" + sim() + "' --scene jumbled --sensor sweep --seed 1"), 0)
      << err_text();
  const std::string cloud = sim() + "/jumbled_sweep_0001.pcd";
  ASSERT_EQ(run("detect '" + cloud + "' --models '" + sim() + "/models.json' --json --repeat 2"), 0)
      << err_text();
  const auto j = nlohmann::json::parse(out_text());
  ASSERT_FALSE(j["boxes"].empty());
  int graspable = 0;
  for (const auto& b : j["boxes"]) {
    EXPECT_TRUE(b["model"] == "carton" || b["model"] == "tray");
    EXPECT_TRUE(b["kind"] == "box" || b["kind"] == "surface");
    EXPECT_EQ(b["position_mm"].size(), 3u);
    EXPECT_EQ(b["quaternion_wxyz"].size(), 4u);
    EXPECT_EQ(b["size_mm"].size(), 3u);
    EXPECT_EQ(b["grasp"]["position_mm"].size(), 3u);
    EXPECT_NEAR(b["grasp"]["normal"][2].get<double>(), 1.0, 0.01);  // upright boxes here
    EXPECT_FALSE(b["reason"].get<std::string>().empty());
    graspable += b["graspable"].get<bool>() ? 1 : 0;
  }
  EXPECT_EQ(graspable, 1);
  EXPECT_TRUE(j["timing_ms"].contains("median"));
  EXPECT_GT(j["stages"]["edges"]["jump_pixels"].get<int>(), 0);
  // --out-dir writes <stem>.json (the same result) and the overlay.
  ASSERT_EQ(run("detect '" + cloud + "' --models '" + sim() + "/models.json' --out-dir '" +
                (dir_ / "out").string() + "' --png"),
            0)
      << err_text();
  const auto f =
      nlohmann::json::parse(io::read_file((dir_ / "out" / "jumbled_sweep_0001.json").string()));
  EXPECT_EQ(f["boxes"].size(), j["boxes"].size());
  EXPECT_GT(fs::file_size(dir_ / "out" / "jumbled_sweep_0001.png"), 1000u);
}

TEST_F(CliDetect, BadInputExitsTwoWithAMessage) {
  ASSERT_EQ(run("simulate3d --out-dir '" + sim() + "' --scene neat --sensor sweep"), 0)
      << err_text();
  const std::string cloud = sim() + "/neat_sweep_0001.pcd";
  const std::string models = sim() + "/models.json";
  EXPECT_EQ(run("detect '" + cloud + "' --models '" + models + "'"),
            2);  // neither --json nor --out-dir
  EXPECT_NE(err_text().find("--json"), std::string::npos);
  EXPECT_EQ(
      run("detect '" + cloud + "' --models '" + models + "' --json --out-dir '" + sim() + "'"), 2);
  EXPECT_EQ(run("detect '" + cloud + "' --models '" + models + "' --json --png"), 2);
  EXPECT_EQ(run("detect '" + cloud + "' --models '" + models + "' --json --up 0,0,0"), 2);
  io::write_file_atomic((dir_ / "bad.pcd").string(), "VERSION .7\nFIELDS x y z\nSIZE 4 4\n");
  EXPECT_EQ(run("detect '" + (dir_ / "bad.pcd").string() + "' --models '" + models + "' --json"),
            2);
  EXPECT_NE(err_text().find("bad.pcd"), std::string::npos);
  io::write_file_atomic((dir_ / "models.json").string(),
                        "{\"models\": [{\"name\": \"x\", \"size_mm\": [1, 2]}]}");
  EXPECT_EQ(run("detect '" + cloud + "' --models '" + (dir_ / "models.json").string() + "' --json"),
            2);
}

TEST_F(CliDetect, Eval3dPrintsRecallAndPrecisionPerSceneKind) {
  ASSERT_EQ(run("eval3d --count 1 --scene neat --sensor sweep --json"), 0) << err_text();
  const auto j = nlohmann::json::parse(out_text());
  ASSERT_EQ(j["rows"].size(), 1u);
  const auto& r = j["rows"][0];
  EXPECT_EQ(r["scene"], "neat");
  EXPECT_GE(r["recall"].get<double>(), 0.0);
  EXPECT_EQ(r["false_boxes"].get<int>(), 0);
  EXPECT_EQ(run("eval3d --count 0"), 2);
}

// --models replaces the box types: a cube (24 symmetries) is matched whatever axes the detector
// gives it; a bad models file names itself and exits 2.
TEST_F(CliDetect, Eval3dScoresScenesOfOtherModels) {
  const std::string models = (dir_ / "models.json").string();
  io::write_file_atomic(models, R"({"models": [{"name": "cube", "size_mm": [300, 300, 300]}]})");
  ASSERT_EQ(run("eval3d --count 2 --scene jumbled --sensor sweep --json --models '" + models + "'"),
            0)
      << err_text();
  const auto r = nlohmann::json::parse(out_text())["rows"][0];
  EXPECT_GT(r["eligible_detected"].get<int>(), 0);
  EXPECT_EQ(r["false_boxes"].get<int>(), 0);
  io::write_file_atomic(models, R"({"models": [{"name": "cube", "size_mm": [300, 300]}]})");
  EXPECT_EQ(run("eval3d --count 1 --models '" + models + "'"), 2);
  EXPECT_NE(err_text().find("models.json"), std::string::npos) << err_text();
}

// --mosd-labels scores the vertices against the labels of a mOSD cloud; a cloud without a label
// field is bad input (exit 2, the file named).
TEST_F(CliDetect, MosdLabelsScoreTheVertices) {
  DEPAL_REQUIRE_SHARED_DATA(mosd, "mosd");
  DEPAL_REQUIRE_SHARED_DATA(kinect, "kinect_frames");
  const std::string models = (dir_ / "models.json").string();
  io::write_file_atomic(models, R"({"models": [{"name": "crate", "size_mm": [400, 300, 180]}]})");
  const std::string cloud = (mosd / "learn12.pcd").string();
  ASSERT_EQ(run("detect '" + cloud + "' --models '" + models +
                "' --sensor camera --up auto --mosd-labels --json"),
            0)
      << err_text();
  const auto j = nlohmann::json::parse(out_text());
  const auto& lb = j["label_boundary"];
  EXPECT_EQ(lb["vertices"].get<size_t>(), j["stages"]["vertices"]["vertices"].get<size_t>());
  EXPECT_GE(lb["vertices"].get<int>(), lb["near_shadowed"].get<int>());
  EXPECT_GE(lb["near_shadowed"].get<int>(), lb["near"].get<int>());
  EXPECT_GE(lb["vertices"].get<int>() - lb["near_shadowed"].get<int>(),
            lb["inside_object"].get<int>());
  EXPECT_EQ(lb["radius_px"].get<int>(), 3);
  EXPECT_NE(err_text().find("vertices within 3 px of a label boundary"), std::string::npos);
  const std::string unlabelled = (kinect / "frame_20121214T142255.814212.pcd").string();
  EXPECT_EQ(run("detect '" + unlabelled + "' --models '" + models +
                "' --sensor camera --up auto --mosd-labels --json"),
            2);
  EXPECT_NE(err_text().find("frame_20121214T142255.814212.pcd"), std::string::npos) << err_text();
  EXPECT_NE(err_text().find("no label field"), std::string::npos) << err_text();
}

}  // namespace
}  // namespace depal::test
