#include <gtest/gtest.h>

#include "depal/geometry/box_overlap.hpp"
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

}  // namespace
}  // namespace depal::sim
