#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "depal/interfaces/models_json.hpp"
#include "depal/interfaces/pcd.hpp"
#include "depal/interfaces/text.hpp"
#include "depal/sim/scenario3d.hpp"
#include "support/shared_data.hpp"

namespace depal::test {
namespace {

namespace fs = std::filesystem;

class CliSimulate3d : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("depal_cli_simulate3d_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  int simulate(const std::string& args) const {
    return run_shell(cli_path() + " simulate3d --out-dir '" + (dir_ / "out").string() + "' " +
                     args + " 2>'" + (dir_ / "stderr.txt").string() + "'");
  }
  std::string stderr_text() const { return io::read_file((dir_ / "stderr.txt").string()); }
  fs::path dir_;
};

TEST_F(CliSimulate3d, SweepCloudsMatchTheApiAndTruthDescribesThem) {
  ASSERT_EQ(simulate("--scene jumbled --sensor sweep --seed 7 --count 2"), 0) << stderr_text();
  const fs::path out = dir_ / "out";
  EXPECT_EQ(io::read_models_json((out / "models.json").string()).size(), 2u);
  const auto doc = nlohmann::json::parse(io::read_file((out / "truth.json").string()));
  EXPECT_EQ(doc.at("units").at("length"), "mm");
  ASSERT_EQ(doc.at("clouds").size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const auto& entry = doc.at("clouds")[static_cast<size_t>(i)];
    const sim::Scenario3d s =
        sim::simulate_scenario(sim::SceneKind::jumbled, sim::SensorKind::sweep, 7 + i);
    EXPECT_EQ(entry.at("seed"), 7 + i);
    const OrganizedCloud cloud = io::read_pcd((out / entry.at("file").get<std::string>()).string());
    ASSERT_EQ(cloud.width, 401);
    ASSERT_EQ(cloud.height, 151);
    for (size_t k = 0; k < cloud.points_mm.size(); ++k) {
      ASSERT_EQ(OrganizedCloud::valid(cloud.points_mm[k]),
                OrganizedCloud::valid(s.cloud.points_mm[k]));
      if (OrganizedCloud::valid(cloud.points_mm[k])) {
        ASSERT_LT((cloud.points_mm[k] - s.cloud.points_mm[k]).norm(),
                  1e-3);  // float metres in the file
      }
    }
    EXPECT_EQ(cloud.label, s.cloud.label);
    ASSERT_EQ(entry.at("boxes").size(), s.truth.size());
    EXPECT_EQ(entry.at("sensor_poses").size(), 151u);
    EXPECT_FALSE(entry.contains("camera"));
  }
}

TEST_F(CliSimulate3d, CameraCloudHasIntrinsics) {
  ASSERT_EQ(simulate("--scene tight --sensor camera"), 0) << stderr_text();
  const auto doc = nlohmann::json::parse(io::read_file((dir_ / "out" / "truth.json").string()));
  const auto& entry = doc.at("clouds").at(0);
  EXPECT_EQ(entry.at("file"), "tight_camera_0001.pcd");
  EXPECT_EQ(entry.at("camera").at("fx"), 525.0);
  const OrganizedCloud cloud = io::read_pcd((dir_ / "out" / "tight_camera_0001.pcd").string());
  EXPECT_EQ(cloud.width, 640);
  EXPECT_EQ(cloud.height, 480);
}

TEST_F(CliSimulate3d, CustomModels) {
  io::write_models_json((dir_ / "m.json").string(), {algo::BoxModel{"crate", Vec3(500, 350, 250)}});
  ASSERT_EQ(simulate("--scene neat --sensor sweep --models '" + (dir_ / "m.json").string() + "'"),
            0)
      << stderr_text();
  const auto doc = nlohmann::json::parse(io::read_file((dir_ / "out" / "truth.json").string()));
  for (const auto& b : doc.at("clouds").at(0).at("boxes")) EXPECT_EQ(b.at("model"), "crate");
}

TEST_F(CliSimulate3d, BadInputExitsTwo) {
  EXPECT_EQ(simulate("--scene messy --sensor sweep"), 2);
  EXPECT_EQ(simulate("--scene neat --sensor sweep --count 0"), 2);
  EXPECT_EQ(simulate("--scene neat --sensor lidar"), 2);
  EXPECT_EQ(simulate("--scene neat --sensor sweep --seed -1"), 2);
  EXPECT_EQ(simulate("--scene neat --sensor sweep --models /nonexistent/models.json"), 2);
  EXPECT_NE(stderr_text().find("/nonexistent/models.json"), std::string::npos);
}

}  // namespace
}  // namespace depal::test
