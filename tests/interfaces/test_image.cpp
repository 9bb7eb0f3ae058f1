#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <filesystem>
#include <limits>

#include "depal/interfaces/image.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {
namespace {

const Rgb kRed{255, 0, 0};

int count(const Image& img, Rgb c) {
  int n = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) n += img.at(x, y) == c;
  return n;
}

TEST(Image, SetBlendAndBounds) {
  Image img(4, 3, Rgb{10, 20, 30});
  EXPECT_EQ(img.rgb().size(), 36u);
  EXPECT_EQ(img.at(3, 2), (Rgb{10, 20, 30}));
  img.set(1, 1, Rgb{110, 220, 30}, 0.5);
  EXPECT_EQ(img.at(1, 1), (Rgb{60, 120, 30}));
  img.set(-1, 0, kRed);
  img.set(4, 0, kRed);
  EXPECT_EQ(count(img, kRed), 0);
  EXPECT_THROW(img.at(4, 0), std::out_of_range);
  EXPECT_THROW(Image(0, 5), std::invalid_argument);
}

TEST(Image, Lines) {
  Image img(20, 10);
  draw_line(img, Vec2(2, 3), Vec2(8, 3), kRed);
  EXPECT_EQ(count(img, kRed), 7);
  for (int x = 2; x <= 8; ++x) EXPECT_EQ(img.at(x, 3), kRed);
  Image diag(20, 20);
  draw_line(diag, Vec2(-100, -100), Vec2(200, 200), kRed);  // clipped to the diagonal
  EXPECT_EQ(count(diag, kRed), 20);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(diag.at(i, i), kRed);
  Image thick(20, 20);
  draw_line(thick, Vec2(5, 10), Vec2(14, 10), kRed, 3);
  EXPECT_EQ(count(thick, kRed), 12 * 3);  // square caps: x 4..15, y 9..11
  // Degenerate, non-finite and huge coordinates neither crash nor draw outside.
  Image none(10, 10);
  const double inf = std::numeric_limits<double>::infinity();
  draw_line(none, Vec2(std::nan(""), 0), Vec2(5, 5), kRed);
  draw_line(none, Vec2(-inf, 0), Vec2(5, 5), kRed);
  draw_line(none, Vec2(-1e300, -50), Vec2(1e300, -50), kRed);
  draw_line(none, Vec2(-1e308, 5), Vec2(1e308, 5), kRed);
  fill_polygon(none, std::vector<Vec2>{{-1e300, -1e300}, {1e300, -1e300}, {0, -20}}, kRed);
  draw_circle(none, Vec2(1e300, 0), 1e301, kRed);
  EXPECT_LE(count(none, kRed), 10);  // at most the one row crossing the image
  Image dotimg(5, 5);
  draw_line(dotimg, Vec2(2, 2), Vec2(2, 2), kRed);
  EXPECT_EQ(count(dotimg, kRed), 1);
}

TEST(Image, Polygons) {
  Image img(12, 10);
  const std::vector<Vec2> rect{{2, 2}, {6, 2}, {6, 5}, {2, 5}};
  fill_polygon(img, rect, kRed);
  EXPECT_EQ(count(img, kRed), 4 * 3);  // its area: x 2..5, y 2..4
  EXPECT_EQ(img.at(2, 2), kRed);
  EXPECT_EQ(img.at(5, 4), kRed);
  EXPECT_NE(img.at(6, 4), kRed);
  EXPECT_NE(img.at(5, 5), kRed);
  // A neighbour sharing the edge x = 6 does not overlap.
  fill_polygon(img, std::vector<Vec2>{{6, 2}, {9, 2}, {9, 5}, {6, 5}}, Rgb{0, 255, 0});
  EXPECT_EQ(count(img, kRed), 12);
  Image outline(12, 10);
  draw_polygon(outline, rect, kRed);
  EXPECT_EQ(count(outline, kRed), 2 * 5 + 2 * 2);
  EXPECT_NE(outline.at(4, 3), kRed);
  // Concave "U": the notch stays empty (even-odd rule).
  Image u(12, 12);
  fill_polygon(
      u, std::vector<Vec2>{{1, 1}, {3, 1}, {3, 8}, {7, 8}, {7, 1}, {9, 1}, {9, 10}, {1, 10}}, kRed);
  EXPECT_NE(u.at(5, 4), kRed);
  EXPECT_EQ(u.at(2, 4), kRed);
  EXPECT_EQ(u.at(5, 9), kRed);
  // Translucent fill blends.
  Image a(4, 4, Rgb{0, 0, 200});
  fill_polygon(a, std::vector<Vec2>{{-1, -1}, {5, -1}, {5, 5}, {-1, 5}}, Rgb{200, 0, 0}, 0.25);
  EXPECT_EQ(a.at(0, 0), (Rgb{50, 0, 150}));
}

TEST(Image, CirclesAndCrosses) {
  Image img(40, 40);
  draw_circle(img, Vec2(20, 20), 8, kRed, true);
  const double area = kPi * 8.5 * 8.5;
  EXPECT_NEAR(count(img, kRed), area, 0.1 * area);
  Image ring(40, 40);
  draw_circle(ring, Vec2(20, 20), 8, kRed);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x)
      if (ring.at(x, y) == kRed) {
        EXPECT_NEAR((Vec2(x, y) - Vec2(20, 20)).norm(), 8.0, 0.5);
      }
  EXPECT_GT(count(ring, kRed), 40);
  EXPECT_NE(ring.at(20, 20), kRed);
  Image cross(11, 11);
  draw_cross(cross, Vec2(5, 5), 3, kRed);
  EXPECT_EQ(count(cross, kRed), 13);
}

TEST(Image, GrayImageUsesPercentiles) {
  std::vector<double> v;
  for (int i = 0; i < 200; ++i) v.push_back(i);
  v[5] = std::nan("");
  v[6] = 1e9;  // an outlier must not wash out the rest
  const Image img = gray_image(20, 10, v);
  EXPECT_EQ(img.at(5, 0), (Rgb{0, 0, 96}));
  EXPECT_LT(img.at(0, 0).r, img.at(10, 5).r);
  EXPECT_LT(img.at(10, 5).r, img.at(19, 9).r);
  EXPECT_GT(img.at(10, 5).r, 100);
  EXPECT_LT(img.at(10, 5).r, 190);
  EXPECT_THROW(gray_image(20, 9, v), std::invalid_argument);
}

TEST(Image, PngRoundTrip) {
  Image img(17, 9, Rgb{1, 2, 3});
  draw_line(img, Vec2(0, 0), Vec2(16, 8), Rgb{250, 128, 7});
  const std::string png = encode_png(img);
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  png_image in{};
  in.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_memory(&in, png.data(), png.size()));
  EXPECT_EQ(in.width, 17u);
  EXPECT_EQ(in.height, 9u);
  in.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> back(PNG_IMAGE_SIZE(in));
  ASSERT_TRUE(png_image_finish_read(&in, nullptr, back.data(), 0, nullptr));
  EXPECT_EQ(back, img.rgb());
  const auto dir =
      std::filesystem::temp_directory_path() / ("depal_png_" + std::to_string(::getpid()));
  write_png((dir / "o.png").string(), img);
  EXPECT_EQ(read_file((dir / "o.png").string()), png);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace depal::io
