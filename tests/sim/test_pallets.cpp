#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "depal/geometry/box_overlap.hpp"
#include "depal/geometry/pose.hpp"
#include "depal/sim/pallets.hpp"

namespace depal::sim {
namespace {

TEST(Pallets, LayeredPalletsAreOneSizeNotThePapersAndFitTheCell) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Scene s = random_pallet(PalletMode::layer2d, seed);
    ASSERT_FALSE(s.boxes.empty());
    const Vec3 size = s.boxes[0].box.size_mm;
    EXPECT_FALSE(std::max(size.x(), size.y()) == 350 && std::min(size.x(), size.y()) == 250);
    const auto c = fit_cell_to_scene(cell::CellConfig::paper_setup(), s, PalletMode::layer2d);
    EXPECT_EQ(c.layer_height_mm, size.z());
    EXPECT_GE(c.box_size_mm.x() - c.box_size_mm.y(), 80.0);  // room for the vacuum test
    EXPECT_NEAR(std::fmod(c.max_heap_height_mm, c.layer_height_mm), 0.0, 1e-9);
    for (size_t i = 0; i < s.boxes.size(); ++i)
      for (size_t j = 0; j < i; ++j) EXPECT_FALSE(boxes_overlap(s.boxes[i].box, s.boxes[j].box));
  }
  EXPECT_EQ(random_pallet(PalletMode::layer2d, 5).boxes.size(),
            random_pallet(PalletMode::layer2d, 5).boxes.size());
}

// Layer patterns of the 2D generator: layers square to the pallet, layers at an arbitrary yaw
// and scattered boxes each at its own yaw; every box above the first layer stands on one below.
TEST(Pallets, LayeredPalletsHaveGeneralPatternsAndStableStacks) {
  int square = 0, turned = 0, scattered = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const Scene s = random_pallet(PalletMode::layer2d, seed);
    const double h = s.boxes[0].box.size_mm.z();
    std::map<long, std::vector<double>> yaws;  // per layer, yaw mod 90 deg
    for (const SceneBox& b : s.boxes) {
      const Vec3 x = b.box.T_world_box.linear().col(0);
      const long layer = std::lround(b.box.centre().z() / h - 0.5);
      yaws[layer].push_back(std::fmod(rad2deg(std::atan2(x.y(), x.x())) + 360.0, 90.0));
      if (layer == 0) continue;
      bool on = false;  // the centre of mass lies on the top face of a box of the layer below
      for (const SceneBox& o : s.boxes) {
        if (std::lround(o.box.centre().z() / h - 0.5) != layer - 1) continue;
        const Vec3 q = o.box.T_world_box.inverse() * b.box.centre();
        on = on || (std::abs(q.x()) <= 0.5 * o.box.size_mm.x() &&
                    std::abs(q.y()) <= 0.5 * o.box.size_mm.y());
      }
      EXPECT_TRUE(on) << "seed " << seed;
    }
    for (const auto& [layer, y] : yaws) {
      const auto [lo, hi] = std::minmax_element(y.begin(), y.end());
      const double spread = std::min(*hi - *lo, 90.0 - (*hi - *lo));
      const double off_square = std::min(*lo, 90.0 - *lo);
      scattered += spread > 10.0;
      square += spread <= 10.0 && off_square < 3.0;
      turned += spread <= 10.0 && off_square > 5.0;
    }
  }
  EXPECT_GT(square, 10);
  EXPECT_GT(turned, 10);
  EXPECT_GT(scattered, 3);
}

TEST(Pallets, MixedPalletsMixSizes) {
  int mixed = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const Scene s = random_pallet(PalletMode::sweep3d, seed);
    bool differ = false;
    for (const auto& b : s.boxes)
      differ = differ || (b.box.size_mm - s.boxes[0].box.size_mm).norm() > 1;
    mixed += differ;
  }
  EXPECT_GE(mixed, 5);
  const Scene s = random_pallet(PalletMode::sweep3d, 1);
  EXPECT_THROW(fit_cell_to_scene(cell::CellConfig::paper_setup(), s, PalletMode::layer2d),
               std::invalid_argument);
  EXPECT_THROW(parse_pallet_mode("3d"), std::invalid_argument);
}

TEST(Pallets, MixedPalletsOfOtherModelsUseOnlyThoseSizes) {
  const std::vector<algo::BoxModel> models{{"big", Vec3(500, 350, 250)},
                                           {"small", Vec3(320, 240, 150)}};
  int boxes = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed)
    for (const auto& b : random_pallet(PalletMode::sweep3d, seed, models).boxes) {
      ++boxes;
      bool known = false;
      for (const auto& m : models) known = known || (b.box.size_mm - m.size_mm).norm() < 1e-9;
      EXPECT_TRUE(known) << b.box.size_mm.transpose();
    }
  EXPECT_GT(boxes, 10);
}

}  // namespace
}  // namespace depal::sim
