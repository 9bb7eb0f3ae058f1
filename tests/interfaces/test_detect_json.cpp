#include <gtest/gtest.h>

#include "depal/algorithms/support_plane.hpp"
#include "depal/interfaces/detect_json.hpp"
#include "depal/interfaces/pcd.hpp"
#include "support/shared_data.hpp"

namespace depal::io {
namespace {

const algo::ModelDatabase& db() {
  static const algo::ModelDatabase d = algo::build_model_database(
      std::vector<algo::BoxModel>{{"carton", Vec3(400, 300, 180)}, {"tray", Vec3(300, 200, 120)}});
  return d;
}

// Real camera clouds (camera frame, z forward) run through every stage; the result JSON and the
// overlay describe them.
TEST(DetectRealClouds, MosdAndKinectRunThroughEdgesLinesAndVertices) {
  DEPAL_REQUIRE_SHARED_DATA(mosd, "mosd");
  DEPAL_REQUIRE_SHARED_DATA(kinect, "kinect_frames");
  for (const auto& path : {mosd / "learn0.pcd", kinect / "frame_20121214T142255.814212.pcd"}) {
    const OrganizedCloud cloud = read_pcd(path.string());
    const auto plane = algo::estimate_support_plane(cloud);
    ASSERT_TRUE(plane.ok) << path << ": " << plane.reason;
    algo::Detect3dConfig config = algo::Detect3dConfig::camera();
    config.up_cloud = plane.up;
    const auto r = algo::detect_boxes(cloud, db(), config);
    EXPECT_GT(r.valid_pixels, 100000) << path;
    EXPECT_GT(r.jump_pixels + r.crease_pixels, 500) << path;
    EXPECT_GT(r.components, 50) << path;
    const auto j = detection_json(r, db());
    EXPECT_EQ(j["stages"]["lines"]["lines"].get<size_t>(), r.lines.size());
    EXPECT_EQ(j["boxes"].size(), r.boxes.size());
    const Image img = detection_overlay(r);
    EXPECT_EQ(img.width(), 640);
    EXPECT_EQ(img.height(), 480);
  }
}

}  // namespace
}  // namespace depal::io
