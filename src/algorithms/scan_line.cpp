#include "depal/algorithms/scan_line.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace depal::algo {

namespace {

using Clock = std::chrono::steady_clock;

double micros(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

/// Unit depth direction at p (away from the sensor).
Vec2 depth_direction(const Vec2& p, DepthAxis axis) {
  if (axis == DepthAxis::kY) return Vec2::UnitY();
  const double r = p.norm();
  return r > 0.0 ? Vec2(p / r) : Vec2::UnitX();
}

double depth_of(const Vec2& p, DepthAxis axis) {
  return axis == DepthAxis::kY ? p.y() : p.norm();
}

/// RMS orthogonal residual of the least-squares line through three points (closed form: the
/// smallest eigenvalue of their scatter matrix), without the trigonometry of a full fit.
double rms3(const Vec2& a, const Vec2& b, const Vec2& c) {
  const Vec2 m = (a + b + c) / 3.0;
  const Vec2 da = a - m, db = b - m, dc = c - m;
  const double sxx = da.x() * da.x() + db.x() * db.x() + dc.x() * dc.x();
  const double syy = da.y() * da.y() + db.y() * db.y() + dc.y() * dc.y();
  const double sxy = da.x() * da.y() + db.x() * db.y() + dc.x() * dc.y();
  const double tr = sxx + syy, det = sxx * syy - sxy * sxy;
  const double lmin = 0.5 * (tr - std::sqrt(std::max(0.0, tr * tr - 4.0 * det)));
  return std::sqrt(std::max(0.0, lmin) / 3.0);
}

/// Distance of p from the infinite line through a and b (|p - a| when a == b).
double distance_to_chord(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double len = d.norm();
  const Vec2 ap = p - a;
  if (len < 1e-12) return ap.norm();
  return std::abs(d.x() * ap.y() - d.y() * ap.x()) / len;
}

/// Orients the line's normal toward the sensor (against the depth direction at its centroid).
void orient_toward_sensor(Line2& line, DepthAxis axis) {
  if (line.normal.dot(depth_direction(line.point, axis)) > 0.0) {
    line.normal = -line.normal;
    line.direction = -line.direction;
    line.offset = -line.offset;
  }
}

class Segmenter {
 public:
  Segmenter(std::span<const Vec2> points, const ScanLineConfig& config, ScanLineWorkspace& ws,
            ScanLineResult& out)
      : p_(points),
        cfg_(config),
        ws_(ws),
        out_(out),
        robust_(config.method == SegmentationMethod::kRobust) {}

  void run() {
    const auto t0 = Clock::now();
    prepare();
    quality();
    if (robust_) reject_mixed_pixels();
    const auto t1 = Clock::now();
    split();
    const auto t2 = Clock::now();
    approximate();
    const auto t3 = Clock::now();
    merge();
    const auto t4 = Clock::now();
    edges();
    const auto t5 = Clock::now();
    out_.timing = {micros(t0, t1), micros(t1, t2), micros(t2, t3),
                   micros(t3, t4), micros(t4, t5), micros(t0, t5)};
  }

 private:
  int n() const { return static_cast<int>(p_.size()); }
  double jump_threshold() const { return 2.0 * (cfg_.resolution_mm + cfg_.random_error_mm); }

  void prepare() {
    out_.segments.clear();
    out_.edges.clear();
    out_.rho_mm = out_.t_split_mm = out_.noise_sigma_mm = 0.0;
    out_.smooth_points = out_.rejected_points = 0;
    ws_.usable.assign(p_.size(), 1);
    ws_.weights.assign(p_.size(), 1.0);
    ws_.scratch.clear();
  }

  // Stage 1, eq. (5). The robust method also collects, per smooth point, its distance from the
  // chord of its neighbours: for i.i.d. orthogonal noise sigma that distance has standard
  // deviation sigma * sqrt(3/2), which gives a noise estimate immune to outliers via the median.
  void quality() {
    const double jump = jump_threshold();
    double sum = 0.0;
    int np = 0;
    for (int i = 1; i + 1 < n(); ++i) {
      const Vec2 &a = p_[i - 1], &b = p_[i], &c = p_[i + 1];
      if (std::abs(depth_of(c, cfg_.depth) - depth_of(a, cfg_.depth)) > jump) continue;
      sum += rms3(a, b, c);
      ++np;
      if (robust_) ws_.scratch.push_back(distance_to_chord(b, a, c));
    }
    out_.smooth_points = np;
    out_.rho_mm = np > 0 ? sum / np : 0.0;
    out_.t_split_mm = out_.rho_mm + cfg_.resolution_mm;
    if (robust_ && !ws_.scratch.empty()) {
      auto mid = ws_.scratch.begin() + static_cast<std::ptrdiff_t>(ws_.scratch.size() / 2);
      std::nth_element(ws_.scratch.begin(), mid, ws_.scratch.end());
      out_.noise_sigma_mm = 1.4826 * *mid / std::sqrt(1.5);
      out_.t_split_mm = std::max(out_.t_split_mm, cfg_.split_sigmas * out_.noise_sigma_mm);
    }
  }

  // A mixed pixel (a beam straddling a jump) or an isolated outlier lies far from the straight
  // continuation of both its left and its right neighbours; a point on any surface, even seen at a
  // grazing angle, lies on the continuation of at least one side.
  void reject_mixed_pixels() {
    const double jump = jump_threshold();
    for (int i = 2; i + 2 < n(); ++i) {
      const double dl = distance_to_chord(p_[i], p_[i - 2], p_[i - 1]);
      const double dr = distance_to_chord(p_[i], p_[i + 1], p_[i + 2]);
      if (dl > jump && dr > jump) ws_.usable[static_cast<size_t>(i)] = 0;
    }
    ws_.kept.clear();
    for (int i = 0; i < n(); ++i)
      if (ws_.usable[static_cast<size_t>(i)])
        ws_.kept.push_back(i);
      else
        ws_.weights[static_cast<size_t>(i)] = 0.0;
    out_.rejected_points = n() - static_cast<int>(ws_.kept.size());
  }

  double trim_distance() const {
    return std::max(cfg_.trim_sigmas * out_.noise_sigma_mm, cfg_.resolution_mm);
  }

  const Vec2& kept_point(int pos) const {
    return robust_ ? p_[ws_.kept[static_cast<size_t>(pos)]] : p_[pos];
  }
  int kept_index(int pos) const { return robust_ ? ws_.kept[static_cast<size_t>(pos)] : pos; }

  // Stage 2: Duda-Hart iterative end-point fit, depth first so spans come out in scan order.
  // The paper splits AC / CE at the farthest point C (shared); the robust method gives C to the
  // left span only, so that no point is fitted twice.
  void split() {
    ws_.spans.clear();
    ws_.stack.clear();
    const int m = robust_ ? static_cast<int>(ws_.kept.size()) : n();
    if (m == 0) return;
    ws_.stack.emplace_back(0, m - 1);
    const double t = out_.t_split_mm;
    while (!ws_.stack.empty()) {
      const auto [a, b] = ws_.stack.back();
      ws_.stack.pop_back();
      int best = -1;
      double best_d = t;
      const Vec2 &pa = kept_point(a), &pb = kept_point(b);
      for (int k = a + 1; k < b; ++k) {
        const double d = distance_to_chord(kept_point(k), pa, pb);
        if (d > best_d) {
          best_d = d;
          best = k;
        }
      }
      if (best < 0) {
        ws_.spans.emplace_back(a, b);
        continue;
      }
      const int right_start = robust_ ? best + 1 : best;
      ws_.stack.emplace_back(right_start, b);
      ws_.stack.emplace_back(a, best);
    }
  }

  // Least-squares fit of points [first, last]; the robust method then drops points beyond
  // trim_sigmas * sigma (at least R) and refits, twice. Returns false when the fit degenerates.
  bool fit(ScanLineSegment& s) {
    const auto first = static_cast<size_t>(s.first);
    const size_t count = static_cast<size_t>(s.last - s.first + 1);
    const auto pts = p_.subspan(first, count);
    if (!robust_) {
      const auto line = fit_line2(pts);
      if (!line) return false;
      s.line = *line;
      s.support = static_cast<int>(count);
    } else {
      for (size_t i = first; i < first + count; ++i) ws_.weights[i] = ws_.usable[i] ? 1.0 : 0.0;
      const std::span<const double> w(ws_.weights.data() + first, count);
      const double trim = trim_distance();
      std::optional<Line2> line = fit_line2(pts, w);
      for (int iter = 0; iter < 2 && line; ++iter) {
        bool changed = false;
        for (size_t i = first; i < first + count; ++i) {
          if (!ws_.usable[i]) continue;
          const double wi = std::abs(line->signed_distance(p_[i])) <= trim ? 1.0 : 0.0;
          changed |= wi != ws_.weights[i];
          ws_.weights[i] = wi;
        }
        if (!changed) break;
        line = fit_line2(pts, w);
      }
      if (!line) return false;
      s.line = *line;
      s.support = 0;
      for (size_t i = first; i < first + count; ++i) s.support += ws_.weights[i] > 0.0;
    }
    orient_toward_sensor(s.line, cfg_.depth);
    int a = s.first, b = s.last;
    if (robust_) {
      while (a < b && ws_.weights[static_cast<size_t>(a)] <= 0.0) ++a;
      while (b > a && ws_.weights[static_cast<size_t>(b)] <= 0.0) --b;
    }
    const auto project = [&](const Vec2& q) -> Vec2 {
      return q - s.line.signed_distance(q) * s.line.normal;
    };
    s.start = project(p_[a]);
    s.end = project(p_[b]);
    return true;
  }

  bool too_small(const ScanLineSegment& s) const {
    return s.support < cfg_.min_support || s.length_mm() < cfg_.min_length_mm;
  }

  // Stage 3: refit every split span by least squares. The robust method drops thinly supported
  // fragments (the split leaves them around corners and mixed pixels) and lets the neighbouring
  // segments grow over the freed points that fit them better than the other neighbour.
  void approximate() {
    for (const auto& [a, b] : ws_.spans) {
      ScanLineSegment s;
      s.first = kept_index(a);
      s.last = kept_index(b);
      if (s.last <= s.first || !fit(s) || (robust_ && too_small(s))) continue;
      out_.segments.push_back(s);
    }
    if (!robust_) return;
    auto& segs = out_.segments;
    const double trim = trim_distance();
    for (size_t i = 0; i < segs.size(); ++i) {
      ScanLineSegment& s = segs[i];
      const Line2* prev = i > 0 ? &segs[i - 1].line : nullptr;
      const Line2* next = i + 1 < segs.size() ? &segs[i + 1].line : nullptr;
      const int lo = i > 0 ? segs[i - 1].last + 1 : 0;
      const int hi = i + 1 < segs.size() ? segs[i + 1].first - 1 : n() - 1;
      const auto fits = [&](int k, const Line2* other) {
        const Vec2& q = p_[static_cast<size_t>(k)];
        const double d = std::abs(s.line.signed_distance(q));
        return ws_.usable[static_cast<size_t>(k)] && d <= trim &&
               (!other || d < std::abs(other->signed_distance(q)));
      };
      const int first = s.first, last = s.last;
      while (s.last < hi && fits(s.last + 1, next)) ++s.last;
      while (s.first > lo && fits(s.first - 1, prev)) --s.first;
      if ((s.first != first || s.last != last) && !fit(s)) {
        s.first = first;
        s.last = last;
        fit(s);
      }
    }
  }

  static double normal_angle(const ScanLineSegment& a, const ScanLineSegment& b) {
    return std::acos(std::min(1.0, std::abs(a.line.normal.dot(b.line.normal))));
  }

  // Robust merge also needs the two lines to coincide (each centroid within T_split of the other
  // line): parallel faces at different depths are not one surface.
  bool mergeable(const ScanLineSegment& a, const ScanLineSegment& b) const {
    if (!robust_) return true;
    const double t = out_.t_split_mm;
    return std::abs(a.line.signed_distance(b.line.point)) <= t &&
           std::abs(b.line.signed_distance(a.line.point)) <= t;
  }

  // Stage 4: repeatedly merge the most parallel neighbouring pair below AON, then refit.
  void merge() {
    const double aon = deg2rad(cfg_.merge_angle_deg);
    auto& segs = out_.segments;
    while (segs.size() >= 2) {
      int best = -1;
      double best_angle = aon;
      for (size_t i = 0; i + 1 < segs.size(); ++i) {
        const double ang = normal_angle(segs[i], segs[i + 1]);
        if (ang < best_angle && mergeable(segs[i], segs[i + 1])) {
          best_angle = ang;
          best = static_cast<int>(i);
        }
      }
      if (best < 0) break;
      ScanLineSegment merged;
      merged.first = segs[static_cast<size_t>(best)].first;
      merged.last = segs[static_cast<size_t>(best) + 1].last;
      if (!fit(merged)) break;
      segs[static_cast<size_t>(best)] = merged;
      segs.erase(segs.begin() + best + 1);
    }
    if (robust_) {
      int fitted = 0;
      for (const auto& s : segs) fitted += s.support;
      out_.rejected_points = n() - fitted;
    }
  }

  // Stage 5: eq. (3) evaluates both lines along the depth direction through the midpoint of the
  // two edge points; eq. (4) is the angle between the (sensor-facing) normals.
  void edges() {
    const auto& segs = out_.segments;
    for (size_t i = 0; i + 1 < segs.size(); ++i) {
      const ScanLineSegment &l = segs[i], &r = segs[i + 1];
      ScanLineEdge e;
      e.left = static_cast<int>(i);
      e.right = static_cast<int>(i + 1);
      e.position = 0.5 * (p_[static_cast<size_t>(l.last)] + p_[static_cast<size_t>(r.first)]);
      const Vec2 u = depth_direction(e.position, cfg_.depth);
      const auto along = [&](const Line2& line) {
        const double nu = line.normal.dot(u);
        const double dist = line.offset - line.normal.dot(e.position);
        return std::abs(nu) > 1e-3 ? dist / nu : -dist;
      };
      e.jump_mm = std::abs(along(l.line) - along(r.line));
      e.crease_deg = rad2deg(std::acos(std::clamp(l.line.normal.dot(r.line.normal), -1.0, 1.0)));
      out_.edges.push_back(e);
    }
  }

  std::span<const Vec2> p_;
  const ScanLineConfig& cfg_;
  ScanLineWorkspace& ws_;
  ScanLineResult& out_;
  bool robust_;
};

}  // namespace

void segment_scan_line(std::span<const Vec2> points, const ScanLineConfig& config,
                       ScanLineWorkspace& workspace, ScanLineResult& out) {
  Segmenter(points, config, workspace, out).run();
}

ScanLineResult segment_scan_line(std::span<const Vec2> points, const ScanLineConfig& config) {
  ScanLineWorkspace ws;
  ScanLineResult out;
  segment_scan_line(points, config, ws, out);
  return out;
}

}  // namespace depal::algo
