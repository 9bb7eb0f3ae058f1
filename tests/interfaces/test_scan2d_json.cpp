#include <gtest/gtest.h>

#include <set>

#include "depal/interfaces/scan2d_json.hpp"
#include "depal/interfaces/scan2d_svg.hpp"

namespace depal::io {
namespace {

std::set<std::string> keys(const nlohmann::json& j) {
  std::set<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.insert(it.key());
  return k;
}

TEST(Scan2dJson, CornerHasExactlyTheContractKeys) {
  algo::Corner c;
  c.position = Vec2(600, -20);
  c.side_rad = {deg2rad(-45), deg2rad(45)};
  c.magnitude_rad = deg2rad(90.5);
  const auto j = corner_json(c);
  EXPECT_EQ(keys(j), (std::set<std::string>{"x_mm", "y_mm", "sides_deg", "magnitude_deg"}));
  EXPECT_DOUBLE_EQ(j["x_mm"].get<double>(), 600.0);
  EXPECT_NEAR(j["sides_deg"][1].get<double>(), 45.0, 1e-12);
  EXPECT_NEAR(j["magnitude_deg"].get<double>(), 90.5, 1e-12);
}

TEST(Scan2dJson, ResultOfASimulatedScanAndItsSvg) {
  // The first simulated sample with a detected corner.
  sim::LayerScanSample sample;
  algo::LayerScanResult r;
  for (int i = 0; i < 20 && r.corners.empty(); ++i) {
    sample = sim::simulate_layer_scan(sim::LayerScanSetConfig{}, i);
    r = algo::analyse_layer_scan(
        sample.scan, algo::LayerScanConfig::for_method(algo::SegmentationMethod::kRobust));
  }
  ASSERT_FALSE(r.corners.empty());
  std::vector<algo::GraspPlan> plans;
  algo::GraspConfig g;
  g.box_size_mm = sample.pallet.box_size_mm;
  for (const auto& c : r.corners) plans.push_back(algo::plan_grasp(c, g));
  const auto j = scan2d_result_json(r, algo::SegmentationMethod::kRobust, &plans);
  for (const char* k : {"corners", "segments", "rho_mm", "t_split_mm", "timings_us", "grasps"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["method"], "robust");
  EXPECT_EQ(j["corners"].size(), r.corners.size());
  EXPECT_EQ(j["grasps"].size(), r.corners.size());
  ASSERT_EQ(j["segments"].size(), r.segmentation.segments.size());
  const auto& s0 = j["segments"][0];
  EXPECT_EQ(keys(s0), (std::set<std::string>{"first_beam", "last_beam", "start_mm", "end_mm",
                                             "normal", "offset_mm", "direction_deg", "length_mm",
                                             "support", "rms_mm"}));
  EXPECT_EQ(s0["first_beam"].get<int>(),
            r.beam_index[static_cast<size_t>(r.segmentation.segments[0].first)]);
  EXPECT_EQ(keys(j["timings_us"]), (std::set<std::string>{"quality", "split", "approximation",
                                                          "merge", "edges", "corners", "total"}));
  const std::string svg = scan2d_svg(sample.scan, r, &plans);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("grasp case A"), std::string::npos);
  // One dot per valid beam.
  size_t dots = 0;
  for (size_t p = svg.find("<circle"); p != std::string::npos; p = svg.find("<circle", p + 1))
    ++dots;
  EXPECT_GE(dots, r.points_sensor.size());
}

TEST(Scan2dJson, MethodNamesAndTruthEntry) {
  EXPECT_EQ(parse_method("paper"), algo::SegmentationMethod::kPaper);
  EXPECT_EQ(parse_method("robust"), algo::SegmentationMethod::kRobust);
  EXPECT_THROW(parse_method("fast"), std::invalid_argument);
  const auto sample = sim::simulate_layer_scan(sim::LayerScanSetConfig{}, 2);
  const auto t = layer_sample_json(sample, "scan_0002.csv");
  EXPECT_EQ(t["scan"], "scan_0002.csv");
  EXPECT_EQ(t["corners"].size(), sample.corners.size());
  EXPECT_EQ(t["box_mm"].size(), 3u);
  EXPECT_EQ(t["T_world_sensor"].size(), 16u);
}

}  // namespace
}  // namespace depal::io
