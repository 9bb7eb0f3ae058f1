#include "depal/algorithms/vertices.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace depal::algo {

namespace {

struct Arm {
  Vec3 dir;       // away from the corner
  double length;  // from the corner to the far end
  Vec2 pixel;     // the line's image end near the corner
};

// The arms of `line` seen from a corner at `corner`: one when the corner lies near an end (an L),
// two when it lies well inside the segment (the bar of a T: the joint of touching boxes).
int arms_from(const EdgeLine& line, const Vec3& corner, double max_gap, std::array<Arm, 2>& arms,
              bool& at_end) {
  const Vec3& d = line.line.direction;
  const double s = d.dot(corner - line.start);
  const double len = line.length_mm();
  if (s < -max_gap || s > len + max_gap) return 0;
  const bool near_start = std::abs(s) <= max_gap, near_end = std::abs(s - len) <= max_gap;
  at_end = near_start || near_end;
  if (!at_end) {
    arms[0] = Arm{d, len - s, line.image_start};
    arms[1] = Arm{-d, s, line.image_end};
    return 2;
  }
  // Both ends near (a short segment): the arm runs toward the farther end.
  if (near_start && (!near_end || std::abs(s) <= std::abs(s - len)))
    arms[0] = Arm{d, len - s, line.image_start};
  else
    arms[0] = Arm{-d, s, line.image_end};
  return 1;
}

bool alike(const SceneVertex& a, const SceneVertex& b, double cos_min) {
  return a.dir1.dot(b.dir1) >= cos_min && a.dir2.dot(b.dir2) >= cos_min;
}

}  // namespace

VertexResult detect_vertices(std::span<const EdgeLine> lines, const VertexConfig& config) {
  const auto t0 = std::chrono::steady_clock::now();
  VertexResult out;
  const double max_cos = std::sin(deg2rad(config.max_angle_error_deg));  // |cos(angle)| bound
  const double merge_cos = std::cos(deg2rad(config.merge_angle_deg));
  std::vector<SceneVertex> raw;
  for (size_t i = 0; i < lines.size(); ++i) {
    for (size_t j = i + 1; j < lines.size(); ++j) {
      ++out.pairs_tested;
      const EdgeLine& a = lines[i];
      const EdgeLine& b = lines[j];
      const double c = a.line.direction.dot(b.line.direction);
      if (std::abs(c) > max_cos) continue;
      // Cheap reject: the segments' end points must come close before the lines are intersected.
      const double reach = config.max_end_gap_mm + config.max_line_distance_mm;
      const double ends = std::min({(a.start - b.start).norm(), (a.start - b.end).norm(),
                                    (a.end - b.start).norm(), (a.end - b.end).norm()});
      if (ends > 2.0 * reach) continue;
      const auto cp = closest_points(a.line, b.line);
      if (!cp || cp->distance > config.max_line_distance_mm) continue;
      const Vec3 corner = 0.5 * (cp->on_a + cp->on_b);
      if (config.line_distance_errors > 0.0) {
        const double r2 = (corner - config.rays.origin_for(corner)).squaredNorm() * 1e-6;
        if (cp->distance >
            config.line_distance_errors * (config.noise_mm + config.noise_per_m2 * r2))
          continue;
      }
      std::array<Arm, 2> arms_a, arms_b;
      bool end_a = false, end_b = false;
      const int na = arms_from(a, corner, config.max_end_gap_mm, arms_a, end_a);
      const int nb = arms_from(b, corner, config.max_end_gap_mm, arms_b, end_b);
      if (na == 0 || nb == 0 || (!end_a && !end_b)) continue;  // no X junctions
      const auto px = intersect(a.image_line, b.image_line);
      for (int ia = 0; ia < na; ++ia) {
        for (int ib = 0; ib < nb; ++ib) {
          const Arm& arm_a = arms_a[static_cast<size_t>(ia)];
          const Arm& arm_b = arms_b[static_cast<size_t>(ib)];
          SceneVertex v;
          v.position = corner;
          v.dir1 = arm_a.dir;
          v.dir2 = arm_b.dir;
          v.length1_mm = arm_a.length;
          v.length2_mm = arm_b.length;
          v.lines = {static_cast<int>(i), static_cast<int>(j)};
          if (v.dir1.cross(v.dir2).z() > 0.0) {
            std::swap(v.dir1, v.dir2);
            std::swap(v.length1_mm, v.length2_mm);
            std::swap(v.lines[0], v.lines[1]);
          }
          const Vec2 ends_px =
              0.5 * ((end_a ? arm_a.pixel : arm_b.pixel) + (end_b ? arm_b.pixel : arm_a.pixel));
          v.pixel = (px && (*px - ends_px).norm() < 12.0) ? *px : ends_px;
          v.angle_deg = rad2deg(std::acos(std::clamp(v.dir1.dot(v.dir2), -1.0, 1.0)));
          v.line_distance_mm = cp->distance;
          raw.push_back(v);
        }
      }
    }
  }
  out.candidates = static_cast<int>(raw.size());
  // Merge: running averages of alike vertices within the merge distance.
  for (const SceneVertex& v : raw) {
    SceneVertex* into = nullptr;
    for (SceneVertex& m : out.vertices) {
      if ((m.position - v.position).norm() <= config.merge_distance_mm && alike(m, v, merge_cos)) {
        into = &m;
        break;
      }
    }
    if (!into) {
      out.vertices.push_back(v);
      continue;
    }
    const double k = into->merged;
    into->position = (k * into->position + v.position) / (k + 1);
    into->dir1 = (k * into->dir1 + v.dir1).normalized();
    into->dir2 = (k * into->dir2 + v.dir2).normalized();
    into->length1_mm = std::max(into->length1_mm, v.length1_mm);
    into->length2_mm = std::max(into->length2_mm, v.length2_mm);
    into->pixel = (k * into->pixel + v.pixel) / (k + 1);
    into->angle_deg = rad2deg(std::acos(std::clamp(into->dir1.dot(into->dir2), -1.0, 1.0)));
    into->line_distance_mm = std::max(into->line_distance_mm, v.line_distance_mm);
    into->merged += 1;
  }
  out.time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace depal::algo
