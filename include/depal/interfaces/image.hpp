#pragma once
// A small RGB raster for overlays (range images with edges, lines, vertices and boxes), drawing
// primitives and PNG output. Pixel (x, y) = (column, row); the pixel centre is at integer
// coordinates; everything drawn outside the image is clipped.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "depal/geometry/types.hpp"

namespace depal::io {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

class Image {
 public:
  Image(int width, int height, Rgb fill = {});  ///< throws std::invalid_argument for sizes <= 0
  int width() const { return width_; }
  int height() const { return height_; }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }
  Rgb at(int x, int y) const;  ///< throws std::out_of_range outside
  /// Sets a pixel, blending with the current colour by alpha in [0, 1]; no-op outside.
  void set(int x, int y, Rgb c, double alpha = 1.0);
  /// Row-major RGB bytes, 3 per pixel.
  const std::vector<std::uint8_t>& rgb() const { return rgb_; }

 private:
  int width_, height_;
  std::vector<std::uint8_t> rgb_;
};

/// A grey image of one scalar per pixel (row-major, width * height values): the finite values'
/// 1st..99th percentile range mapped to dark..bright (clamped); non-finite values get `invalid`.
Image gray_image(int width, int height, std::span<const double> values, Rgb invalid = {0, 0, 96});

/// Line from a to b (pixel coordinates), `thickness` pixels wide.
void draw_line(Image& img, const Vec2& a, const Vec2& b, Rgb c, int thickness = 1);
/// Closed polygon outline.
void draw_polygon(Image& img, std::span<const Vec2> vertices, Rgb c, int thickness = 1);
/// Filled polygon (even-odd rule at pixel centres; a centre on a left/top edge is inside, on a
/// right/bottom edge outside, so polygons sharing an edge never overlap and an integer rectangle
/// fills exactly its area), blended by alpha.
void fill_polygon(Image& img, std::span<const Vec2> vertices, Rgb c, double alpha = 1.0);
/// Circle outline (or disc when filled) of the given radius in pixels.
void draw_circle(Image& img, const Vec2& centre, double radius, Rgb c, bool filled = false);
/// An axis-aligned "+" marker with arms of half_size pixels.
void draw_cross(Image& img, const Vec2& centre, int half_size, Rgb c, int thickness = 1);

/// PNG (8-bit RGB) bytes of the image.
std::string encode_png(const Image& img);
/// Writes the PNG atomically (write_file_atomic).
void write_png(const std::string& path, const Image& img);

}  // namespace depal::io
