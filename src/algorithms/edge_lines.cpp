#include "depal/algorithms/edge_lines.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace depal::algo {

namespace {

using Clock = std::chrono::steady_clock;

double micros_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

// Grows the piece of `start` over the pixels whose `open` flag is set (neighbours within
// `radius` pixels, Chebyshev), clearing their flags; appends its pixels to `piece`.
void grow_piece(std::vector<char>& open, int w, int h, int radius, int start,
                std::vector<int>& stack, std::vector<int>& piece) {
  stack.assign(1, start);
  open[static_cast<size_t>(start)] = 0;
  while (!stack.empty()) {
    const int p = stack.back();
    stack.pop_back();
    piece.push_back(p);
    const int r = p / w, c = p % w;
    const int r0 = std::max(0, r - radius), r1 = std::min(h - 1, r + radius);
    const int c0 = std::max(0, c - radius), c1 = std::min(w - 1, c + radius);
    for (int rr = r0; rr <= r1; ++rr) {
      for (int cc = c0; cc <= c1; ++cc) {
        const int q = rr * w + cc;
        if (!open[static_cast<size_t>(q)]) continue;
        open[static_cast<size_t>(q)] = 0;
        stack.push_back(q);
      }
    }
  }
}

// Connected components of the valid edge pixels (neighbours within `radius` pixels); returns the
// pixels of each component. The neighbour loop reads a byte mask of the valid edge pixels that
// are not labelled yet instead of the flags, the labels and the cloud.
std::vector<std::vector<int>> label_components(const OrganizedCloud& cloud, const EdgeMap& edges,
                                               int radius, std::vector<int>& label) {
  const int w = edges.width, h = edges.height;
  label.assign(edges.flags.size(), -1);
  std::vector<char> open(edges.flags.size(), 0);
  for (size_t i = 0; i < open.size(); ++i)
    open[i] = edges.flags[i] && OrganizedCloud::valid(cloud.points_mm[i]) ? 1 : 0;
  std::vector<std::vector<int>> comps;
  std::vector<int> stack;
  for (int start = 0; start < w * h; ++start) {
    if (!open[static_cast<size_t>(start)]) continue;
    const int id = static_cast<int>(comps.size());
    comps.emplace_back();
    grow_piece(open, w, h, radius, start, stack, comps.back());
    for (int p : comps.back()) label[static_cast<size_t>(p)] = id;
  }
  return comps;
}

// The least-squares 3D and image lines of a set of edge pixels.
std::optional<EdgeLine> make_line(const OrganizedCloud& cloud, std::vector<int> pixels, int id) {
  std::vector<Vec3> pts;
  std::vector<Vec2> pix;
  pts.reserve(pixels.size());
  pix.reserve(pixels.size());
  for (int p : pixels) {
    pts.push_back(cloud.points_mm[static_cast<size_t>(p)]);
    pix.emplace_back(p % cloud.width, p / cloud.width);
  }
  const auto l3 = fit_line3(pts);
  const auto l2 = fit_line2(pix);
  if (!l3 || !l2) return std::nullopt;
  EdgeLine line;
  line.line = *l3;
  double lo = 0.0, hi = 0.0;
  size_t ilo = 0, ihi = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const double s = line.line.direction.dot(pts[i] - line.line.point);
    if (i == 0 || s < lo) lo = s, ilo = i;
    if (i == 0 || s > hi) hi = s, ihi = i;
  }
  line.start = line.line.point + lo * line.line.direction;
  line.end = line.line.point + hi * line.line.direction;
  line.image_line = *l2;
  // Orient the image line like the 3D one (from the start pixel toward the end pixel).
  if (l2->direction.dot(pix[ihi] - pix[ilo]) < 0.0) {
    line.image_line.direction = -line.image_line.direction;
    line.image_line.normal = -line.image_line.normal;
    line.image_line.offset = -line.image_line.offset;
  }
  const auto project = [&](const Vec2& q) {
    return Vec2(l2->point + l2->direction.dot(q - l2->point) * l2->direction);
  };
  line.image_start = project(pix[ilo]);
  line.image_end = project(pix[ihi]);
  line.support = static_cast<int>(pts.size());
  line.component = id;
  line.pixels = std::move(pixels);
  return line;
}

// Merges collinear pieces until no pair qualifies.
int merge_collinear(const OrganizedCloud& cloud, std::vector<EdgeLine>& lines,
                    const EdgeLineConfig& config) {
  const double cos_min = std::cos(deg2rad(config.merge_angle_deg));
  int merged = 0;
  for (bool again = true; again;) {
    again = false;
    for (size_t i = 0; i < lines.size() && !again; ++i) {
      for (size_t j = i + 1; j < lines.size() && !again; ++j) {
        const EdgeLine& a = lines[i];
        const EdgeLine& b = lines[j];
        if (std::abs(a.line.direction.dot(b.line.direction)) < cos_min) continue;
        if (a.line.distance(b.start) > config.merge_distance_mm ||
            a.line.distance(b.end) > config.merge_distance_mm ||
            b.line.distance(a.start) > config.merge_distance_mm ||
            b.line.distance(a.end) > config.merge_distance_mm)
          continue;
        // Gap between the two extents along a's direction (negative = overlap).
        const Vec3& d = a.line.direction;
        const double a0 = d.dot(a.start - a.line.point), a1 = d.dot(a.end - a.line.point);
        double b0 = d.dot(b.start - a.line.point), b1 = d.dot(b.end - a.line.point);
        if (b0 > b1) std::swap(b0, b1);
        const double gap = std::max(b0 - a1, a0 - b1);
        if (gap > config.merge_gap_mm) continue;
        std::vector<int> pixels = a.pixels;
        pixels.insert(pixels.end(), b.pixels.begin(), b.pixels.end());
        auto m = make_line(cloud, std::move(pixels), a.component);
        if (!m) continue;
        lines[i] = std::move(*m);
        lines.erase(lines.begin() + static_cast<long>(j));
        ++merged;
        again = true;
      }
    }
  }
  return merged;
}

struct Extractor {
  const OrganizedCloud& cloud;
  const EdgeLineConfig& config;
  EdgeLineResult& out;
  std::vector<int> remaining;
  std::vector<Vec3> pts;
  std::vector<std::pair<double, int>> along;  // (position along the line, index into remaining)
  std::vector<char> taken;
  std::vector<Vec3> tight;               // a line's inlier points within the noise at its range
  std::vector<std::vector<int>> pieces;  // pixel sets of the component still to fit
  std::vector<std::vector<int>> found;   // the pieces a line's removal left
  std::vector<char> open;                // per image pixel: in `remaining`, not yet in a piece
  std::vector<int> stack;
  RobustLineWorkspace fit_ws;

  // Extracts lines from one component, longest support first, until nothing long remains. Each
  // line's run is removed from the piece it came from; with split_pieces the rest of that piece
  // is split into its connected pieces, each fitted on its own (largest first).
  void component(const std::vector<int>& pixels, int id) {
    pieces.assign(1, pixels);
    for (int lines = 0; lines < config.max_lines_per_component && !pieces.empty();) {
      remaining = std::move(pieces.back());
      pieces.pop_back();
      pts.clear();
      for (int p : remaining) pts.push_back(cloud.points_mm[static_cast<size_t>(p)]);
      if (!extract_one(id)) {
        out.unused_pixels += static_cast<int>(remaining.size());
        continue;
      }
      ++lines;
      if (config.split_pieces)
        split_remaining();
      else
        pieces.push_back(std::move(remaining));
    }
    for (const auto& piece : pieces) out.unused_pixels += static_cast<int>(piece.size());
  }

  // One line from `remaining` (points in `pts`): false when none is left. Its longest gap-free
  // run of inliers is removed from `remaining` whether kept or not (too short), so that the
  // extraction always makes progress.
  bool extract_one(int id) {
    if (static_cast<int>(remaining.size()) < config.min_line_pixels) return false;
    auto fit = robust_fit_line3(pts, config.robust, fit_ws);
    if (fit) tighten_to_noise(*fit);
    if (!fit || static_cast<int>(fit->inliers.size()) < config.min_line_pixels) return false;
    along.clear();
    for (int i : fit->inliers)
      along.emplace_back(fit->line.direction.dot(pts[static_cast<size_t>(i)] - fit->line.point), i);
    std::sort(along.begin(), along.end());
    size_t best_first = 0, best_len = 0, first = 0;
    for (size_t k = 1; k <= along.size(); ++k) {
      if (k == along.size() || along[k].first - along[k - 1].first > config.max_gap_mm) {
        if (k - first > best_len) best_len = k - first, best_first = first;
        first = k;
      }
    }
    const size_t best_last = best_first + best_len - 1;
    const int run = static_cast<int>(best_last - best_first + 1);
    const double length = along[best_last].first - along[best_first].first;
    if (run < config.min_line_pixels) return false;
    taken.assign(remaining.size(), 0);
    for (size_t k = best_first; k <= best_last; ++k)
      taken[static_cast<size_t>(along[k].second)] = 1;
    if (length >= config.min_length_mm) emit(best_first, best_last, id);
    size_t keep = 0;
    for (size_t i = 0; i < remaining.size(); ++i)
      if (!taken[i]) remaining[keep++] = remaining[i];
    remaining.resize(keep);
    return true;
  }

  // Splits `remaining` into its connected pieces (pixels within link_radius_px) and queues
  // them, the largest to be fitted first.
  void split_remaining() {
    if (open.empty()) open.assign(cloud.points_mm.size(), 0);
    for (int p : remaining) open[static_cast<size_t>(p)] = 1;
    found.clear();
    for (int seed : remaining) {
      if (!open[static_cast<size_t>(seed)]) continue;
      found.emplace_back();
      grow_piece(open, cloud.width, cloud.height, std::max(1, config.link_radius_px), seed, stack,
                 found.back());
    }
    std::stable_sort(found.begin(), found.end(),
                     [](const auto& a, const auto& b) { return a.size() < b.size(); });
    for (auto& piece : found) {
      if (static_cast<int>(piece.size()) < config.min_line_pixels)
        out.unused_pixels += static_cast<int>(piece.size());
      else
        pieces.push_back(std::move(piece));
    }
  }

  // The inliers within the depth noise at the line's range (EdgeLineConfig::inlier_errors),
  // refitted once by least squares.
  void tighten_to_noise(RobustLineFit& fit) {
    if (config.inlier_errors <= 0.0 || fit.inliers.empty()) return;
    Vec3 centroid = Vec3::Zero();
    for (int i : fit.inliers) centroid += pts[static_cast<size_t>(i)];
    centroid /= static_cast<double>(fit.inliers.size());
    const double r2 = (centroid - config.rays.origin_for(centroid)).squaredNorm() * 1e-6;
    const double tol =
        std::min(config.robust.inlier_mm,
                 config.inlier_errors * (config.noise_mm + config.noise_per_m2 * r2));
    if (tol >= config.robust.inlier_mm) return;
    for (int pass = 0; pass < 2; ++pass) {
      fit.inliers.clear();
      for (size_t i = 0; i < pts.size(); ++i)
        if (fit.line.distance(pts[i]) <= tol) fit.inliers.push_back(static_cast<int>(i));
      if (pass == 1 || fit.inliers.size() < 2) return;
      tight.clear();
      for (int i : fit.inliers) tight.push_back(pts[static_cast<size_t>(i)]);
      if (const auto refit = fit_line3(tight)) {
        const Vec3 d = fit.line.direction;
        fit.line = *refit;
        if (fit.line.direction.dot(d) < 0.0) fit.line.direction = -fit.line.direction;
      }
    }
  }

  void emit(size_t first, size_t last, int id) {
    std::vector<int> pixels;
    for (size_t k = first; k <= last; ++k)
      pixels.push_back(remaining[static_cast<size_t>(along[k].second)]);
    if (auto line = make_line(cloud, std::move(pixels), id)) out.lines.push_back(std::move(*line));
  }
};

}  // namespace

EdgeLineResult extract_edge_lines(const OrganizedCloud& cloud, const EdgeMap& edges,
                                  const EdgeLineConfig& config) {
  if (!edges.matches(cloud))
    throw std::invalid_argument("edge lines: edge map and cloud differ in size");
  EdgeLineResult out;
  auto t0 = Clock::now();
  const auto comps =
      label_components(cloud, edges, std::max(1, config.link_radius_px), out.component);
  out.components = static_cast<int>(comps.size());
  out.components_us = micros_since(t0);
  t0 = Clock::now();
  Extractor ex{cloud, config, out, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}};
  for (size_t i = 0; i < comps.size(); ++i) {
    if (static_cast<int>(comps[i].size()) < config.min_component_pixels) {
      ++out.small_components;
      continue;
    }
    ex.component(comps[i], static_cast<int>(i));
  }
  out.merged = merge_collinear(cloud, out.lines, config);
  out.fit_us = micros_since(t0);
  return out;
}

}  // namespace depal::algo
