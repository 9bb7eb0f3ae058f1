#include <gtest/gtest.h>

#include <set>

#include "depal/geometry/box_overlap.hpp"
#include "depal/sim/scenes3d.hpp"

namespace depal::sim {
namespace {

constexpr SceneKind kKinds[] = {SceneKind::jumbled, SceneKind::neat, SceneKind::tight};

double min_z(const OrientedBox& b) {
  double z = 1e18;
  for (const Vec3& c : b.corners_world()) z = std::min(z, c.z());
  return z;
}

TEST(Scenes3d, DeterministicFromSeed) {
  const SceneGenConfig cfg;
  for (SceneKind k : kKinds) {
    const Scene a = generate_scene(k, cfg, 5), b = generate_scene(k, cfg, 5),
                c = generate_scene(k, cfg, 6);
    ASSERT_EQ(a.boxes.size(), b.boxes.size());
    ASSERT_FALSE(a.boxes.empty()) << to_string(k);
    bool differs = a.boxes.size() != c.boxes.size();
    for (size_t i = 0; i < a.boxes.size(); ++i) {
      EXPECT_TRUE(a.boxes[i].box.T_world_box.isApprox(b.boxes[i].box.T_world_box, 0.0));
      EXPECT_EQ(a.boxes[i].model, b.boxes[i].model);
      if (i < c.boxes.size())
        differs |= !a.boxes[i].box.T_world_box.isApprox(c.boxes[i].box.T_world_box);
    }
    EXPECT_TRUE(differs) << to_string(k);
  }
}

TEST(Scenes3d, NoInterpenetrationAndEveryBoxSupported) {
  const SceneGenConfig cfg;
  for (SceneKind k : kKinds) {
    for (std::uint64_t seed = 1; seed <= 15; ++seed) {
      const Scene s = generate_scene(k, cfg, seed);
      const OrientedBox pallet = s.pallet_body();
      for (size_t i = 0; i < s.boxes.size(); ++i) {
        const OrientedBox& b = s.boxes[i].box;
        SCOPED_TRACE(std::string(to_string(k)) + " seed " + std::to_string(seed) + " box " +
                     std::to_string(i));
        EXPECT_FALSE(boxes_overlap(b, pallet));
        EXPECT_GE(min_z(b), -1e-6);
        for (size_t j = i + 1; j < s.boxes.size(); ++j)
          EXPECT_FALSE(boxes_overlap(b, s.boxes[j].box));
        // Supported: lowered by 0.5 mm it would hit the pallet or a box whose footprint holds
        // the centre of mass (for layers: the bounding rectangle of the supporting boxes).
        OrientedBox lowered = b;
        lowered.T_world_box.translation().z() -= 0.5;
        Vec2 lo = Vec2::Constant(1e18), hi = Vec2::Constant(-1e18);
        bool any = false;
        auto add = [&](const OrientedBox& o) {
          any = true;
          for (const Vec3& c : o.corners_world()) {
            lo = lo.cwiseMin(c.head<2>());
            hi = hi.cwiseMax(c.head<2>());
          }
        };
        if (boxes_overlap(lowered, pallet)) add(pallet);
        for (size_t j = 0; j < s.boxes.size(); ++j)
          if (j != i && boxes_overlap(lowered, s.boxes[j].box)) {
            EXPECT_TRUE(is_untilted(s.boxes[j].box)) << "rests on a tilted box";
            add(s.boxes[j].box);
          }
        ASSERT_TRUE(any) << "floating";
        const Vec2 com = b.centre().head<2>();
        EXPECT_TRUE((com.array() >= lo.array()).all() && (com.array() <= hi.array()).all());
        // Inside the pallet's footprint.
        for (const Vec3& c : b.corners_world()) {
          EXPECT_LE(std::abs(c.x()), 750.0 + 1e-6);
          EXPECT_LE(std::abs(c.y()), 350.0 + 1e-6);
        }
      }
    }
  }
}

TEST(Scenes3d, JumbledPilesMixStackAndTilt) {
  const SceneGenConfig cfg;
  int stacked = 0, tilted = 0, boxes = 0;
  std::set<std::string> models;
  for (std::uint64_t seed = 1; seed <= 15; ++seed) {
    const Scene s = generate_scene(SceneKind::jumbled, cfg, seed);
    boxes += static_cast<int>(s.boxes.size());
    for (size_t i = 0; i < s.boxes.size(); ++i) {
      models.insert(s.boxes[i].model);
      tilted += !is_untilted(s.boxes[i].box);
      const auto sup = supporters_of(s, static_cast<int>(i));
      stacked += std::any_of(sup.begin(), sup.end(), [](int j) { return j >= 0; });
    }
  }
  EXPECT_GE(boxes, 15 * 8);  // most of the 12 boxes per scene find a place
  EXPECT_GT(stacked, 15);
  EXPECT_GT(tilted, 10);
  EXPECT_EQ(models, (std::set<std::string>{"carton", "tray"}));
}

/// Gaps between face-adjacent boxes of the same layer (projections overlapping by > 20 mm on
/// the other horizontal axis); all layered boxes are axis aligned when there is no yaw jitter.
std::vector<double> neighbour_gaps(const Scene& s) {
  std::vector<double> gaps;
  for (size_t i = 0; i < s.boxes.size(); ++i)
    for (size_t j = i + 1; j < s.boxes.size(); ++j) {
      const OrientedBox &a = s.boxes[i].box, &b = s.boxes[j].box;
      if (std::abs(a.centre().z() - b.centre().z()) > 1e-6) continue;
      const double sep = sat_separation(a, b);
      if (sep > 50.0) continue;
      Vec2 alo = Vec2::Constant(1e18), ahi = -alo, blo = alo, bhi = -alo;
      for (const Vec3& c : a.corners_world())
        alo = alo.cwiseMin(c.head<2>()), ahi = ahi.cwiseMax(c.head<2>());
      for (const Vec3& c : b.corners_world())
        blo = blo.cwiseMin(c.head<2>()), bhi = bhi.cwiseMax(c.head<2>());
      const Vec2 overlap = ahi.cwiseMin(bhi) - alo.cwiseMax(blo);
      if (overlap.x() > 20.0 || overlap.y() > 20.0) gaps.push_back(sep);
    }
  return gaps;
}

TEST(Scenes3d, TightLayersHaveGapsOfOneToThreeMillimetres) {
  const SceneGenConfig cfg;
  size_t n = 0;
  std::set<std::string> models;
  for (std::uint64_t seed = 1; seed <= 15; ++seed) {
    const Scene s = generate_scene(SceneKind::tight, cfg, seed);
    for (const auto& b : s.boxes) models.insert(b.model);
    for (const auto& b : s.boxes) EXPECT_TRUE(is_untilted(b.box));
    for (double g : neighbour_gaps(s)) {
      EXPECT_GE(g, 1.0 - 1e-9);
      EXPECT_LE(g, 3.0 + 1e-9);
      ++n;
    }
  }
  EXPECT_GT(n, 100u);
  EXPECT_EQ(models.size(), 2u);
}

TEST(Scenes3d, NeatLayersHaveGapsAndBothModels) {
  SceneGenConfig cfg;
  cfg.neat_yaw_jitter_deg = 0.0;  // exact nominal gaps
  size_t n = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const Scene s = generate_scene(SceneKind::neat, cfg, seed);
    std::set<std::string> models;
    for (const auto& b : s.boxes) models.insert(b.model);
    EXPECT_EQ(models.size(), 2u) << "seed " << seed;
    for (double g : neighbour_gaps(s)) {
      EXPECT_GE(g, 5.0 - 1e-9);
      EXPECT_LE(g, 30.0 + 1e-9);
      ++n;
    }
  }
  EXPECT_GT(n, 50u);
}

TEST(Scenes3d, KindNamesAndBadConfig) {
  for (SceneKind k : kKinds) EXPECT_EQ(parse_scene_kind(to_string(k)), k);
  EXPECT_THROW(parse_scene_kind("messy"), std::invalid_argument);
  SceneGenConfig cfg;
  cfg.models.clear();
  EXPECT_THROW(generate_scene(SceneKind::neat, cfg, 1), std::invalid_argument);
  cfg = SceneGenConfig{};
  cfg.tight_gap_max_mm = 0.5;
  EXPECT_THROW(generate_scene(SceneKind::tight, cfg, 1), std::invalid_argument);
}

}  // namespace
}  // namespace depal::sim
