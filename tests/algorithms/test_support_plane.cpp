#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "depal/algorithms/support_plane.hpp"
#include "depal/interfaces/pcd.hpp"
#include "depal/sim/camera3d.hpp"
#include "depal/sim/scenes3d.hpp"
#include "depal/sim/sweep.hpp"
#include "support/shared_data.hpp"

namespace depal::algo {
namespace {

double angle_deg(const Vec3& a, const Vec3& b) {
  return rad2deg(std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)));
}

OrganizedCloud transformed(const OrganizedCloud& c, const Mat3& R) {
  OrganizedCloud out = c;
  for (Vec3& p : out.points_mm)
    if (OrganizedCloud::valid(p)) p = R * p;
  return out;
}

// A simulated sweep (world frame, z up) of a jumbled pile: 151 x 401, LMS noise, mixed pixels.
const sim::SweepScan& jumbled_sweep() {
  static const sim::SweepScan scan = [] {
    const sim::Scene scene = sim::generate_scene(sim::SceneKind::jumbled, sim::SceneGenConfig{}, 5);
    return sim::SweepSensor(sim::SweepConfig{}).scan(scene);
  }();
  return scan;
}

TEST(SupportPlane, SweepInWorldFrameGivesZ) {
  const sim::SweepScan& s = jumbled_sweep();
  SupportPlaneConfig cfg;
  cfg.sensor_mm = sim::SweepConfig{}.start_world;
  const SupportPlaneResult r = estimate_support_plane(s.cloud, cfg);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_LT(angle_deg(r.up, Vec3::UnitZ()), 0.3);
  EXPECT_EQ(r.plane.normal, r.up);
  EXPECT_GT(r.inliers, r.valid_points / 5);
  // The LMS model has 5 mm random error: the inliers' RMS is of that order.
  EXPECT_LT(r.rms_mm, 7.0);
  EXPECT_GT(r.rms_mm, 2.0);
}

TEST(SupportPlane, RotatedCloudsGiveTheRotatedUp) {
  const sim::SweepScan& s = jumbled_sweep();
  std::mt19937 rng(17);
  std::normal_distribution<double> g;
  for (int k = 0; k < 4; ++k) {
    const Mat3 R = Quat(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
    SupportPlaneConfig cfg;
    cfg.sensor_mm = R * sim::SweepConfig{}.start_world;
    cfg.seed = 100 + static_cast<std::uint64_t>(k);
    const SupportPlaneResult r = estimate_support_plane(transformed(s.cloud, R), cfg);
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_LT(angle_deg(r.up, R * Vec3::UnitZ()), 0.3) << k;
    // The rotation helper brings the cloud back to z up.
    EXPECT_LT(angle_deg(rotation_to_z_up(r.up) * (R * Vec3::UnitZ()), Vec3::UnitZ()), 0.3);
  }
}

// A Kinect-like camera (depth noise growing with z^2, disparity steps, mixed pixels) looking
// obliquely at a neat pile; the cloud in the camera frame, as a real camera's PCD would be.
TEST(SupportPlane, ObliqueCameraCloudInCameraFrame) {
  const sim::Scene scene = sim::generate_scene(sim::SceneKind::neat, sim::SceneGenConfig{}, 2);
  for (const Vec3& eye : {Vec3(0, -1800, 1800), Vec3(1500, 600, 2200)}) {
    sim::CameraConfig cam;
    cam.intrinsics = {320, 240, 262.5, 262.5, 159.5, 119.5};  // half resolution keeps it fast
    const Vec3 z = (Vec3::Zero() - eye).normalized();         // looking at the pallet centre
    const Vec3 x = z.cross(Vec3::UnitZ()).normalized();
    cam.T_world_camera.linear() << x, z.cross(x), z;
    cam.T_world_camera.translation() = eye;
    const sim::CameraFrame f = sim::CameraSensor(cam).capture(scene);
    OrganizedCloud c = f.cloud;
    const Iso3 T_camera_world = f.T_world_camera.inverse();
    for (Vec3& p : c.points_mm)
      if (OrganizedCloud::valid(p)) p = T_camera_world * p;
    const SupportPlaneResult r = estimate_support_plane(c);
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_LT(angle_deg(r.up, T_camera_world.linear() * Vec3::UnitZ()), 0.3) << eye.transpose();
  }
}

TEST(SupportPlane, RobustToOutliersAndDeterministic) {
  OrganizedCloud c = jumbled_sweep().cloud;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1500, 1500);
  for (size_t i = 0; i < c.points_mm.size(); i += 3) c.points_mm[i] = Vec3(u(rng), u(rng), u(rng));
  SupportPlaneConfig cfg;
  cfg.sensor_mm = Vec3(0, 0, 1500);
  const SupportPlaneResult a = estimate_support_plane(c, cfg);
  ASSERT_TRUE(a.ok) << a.reason;
  EXPECT_LT(angle_deg(a.up, Vec3::UnitZ()), 0.3);
  const SupportPlaneResult b = estimate_support_plane(c, cfg);
  EXPECT_EQ(a.up, b.up);
  EXPECT_EQ(a.inliers, b.inliers);
}

TEST(SupportPlane, UpPointsToTheSensorSide) {
  SupportPlaneConfig cfg;
  cfg.sensor_mm = Vec3(0, 0, -1500);  // pretend the sensor were below the pallet
  const SupportPlaneResult r = estimate_support_plane(jumbled_sweep().cloud, cfg);
  ASSERT_TRUE(r.ok);
  EXPECT_LT(angle_deg(r.up, -Vec3::UnitZ()), 0.3);
  EXPECT_GT(r.up.dot(cfg.sensor_mm - r.plane.centroid), 0.0);
}

TEST(SupportPlane, RefusesWhenTheSensorIsOnThePlane) {
  OrganizedCloud c;
  c.width = 50;
  c.height = 50;
  for (int r = 0; r < 50; ++r)
    for (int k = 0; k < 50; ++k) c.points_mm.emplace_back(20.0 * k - 500, 20.0 * r - 500, 40.0);
  SupportPlaneResult r = estimate_support_plane(c);  // sensor at the origin, 40 mm below
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("up and down are ambiguous"), std::string::npos) << r.reason;
  SupportPlaneConfig cfg;
  cfg.sensor_mm = Vec3(0, 0, 1500);
  r = estimate_support_plane(c, cfg);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_LT(angle_deg(r.up, Vec3::UnitZ()), 1e-6);
}

TEST(SupportPlane, RefusesCloudsWithoutAPlane) {
  OrganizedCloud c;
  c.width = 2;
  c.height = 1;
  c.points_mm = {Vec3(0, 0, 1000), Vec3::Constant(std::nan(""))};
  EXPECT_EQ(estimate_support_plane(c).reason, "fewer than 3 valid points");
  // Uniform noise in a 1 m cube: the best 30 mm slab holds about 3 % of the points.
  c.width = 100;
  c.height = 100;
  c.points_mm.clear();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0, 1000);
  for (int i = 0; i < 10000; ++i) c.points_mm.emplace_back(u(rng), u(rng), u(rng));
  const SupportPlaneResult r = estimate_support_plane(c);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("largest plane holds only"), std::string::npos) << r.reason;
  // All points on one line.
  c.points_mm.clear();
  for (int i = 0; i < 10000; ++i) c.points_mm.emplace_back(i, 2 * i, 1000);
  EXPECT_FALSE(estimate_support_plane(c).ok);
}

TEST(SupportPlane, RotationToZUp) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g;
  std::vector<Vec3> ups{Vec3::UnitZ(), -Vec3::UnitZ(), Vec3(0, -3, 0), Vec3(1e-9, 0, -1)};
  for (int i = 0; i < 20; ++i) ups.emplace_back(g(rng), g(rng), g(rng));
  for (const Vec3& up : ups) {
    const Mat3 R = rotation_to_z_up(up);
    EXPECT_LT((R * up.normalized() - Vec3::UnitZ()).norm(), 1e-9) << up.transpose();
    EXPECT_LT((R.transpose() * R - Mat3::Identity()).norm(), 1e-9);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
  }
  EXPECT_TRUE(rotation_to_z_up(Vec3::UnitZ()).isIdentity(1e-12));
  EXPECT_THROW(rotation_to_z_up(Vec3::Zero()), std::invalid_argument);
  EXPECT_THROW(rotation_to_z_up(Vec3(std::nan(""), 0, 1)), std::invalid_argument);
}

// mOSD: a camera (z forward, y down) looking down at a table: the table (labels 1..9) is the
// support, so nearly all its pixels must be inliers and up must point roughly along -y.
TEST(SupportPlaneRealData, MosdTableIsTheSupport) {
  DEPAL_REQUIRE_SHARED_DATA(dir, "mosd");
  // Every third capture (boxes 0..16 and stacked boxes 17..24 alike) keeps the test fast.
  for (int k = 0; k <= 24; k += 3) {
    const std::filesystem::path path = dir / ("learn" + std::to_string(k) + ".pcd");
    SCOPED_TRACE(path.string());
    const OrganizedCloud c = io::read_pcd(path.string());
    const SupportPlaneResult r = estimate_support_plane(c);
    ASSERT_TRUE(r.ok) << r.reason;
    size_t table = 0, table_in = 0;
    for (size_t i = 0; i < c.points_mm.size(); ++i)
      if (c.label[i] >= 1 && c.label[i] <= 9) {
        ++table;
        table_in += std::abs(r.plane.signed_distance(c.points_mm[i])) <=
                    SupportPlaneConfig{}.threshold_mm(c.points_mm[i]);
      }
    EXPECT_GT(static_cast<double>(table_in), 0.98 * static_cast<double>(table));
    EXPECT_LT(r.up.y(), -0.5);
  }
}

// Three consecutive frames of a static scene: the floor normal must agree within 1 deg.
TEST(SupportPlaneRealData, KinectFramesAgree) {
  DEPAL_REQUIRE_SHARED_DATA(dir, "kinect_frames");
  std::vector<Vec3> ups;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".pcd") continue;
    const SupportPlaneResult r = estimate_support_plane(io::read_pcd(e.path().string()));
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_LT(r.up.y(), -0.5);
    ups.push_back(r.up);
  }
  ASSERT_EQ(ups.size(), 3u);
  for (size_t i = 1; i < ups.size(); ++i) EXPECT_LT(angle_deg(ups[0], ups[i]), 1.0);
}

}  // namespace
}  // namespace depal::algo
