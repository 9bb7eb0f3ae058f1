#include "depal/interfaces/image.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "depal/interfaces/text.hpp"

namespace depal::io {

namespace {

/// Clips segment a-b to the box [lo, hi]^2 (Liang-Barsky); false when nothing is left.
bool clip(Vec2& a, Vec2& b, const Vec2& lo, const Vec2& hi) {
  double t0 = 0.0, t1 = 1.0;
  const Vec2 d = b - a;
  for (int k = 0; k < 2; ++k) {
    for (const auto& [p, q] : {std::pair{-d[k], a[k] - lo[k]}, std::pair{d[k], hi[k] - a[k]}}) {
      if (p == 0.0) {
        if (q < 0.0) return false;
        continue;
      }
      const double t = q / p;
      if (p < 0.0)
        t0 = std::max(t0, t);
      else
        t1 = std::min(t1, t);
    }
  }
  if (t0 > t1) return false;
  const Vec2 a0 = a;
  a = a0 + t0 * d;
  b = a0 + t1 * d;
  return true;
}

/// A thickness x thickness square of pixels around (x, y).
void dot(Image& img, int x, int y, Rgb c, int thickness) {
  const int lo = -(thickness - 1) / 2;
  for (int dy = lo; dy < lo + thickness; ++dy)
    for (int dx = lo; dx < lo + thickness; ++dx) img.set(x + dx, y + dy, c);
}

int round_int(double v) {
  return static_cast<int>(std::lround(v));
}

/// v clamped to [lo, hi] before the conversion, so huge coordinates never overflow an int.
int clamp_int(double v, int lo, int hi) {
  return static_cast<int>(std::clamp(v, static_cast<double>(lo), static_cast<double>(hi)));
}

}  // namespace

Image::Image(int width, int height, Rgb fill) : width_(width), height_(height) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("Image: width and height must be > 0");
  rgb_.resize(static_cast<size_t>(width) * static_cast<size_t>(height) * 3);
  for (size_t i = 0; i < rgb_.size(); i += 3) {
    rgb_[i] = fill.r;
    rgb_[i + 1] = fill.g;
    rgb_[i + 2] = fill.b;
  }
}

Rgb Image::at(int x, int y) const {
  if (!contains(x, y)) throw std::out_of_range("Image::at");
  const size_t i =
      (static_cast<size_t>(y) * static_cast<size_t>(width_) + static_cast<size_t>(x)) * 3;
  return Rgb{rgb_[i], rgb_[i + 1], rgb_[i + 2]};
}

void Image::set(int x, int y, Rgb c, double alpha) {
  if (!contains(x, y)) return;
  const size_t i =
      (static_cast<size_t>(y) * static_cast<size_t>(width_) + static_cast<size_t>(x)) * 3;
  if (alpha >= 1.0) {
    rgb_[i] = c.r;
    rgb_[i + 1] = c.g;
    rgb_[i + 2] = c.b;
    return;
  }
  const double a = std::clamp(alpha, 0.0, 1.0);
  const auto mix = [a](std::uint8_t old, std::uint8_t v) {
    return static_cast<std::uint8_t>(std::lround((1.0 - a) * old + a * v));
  };
  rgb_[i] = mix(rgb_[i], c.r);
  rgb_[i + 1] = mix(rgb_[i + 1], c.g);
  rgb_[i + 2] = mix(rgb_[i + 2], c.b);
}

Image gray_image(int width, int height, std::span<const double> values, Rgb invalid) {
  Image img(width, height);
  if (values.size() != static_cast<size_t>(width) * static_cast<size_t>(height))
    throw std::invalid_argument("gray_image: need width * height values");
  std::vector<double> finite;
  for (double v : values)
    if (std::isfinite(v)) finite.push_back(v);
  double lo = 0.0, hi = 1.0;
  if (!finite.empty()) {
    // Percentiles, not min/max: a few outliers must not wash out the picture.
    const auto nth = [&](double q) {
      auto it =
          finite.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(finite.size() - 1));
      std::nth_element(finite.begin(), it, finite.end());
      return *it;
    };
    lo = nth(0.01);
    hi = nth(0.99);
  }
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double v =
          values[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)];
      if (!std::isfinite(v)) {
        img.set(x, y, invalid);
        continue;
      }
      const double t = hi > lo ? std::clamp((v - lo) / (hi - lo), 0.0, 1.0) : 0.5;
      const auto g = static_cast<std::uint8_t>(std::lround(40.0 + 215.0 * t));
      img.set(x, y, Rgb{g, g, g});
    }
  return img;
}

void draw_line(Image& img, const Vec2& a, const Vec2& b, Rgb c, int thickness) {
  if (!a.allFinite() || !b.allFinite() || thickness < 1) return;
  Vec2 p = a, q = b;
  const double margin = thickness;
  if (!clip(p, q, Vec2::Constant(-margin),
            Vec2(img.width() - 1 + margin, img.height() - 1 + margin)))
    return;
  const int steps = std::max(1, static_cast<int>(std::ceil((q - p).cwiseAbs().maxCoeff())));
  for (int i = 0; i <= steps; ++i) {
    const Vec2 s = p + (q - p) * (static_cast<double>(i) / steps);
    dot(img, round_int(s.x()), round_int(s.y()), c, thickness);
  }
}

void draw_polygon(Image& img, std::span<const Vec2> vertices, Rgb c, int thickness) {
  for (size_t i = 0; i < vertices.size(); ++i)
    draw_line(img, vertices[i], vertices[(i + 1) % vertices.size()], c, thickness);
}

void fill_polygon(Image& img, std::span<const Vec2> vertices, Rgb c, double alpha) {
  if (vertices.size() < 3) return;
  double ymin = vertices[0].y(), ymax = ymin;
  for (const Vec2& v : vertices) {
    if (!v.allFinite()) return;
    ymin = std::min(ymin, v.y());
    ymax = std::max(ymax, v.y());
  }
  const int y0 = clamp_int(std::ceil(ymin), 0, img.height());
  const int y1 = clamp_int(std::ceil(ymax) - 1, -1, img.height() - 1);
  std::vector<double> xs;
  for (int y = y0; y <= y1; ++y) {
    xs.clear();
    for (size_t i = 0; i < vertices.size(); ++i) {
      const Vec2& p = vertices[i];
      const Vec2& q = vertices[(i + 1) % vertices.size()];
      if ((p.y() <= y) == (q.y() <= y)) continue;  // half-open: each crossing counted once
      xs.push_back(p.x() + (y - p.y()) * (q.x() - p.x()) / (q.y() - p.y()));
    }
    std::sort(xs.begin(), xs.end());
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      const int x0 = clamp_int(std::ceil(xs[k]), 0, img.width());
      const int x1 = clamp_int(std::ceil(xs[k + 1]) - 1, -1, img.width() - 1);
      for (int x = x0; x <= x1; ++x) img.set(x, y, c, alpha);
    }
  }
}

void draw_circle(Image& img, const Vec2& centre, double radius, Rgb c, bool filled) {
  if (!centre.allFinite() || !std::isfinite(radius) || radius < 0) return;
  const int x0 = clamp_int(std::floor(centre.x() - radius - 1), 0, img.width());
  const int x1 = clamp_int(std::ceil(centre.x() + radius + 1), -1, img.width() - 1);
  const int y0 = clamp_int(std::floor(centre.y() - radius - 1), 0, img.height());
  const int y1 = clamp_int(std::ceil(centre.y() + radius + 1), -1, img.height() - 1);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double d = (Vec2(x, y) - centre).norm();
      if (filled ? d <= radius + 0.5 : std::abs(d - radius) <= 0.5) img.set(x, y, c);
    }
}

void draw_cross(Image& img, const Vec2& centre, int half_size, Rgb c, int thickness) {
  draw_line(img, centre - Vec2(half_size, 0), centre + Vec2(half_size, 0), c, thickness);
  draw_line(img, centre - Vec2(0, half_size), centre + Vec2(0, half_size), c, thickness);
}

std::string encode_png(const Image& img) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(img.width());
  png.height = static_cast<png_uint_32>(img.height());
  png.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = 0;
  // First call sizes the buffer, the second writes it.
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, img.rgb().data(), 0, nullptr))
    throw std::runtime_error(std::string("PNG encoding failed: ") + png.message);
  std::string out(size, '\0');
  if (!png_image_write_to_memory(&png, out.data(), &size, 0, img.rgb().data(), 0, nullptr))
    throw std::runtime_error(std::string("PNG encoding failed: ") + png.message);
  out.resize(size);
  return out;
}

void write_png(const std::string& path, const Image& img) {
  write_file_atomic(path, encode_png(img));
}

}  // namespace depal::io
