#include "depal/algorithms/box_refine.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <future>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include "depal/geometry/fit.hpp"
#include "depal/geometry/pose.hpp"

namespace depal::algo {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Yaws of the coarse search evaluated per RectangleFit::prune().
constexpr int kCoarsePerWindow = 10;

// Pixel classes relative to the fitted plane.
// kLevelOther: level with the face but not part of it (a neighbour at the same height).
enum : char { kInvalid, kFace, kLevel, kLevelOther, kAmbiguous, kDrop, kStop };

// Where a face pixel says the face reaches: its ray's crossing of the plane (exact for a point
// on the face, whatever its range error) and the point's normal projection (exact for a point on
// the box's own side face just below the edge, whose ray crosses the plane outside the face).
// Per side the one nearer the face centre is used. An edge point located inside a beam's
// footprint reaches to its position less its uncertainty (`spread`), a face pixel beside a
// higher surface to its footprint's inner end (`spread` = the footprint's half-extent).
struct InsideSample {
  Vec2 crossing, projection;
  Vec2 spread;     // uncertainty of the reach (face coordinates; 0 for a face pixel)
  int near_sides;  // bit per side within the boundary band of it
};

// Where the face ends before: the ray of the first pixel off the face crossed the plane outside
// it. For a mixed pixel (partly on the face, its range between the face and the surface beyond)
// and an edge point, only that the edge lies before the crossing plus `footprint`.
struct OutsideSample {
  Vec2 crossing;
  Vec2 footprint;  // half-extent of the uncertainty (mixed) or of the footprint, face coordinates
  int side;
  bool mixed;  // the bound moves outward by the footprint (else inward)
};

// Unit direction of axis k (0 = u, 1 = v) of the face turned by theta.
Vec2 axis_dir(int k, double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  return k == 0 ? Vec2(c, s) : Vec2(-s, c);
}

// Outward coordinate of x beyond side sd of a rectangle (half sizes `half`) centred at the
// origin of the face coordinates: > 0 outside.
double outward(const Vec2& x, int sd, const Vec2& half) {
  const double coord = sd < 2 ? x.x() : x.y();
  return ((sd & 1) ? coord : -coord) - half[sd / 2];
}

// Trimmed extreme of a bound group: its (m + 1)-th largest (lower bounds) or smallest (upper)
// value; +-inf when empty.
double trimmed_extreme(std::vector<double>& vals, size_t m, bool lower) {
  if (vals.empty()) return lower ? -kInf : kInf;
  auto nth = vals.begin() + static_cast<long>(std::min(m, vals.size() - 1));
  if (lower)
    std::nth_element(vals.begin(), nth, vals.end(), std::greater<>());
  else
    std::nth_element(vals.begin(), nth, vals.end());
  return *nth;
}

// The feasible interval of the rectangle's offset along each axis (turned by theta), and the
// rectangle's centre (face coordinates) for the middle of the intervals.
struct Interval {
  std::array<double, 2> lo{}, hi{};
  double weight = 0.0;  // product of the seen axes' widths (0: infeasible)
  Vec2 centre = Vec2::Zero();
};

// Where an outside sample bounds its side, along d (the side's axis turned by the yaw).
double outside_reach(const OutsideSample& s, const Vec2& d) {
  const double out_sign = (s.side & 1) ? 1.0 : -1.0;
  return s.crossing.dot(d) + (s.mixed ? 1.0 : -1.0) * out_sign * std::abs(s.footprint.dot(d));
}

// Where an edge point located the edge (face coordinates) and the side it lies on.
struct EdgePoint {
  Vec2 at;
  int side;
};

// The yaw (radians from the face axes, u toward v) of one least-squares line direction through
// the edge points of every side with at least min_points of them (each side its own offset),
// trimmed once at trim_sigmas robust sigmas, and its standard error from the residuals; nullopt
// without such a side or spread along them.
struct EdgeYaw {
  double yaw = 0.0, sigma = 0.0;
};
std::optional<EdgeYaw> edge_yaw(const std::vector<EdgePoint>& edges, int min_points,
                                double trim_sigmas) {
  // Side sd's edge near yaw t: offset = c + t * along (axis u: u = c - t v; axis v: v = c + t u).
  auto along = [](const EdgePoint& e) { return e.side < 2 ? -e.at.y() : e.at.x(); };
  auto offset = [](const EdgePoint& e) { return e.side < 2 ? e.at.x() : e.at.y(); };
  std::vector<char> keep(edges.size(), 1);
  std::optional<EdgeYaw> out;
  for (int pass = 0; pass < 2; ++pass) {
    std::array<double, 4> n{}, sa{}, so{};
    for (size_t i = 0; i < edges.size(); ++i)
      if (keep[i]) {
        const auto sd = static_cast<size_t>(edges[i].side);
        n[sd] += 1, sa[sd] += along(edges[i]), so[sd] += offset(edges[i]);
      }
    std::array<double, 4> side_aa{}, side_ao{};  // per side, about its centroid
    int used = 0;
    for (size_t i = 0; i < edges.size(); ++i) {
      const auto sd = static_cast<size_t>(edges[i].side);
      if (!keep[i] || n[sd] < min_points) continue;
      const double a = along(edges[i]) - sa[sd] / n[sd], o = offset(edges[i]) - so[sd] / n[sd];
      side_aa[sd] += a * a, side_ao[sd] += a * o, ++used;
    }
    const double saa = side_aa[0] + side_aa[1] + side_aa[2] + side_aa[3],
                 sao = side_ao[0] + side_ao[1] + side_ao[2] + side_ao[3];
    if (saa <= 0.0) return std::nullopt;
    const double t = sao / saa;
    std::vector<double> res(edges.size(), 0.0), abs_res;
    for (size_t i = 0; i < edges.size(); ++i) {
      const auto sd = static_cast<size_t>(edges[i].side);
      if (!keep[i] || n[sd] < min_points) continue;
      res[i] = offset(edges[i]) - so[sd] / n[sd] - t * (along(edges[i]) - sa[sd] / n[sd]);
      abs_res.push_back(std::abs(res[i]));
    }
    double ss = 0.0;
    for (const double r : abs_res) ss += r * r;
    const int sides = static_cast<int>(
        std::count_if(n.begin(), n.end(), [&](double c) { return c >= min_points; }));
    const double dof = std::max(1.0, static_cast<double>(used - sides - 1));
    const double rms = std::sqrt(ss / dof);
    out = EdgeYaw{t, rms / std::sqrt(saa)};
    if (pass == 1) {
      // The model's sides are parallel: two sides at least, each side's own direction within
      // 3 of its standard errors of the common one (an edge biased along a side, e.g. over two
      // surfaces beyond, turns its side's line).
      if (sides < 2) return std::nullopt;
      for (size_t sd = 0; sd < 4; ++sd)
        if (n[sd] >= min_points && (side_aa[sd] <= 0.0 || std::abs(side_ao[sd] / side_aa[sd] - t) >
                                                              3.0 * rms / std::sqrt(side_aa[sd])))
          return std::nullopt;
      break;
    }
    std::nth_element(abs_res.begin(), abs_res.begin() + static_cast<long>(abs_res.size() / 2),
                     abs_res.end());
    const double lim = trim_sigmas * 1.4826 * abs_res[abs_res.size() / 2];
    for (size_t i = 0; i < edges.size(); ++i)
      if (std::abs(res[i]) > lim) keep[i] = 0;
  }
  return out;
}

// The rectangle of the model's face size against the samples, at a yaw theta (radians, about
// the face normal from the verified yaw).
class RectangleFit {
 public:
  RectangleFit(const std::vector<InsideSample>& inside, const std::vector<OutsideSample>& outside,
               const Vec2& half, const std::array<bool, 2>& seen, const BoxRefineConfig& config)
      : inside_(inside), outside_(outside), half_(half), seen_(seen), config_(config) {
    // Groups per axis k (which samples bound it does not depend on the yaw): inside samples of
    // side +k (lower bounds of the offset), of side -k (upper), outside samples of side -k
    // (lower), of side +k (upper). Each member's bound moves by at most `lipschitz` x the yaw
    // change (|d(theta) - d(theta')| <= |theta - theta'|).
    for (size_t i = 0; i < inside.size(); ++i) {
      const InsideSample& s = inside[i];
      const double lip = std::max(s.crossing.norm() + s.spread.norm(), s.projection.norm());
      for (size_t k = 0; k < 2; ++k) {
        if (s.near_sides >> (2 * k + 1) & 1) groups_[k][0].members.push_back({i, lip});
        if (s.near_sides >> (2 * k) & 1) groups_[k][1].members.push_back({i, lip});
      }
    }
    for (size_t i = 0; i < outside.size(); ++i) {
      const OutsideSample& s = outside[i];
      groups_[static_cast<size_t>(s.side / 2)][static_cast<size_t>(2 + (s.side & 1))]
          .members.push_back({i, s.crossing.norm() + s.footprint.norm()});
    }
    for (auto& axis : groups_)
      for (Group& g : axis) {
        g.trimmed =
            static_cast<size_t>(config.trim_fraction * static_cast<double>(g.members.size()));
        for (const Member& m : g.members) g.lipschitz = std::max(g.lipschitz, m.lipschitz);
      }
  }

  Interval at(double theta) {
    Interval out;
    out.weight = 1.0;
    std::array<double, 2> mid{};
    for (size_t k = 0; k < 2; ++k) {
      if (!seen_[k]) continue;
      const Vec2 d = axis_dir(static_cast<int>(k), theta);
      std::array<double, 4> extreme{};
      for (size_t g = 0; g < 4; ++g) {
        const Group& gr = groups_[k][g];
        vals_.clear();
        if (pruned_)
          for (const size_t j : gr.candidates)
            vals_.push_back(bound(k, g, gr.members[j].sample, d));
        else
          for (const Member& m : gr.members) vals_.push_back(bound(k, g, m.sample, d));
        extreme[g] = trimmed_extreme(vals_, gr.trimmed, g % 2 == 0);
      }
      const double lo = std::max(extreme[0], extreme[2]) - config_.tolerance_mm;
      const double hi = std::min(extreme[1], extreme[3]) + config_.tolerance_mm;
      out.lo[k] = lo;
      out.hi[k] = hi;
      // An axis bounded on one side only does not fix the rectangle.
      out.weight *= std::isfinite(hi - lo) ? std::max(0.0, hi - lo) : 0.0;
      mid[k] = 0.5 * (lo + hi);
    }
    // An axis with no side seen keeps the centre's face coordinate (the rectangle turns about
    // the centre only).
    const double t = std::tan(theta);
    if (!seen_[0]) mid[0] = mid[1] * t;
    if (!seen_[1]) mid[1] = -mid[0] * t;
    out.centre = mid[0] * axis_dir(0, theta) + mid[1] * axis_dir(1, theta);
    return out;
  }

  // Until unprune(), at() evaluates only the members of each group that can be its trimmed
  // extreme at some yaw within `reach` of theta (the same result, from fewer samples): those
  // whose bound at theta, moved by their own and the group's largest Lipschitz bound times
  // reach, still reaches the group's trimmed extreme at theta.
  void prune(double theta, double reach) {
    pruned_ = false;
    if (!config_.prune_samples) return;
    for (size_t k = 0; k < 2; ++k) {
      if (!seen_[k]) continue;
      const Vec2 d = axis_dir(static_cast<int>(k), theta);
      for (size_t g = 0; g < 4; ++g) {
        Group& gr = groups_[k][g];
        gr.candidates.clear();
        vals_.clear();
        for (const Member& m : gr.members) vals_.push_back(bound(k, g, m.sample, d));
        std::vector<double> at_theta = vals_;
        const double ext = trimmed_extreme(vals_, gr.trimmed, g % 2 == 0);
        const double sign = g % 2 == 0 ? 1.0 : -1.0;  // more restrictive = larger x sign
        for (size_t j = 0; j < gr.members.size(); ++j)
          if (sign * at_theta[j] + gr.members[j].lipschitz * reach >=
              sign * ext - gr.lipschitz * reach - kPruneSlackMm)
            gr.candidates.push_back(j);
      }
    }
    pruned_ = true;
  }
  void unprune() { pruned_ = false; }

  // Samples violating the rectangle (centre, theta) by more than the tolerance.
  int violations(const Vec2& centre, double theta) const {
    int n = 0;
    const double tol = config_.tolerance_mm;
    auto local = [&](const Vec2& x) {
      const Vec2 q = x - centre;
      return Vec2(q.dot(axis_dir(0, theta)), q.dot(axis_dir(1, theta)));
    };
    for (const InsideSample& s : inside_) {
      const Vec2 a = local(s.crossing), b = local(s.projection);
      for (int sd = 0; sd < 4; ++sd) {
        const double fp = std::abs(s.spread.dot(axis_dir(sd / 2, theta)));
        if (std::min(outward(a, sd, half_) - fp, outward(b, sd, half_)) > tol) {
          ++n;
          break;
        }
      }
    }
    for (const OutsideSample& s : outside_) {
      const Vec2 d = axis_dir(s.side / 2, theta);
      const double o = ((s.side & 1) ? 1.0 : -1.0) * (outside_reach(s, d) - centre.dot(d));
      if (o - half_[s.side / 2] < -tol) ++n;
    }
    return n;
  }

 private:
  const std::vector<InsideSample>& inside_;
  const std::vector<OutsideSample>& outside_;
  Vec2 half_;
  std::array<bool, 2> seen_;
  const BoxRefineConfig& config_;
  struct Member {
    size_t sample;     // index into inside_ (groups 0, 1) or outside_ (2, 3)
    double lipschitz;  // mm per radian of yaw
  };
  struct Group {
    std::vector<Member> members;
    size_t trimmed = 0;              // most restrictive members left out (trim_fraction)
    double lipschitz = 0.0;          // the members' largest
    std::vector<size_t> candidates;  // prune(): members that can be the trimmed extreme
  };
  // Rounding of the bounds (mm ~1e3, relative 1e-16) is far below this.
  static constexpr double kPruneSlackMm = 1e-6;

  // Member `i`'s bound of group g of axis k on the rectangle's offset along d.
  double bound(size_t k, size_t g, size_t i, const Vec2& d) const {
    const double h = half_[static_cast<int>(k)];
    if (g < 2) {
      // The sample's reach nearer the centre for this side.
      const InsideSample& s = inside_[i];
      const double cc = s.crossing.dot(d), fp = std::abs(s.spread.dot(d));
      const double cp = s.projection.dot(d);
      return g == 0 ? std::min(cc - fp, cp) - h : std::max(cc + fp, cp) + h;
    }
    const double c = outside_reach(outside_[i], d);
    return g == 2 ? c + h : c - h;
  }

  std::array<std::array<Group, 4>, 2> groups_;
  bool pruned_ = false;
  std::vector<double> vals_;
};

// Trimmed plane fit: fit, drop points beyond the robust limit, refit.
std::optional<Plane> trimmed_plane(std::vector<Vec3>& pts, const BoxRefineConfig& config,
                                   int& trimmed) {
  std::optional<Plane> plane;
  std::vector<double> res;
  for (int pass = 0; pass < config.plane_passes; ++pass) {
    plane = fit_plane(pts);
    if (!plane || pass + 1 == config.plane_passes) break;
    res.clear();
    for (const Vec3& p : pts) res.push_back(std::abs(plane->signed_distance(p)));
    std::vector<double> sorted = res;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                     sorted.end());
    const double sigma = 1.4826 * sorted[sorted.size() / 2];
    const double lim = std::max(config.plane_trim_floor_mm, config.plane_trim_sigmas * sigma);
    size_t kept = 0;
    for (size_t i = 0; i < pts.size(); ++i)
      if (res[i] <= lim) pts[kept++] = pts[i];
    if (kept == pts.size()) break;
    trimmed += static_cast<int>(pts.size() - kept);
    pts.resize(kept);
    if (static_cast<int>(kept) < config.min_plane_points) return std::nullopt;
  }
  return plane;
}

double rms_to(const std::vector<Vec3>& pts, const Vec3& normal, const Vec3& point) {
  double ss = 0.0;
  for (const Vec3& p : pts) ss += std::pow(normal.dot(p - point), 2);
  return pts.empty() ? 0.0 : std::sqrt(ss / static_cast<double>(pts.size()));
}

// Where the ray o + s d crosses the plane (normal n through c); nullopt when parallel.
std::optional<Vec3> ray_crossing(const Vec3& o, const Vec3& d, const Vec3& n, const Vec3& c) {
  const double dn = n.dot(d);
  if (std::abs(dn) < 1e-9 * d.norm()) return std::nullopt;
  return o + (n.dot(c - o) / dn) * d;
}

// ... for the ray of pixel point p.
std::optional<Vec3> ray_crossing(const SensorRays& rays, const Vec3& p, const Vec3& n,
                                 const Vec3& c) {
  const Vec3 o = rays.origin_for(p);
  return ray_crossing(o, p - o, n, c);
}

// Where the two end rays of a swept beam's footprint (the ray (o, d) turned by +-half_div rad
// about the sweep direction) cross the plane (n, c).
std::array<std::optional<Vec3>, 2> footprint_crossings(const SensorRays& rays, const Vec3& o,
                                                       const Vec3& d, double half_div,
                                                       const Vec3& n, const Vec3& c) {
  return {ray_crossing(o, Eigen::AngleAxisd(half_div, rays.direction) * d, n, c),
          ray_crossing(o, Eigen::AngleAxisd(-half_div, rays.direction) * d, n, c)};
}

// The grasp face's plane and the side faces that oblique rays see, fitted as one rotation of
// the box (the model's faces are perpendicular): the box's rotation, a point of the grasp face
// plane, the side points used, and why not (empty: the fit holds).
struct SidePlanesFit {
  Mat3 R = Mat3::Identity();
  Vec3 face_point = Vec3::Zero();
  std::array<int, 4> side_points{};
  std::string why_not;
  // Standard errors of the grasp normal (rad, largest over the tilt directions): from the face's
  // points alone (0: too few of them) and, when the fit holds, from the face and the sides.
  double face_sigma = 0.0;
  double joint_sigma = 0.0;
};

// A point with its weight (1 / variance across its face, mm^-2).
struct FacePoint {
  Vec3 p;
  double w;
};

// Weighted normal equations of a small rotation omega (rad) of the plane (normal n) through the
// points' weighted centroid: residual n.q + omega.(n x q) per centred point q. Returns the
// centroid; adds to A, g (A omega = g at the optimum).
Vec3 add_plane(const std::vector<FacePoint>& pts, const Vec3& n, Mat3& A, Vec3& g) {
  double sw = 0.0;
  Vec3 c = Vec3::Zero();
  for (const FacePoint& f : pts) sw += f.w, c += f.w * f.p;
  c /= sw;
  for (const FacePoint& f : pts) {
    const Vec3 q = f.p - c;
    const Vec3 a = n.cross(q);
    A += f.w * a * a.transpose();
    g -= f.w * n.dot(q) * a;
  }
  return c;
}

// Mean squared residual, in the points' sigmas, of the plane (normal n turned by omega) through
// centroid c.
double mean_chi2(const std::vector<FacePoint>& pts, const Vec3& n, const Vec3& c,
                 const Vec3& omega) {
  double s = 0.0;
  for (const FacePoint& f : pts) {
    const Vec3 q = f.p - c;
    s += f.w * std::pow(n.dot(q) + omega.dot(n.cross(q)), 2);
  }
  return s / static_cast<double>(pts.size());
}

// The normal's standard error (rad, the largest over the tilt directions u, v of face f) of a
// small rotation whose normal equations are A omega = g (A: information, rad^-2), its variances
// scaled by chi2 (>= 1: noise above the model's). The turn about the normal (free for the face
// alone: A is singular there, with no coupling to the tilts) does not move the normal.
double tilt_sigma(const Mat3& A, const FaceFrame& f, double chi2) {
  const Mat3 C = (A + 1e-9 * A.trace() * Mat3::Identity()).inverse();
  Eigen::Matrix<double, 3, 2> P;
  P << f.u, f.v;
  const Eigen::Matrix2d B = P.transpose() * C * P;
  // Largest eigenvalue of the symmetric 2 x 2 block.
  const double m = 0.5 * (B(0, 0) + B(1, 1)), d = 0.5 * (B(0, 0) - B(1, 1));
  return std::sqrt(std::max(1.0, chi2) * (m + std::hypot(d, B(0, 1))));
}

SidePlanesFit fit_side_planes(const OrganizedCloud& cloud, const SensorRays& rays, int r0, int r1,
                              int c0, int c1, const OrientedBox& box, int face,
                              const BoxRefineConfig& config) {
  SidePlanesFit out;
  const FaceFrame f0 = face_frame(box, face);
  const std::array<int, 4> side_faces{2 * f0.a, 2 * f0.a + 1, 2 * f0.b, 2 * f0.b + 1};
  const double half_div = config.side_footprint_fraction * deg2rad(config.footprint_half_deg);
  const double min_incidence = std::sin(deg2rad(config.side_min_incidence_deg));
  auto variance = [&](const Vec3& d, const Vec3& normal) {
    return std::pow(config.range_sigma_mm * d.dot(normal), 2) +
           std::pow(config.flatness_sigma_mm, 2);
  };
  // Whether the ray (o, d) and its footprint's ends cross face f inside its edges less the margin.
  auto crosses_inside = [&](const Vec3& o, const Vec3& d, const FaceFrame& f) {
    auto inside = [&](const std::optional<Vec3>& x) {
      if (!x) return false;
      const Vec3 q = *x - f.centre;
      return std::abs(q.dot(f.u)) <= f.half.x() - config.side_margin_mm &&
             std::abs(q.dot(f.v)) <= f.half.y() - config.side_margin_mm;
    };
    if (!inside(ray_crossing(o, d, f.normal, f.centre))) return false;
    if (half_div <= 0.0 || rays.kind != SensorRays::Kind::kSwept) return true;
    const auto [a, b] = footprint_crossings(rays, o, d, half_div, f.normal, f.centre);
    return inside(a) && inside(b);
  };
  // A side seen at grazing incidence steps far in height from pixel to pixel along the scan
  // line (tens of mm): the pixels on both sides of a side point must be that far above or below
  // it, or have no return. A level surface next to the side's plane (a lower neighbour's top
  // 3 mm in front of it, within the first pass's tolerance) is not.
  auto steep = [&](int r, int col, const Vec3& p, const Vec3& up) {
    for (const int cc : {col - 1, col + 1}) {
      if (cc < 0 || cc >= cloud.width) continue;
      const Vec3& q = cloud.at(r, cc);
      if (OrganizedCloud::valid(q) && std::abs(up.dot(q - p)) < config.side_step_mm) return false;
    }
    return true;
  };
  Mat3 R = box.T_world_box.linear();
  Vec3 face_point = f0.centre;
  std::array<std::optional<Vec3>, 4> side_point{};  // fitted centroids (after the first pass)
  std::array<std::vector<FacePoint>, 4> side;
  std::vector<FacePoint> top;
  for (int pass = 0; pass < config.side_passes; ++pass) {
    // The box turned by R, its grasp face centre on the current plane, its sides through their
    // fitted centroids.
    OrientedBox b = box;
    b.T_world_box.linear() = R;
    const Vec3 n = f0.sign * R.col(f0.axis);
    b.T_world_box.translation() =
        f0.centre - n.dot(f0.centre - face_point) * n - n * box.half()[f0.axis];
    const FaceFrame ft = face_frame(b, face);
    std::array<FaceFrame, 4> fs;
    for (size_t k = 0; k < 4; ++k) {
      fs[k] = face_frame(b, side_faces[k]);
      if (side_point[k])
        fs[k].centre += fs[k].normal.dot(*side_point[k] - fs[k].centre) * fs[k].normal;
    }
    top.clear();
    for (auto& sp : side) sp.clear();
    for (int r = r0; r <= r1; ++r)
      for (int col = c0; col <= c1; ++col) {
        const Vec3& p = cloud.at(r, col);
        if (!OrganizedCloud::valid(p)) continue;
        const Vec3 o = rays.origin_for(p);
        const Vec3 d = (p - o).normalized();
        // A side first: a point on a side just below the face's edge projects onto the face.
        bool on_side = false;
        for (size_t k = 0; k < 4 && !on_side; ++k) {
          const FaceFrame& f = fs[k];
          if (d.dot(f.normal) > -min_incidence) continue;  // faces away, or grazing
          const double var = variance(d, f.normal);
          const double tol =
              pass == 0 ? config.side_tolerance_mm : config.side_trim_sigmas * std::sqrt(var);
          if (std::abs((p - f.centre).dot(f.normal)) > tol || !crosses_inside(o, d, f) ||
              !steep(r, col, p, ft.normal))
            continue;
          side[k].push_back({p, 1.0 / var});
          on_side = true;
        }
        const Vec3 qt = p - ft.centre;
        if (!on_side && std::abs(qt.dot(ft.normal)) <= config.face_tolerance_mm &&
            std::abs(qt.dot(ft.u)) <= ft.half.x() && std::abs(qt.dot(ft.v)) <= ft.half.y())
          top.push_back({p, 1.0 / variance(d, ft.normal)});
      }
    for (size_t k = 0; k < 4; ++k) out.side_points[k] = static_cast<int>(side[k].size());
    if (top.size() < 3) {
      out.why_not = "too few grasp face points";
      return out;
    }
    Mat3 A_top = Mat3::Zero();
    Vec3 g_top = Vec3::Zero();
    const Vec3 c_top = add_plane(top, ft.normal, A_top, g_top);
    // The face alone leaves the turn about its normal free (the sides fix it): a tiny ridge.
    const Vec3 tilt_top = (A_top + 1e-9 * A_top.trace() * Mat3::Identity()).ldlt().solve(g_top);
    out.face_sigma = tilt_sigma(A_top, ft, mean_chi2(top, ft.normal, c_top, tilt_top));
    Mat3 A = A_top;
    Vec3 g = g_top;
    std::array<bool, 4> used{};
    std::array<Vec3, 4> c_side{};
    for (size_t k = 0; k < 4; ++k) {
      if (static_cast<int>(side[k].size()) < config.min_side_points) continue;
      double lo = kInf, hi = -kInf;
      for (const FacePoint& f : side[k]) {
        const double h = ft.normal.dot(f.p);
        lo = std::min(lo, h), hi = std::max(hi, h);
      }
      if (hi - lo < config.min_side_span_mm) continue;
      used[k] = true;
      c_side[k] = add_plane(side[k], fs[k].normal, A, g);
    }
    if (std::none_of(used.begin(), used.end(), [](bool u) { return u; })) {
      out.why_not = "no side face seen";
      return out;
    }
    const double ridge = 1e-9 * A.trace();
    const Vec3 omega = (A + ridge * Mat3::Identity()).ldlt().solve(g);
    if (pass + 1 == config.side_passes) {
      double chi2 = mean_chi2(top, ft.normal, c_top, omega);
      for (size_t k = 0; k < 4; ++k) {
        if (!used[k]) continue;
        const double chi2_side = mean_chi2(side[k], fs[k].normal, c_side[k], omega);
        if (chi2_side > config.max_side_chi2) {
          out.why_not = "a side face's points do not lie on one plane with the face's";
          return out;
        }
        chi2 = std::max(chi2, chi2_side);
      }
      // The face's chi-square at the joint tilt over its own best tilt.
      const Vec3 omega_top = (A_top + ridge * Mat3::Identity()).ldlt().solve(g_top);
      const Vec3 dw = omega - omega_top;
      if (dw.dot(A_top * dw) > config.max_face_chi2_rise) {
        out.why_not = "the side faces disagree with the face's tilt";
        return out;
      }
      out.joint_sigma = tilt_sigma(A, ft, chi2);
    }
    if (omega.norm() > 0.0) R = Eigen::AngleAxisd(omega.norm(), omega.normalized()) * R;
    face_point = c_top;
    for (size_t k = 0; k < 4; ++k)
      if (used[k]) side_point[k] = c_side[k];
  }
  out.R = R;
  out.face_point = face_point;
  return out;
}

}  // namespace

void BoxRefineConfig::validate() const {
  auto fail = [](const char* what) {
    throw std::invalid_argument(std::string("BoxRefineConfig: ") + what);
  };
  if (!(face_margin_mm >= 0.0)) fail("face_margin_mm must be >= 0");
  if (!(face_tolerance_mm > 0.0)) fail("face_tolerance_mm must be > 0");
  if (min_plane_points < 3) fail("min_plane_points must be >= 3");
  if (!(plane_trim_sigmas > 0.0) || !(plane_trim_floor_mm >= 0.0) || plane_passes < 1)
    fail("plane trimming: sigmas > 0, floor >= 0, passes >= 1");
  if (!(boundary_band_mm > 0.0) || window_grow_px < 0) fail("boundary_band_mm > 0, grow >= 0");
  if (!(across_line_margin_mm >= 0.0)) fail("across_line_margin_mm must be >= 0");
  if (!(flood_free_mm >= 0.0) || !(flood_outward_step_mm >= 0.0))
    fail("flood_free_mm and flood_outward_step_mm must be >= 0");
  if (!(drop_mm > face_tolerance_mm)) fail("drop_mm must exceed face_tolerance_mm");
  if (max_walk_px < 1) fail("max_walk_px must be >= 1");
  if (!(mixed_mm > 0.0)) fail("mixed_mm must be > 0");
  if (!(edge_point_min_drop_mm > 0.0)) fail("edge_point_min_drop_mm must be > 0");
  if (!(edge_point_spread >= 0.0 && edge_point_spread <= 1.0)) fail("edge_point_spread in [0, 1]");
  if (!(edge_point_max_tilt_deg >= 0.0)) fail("edge_point_max_tilt_deg must be >= 0");
  if (!(edge_point_side_face_mm >= 0.0)) fail("edge_point_side_face_mm must be >= 0");
  if (!(footprint_half_deg >= 0.0 && footprint_half_deg < 5.0)) fail("footprint_half_deg");
  if (!(corner_margin_mm >= 0.0) || min_side_samples < 1) fail("corner margin / side samples");
  if (!(trim_fraction >= 0.0 && trim_fraction < 0.5)) fail("trim_fraction in [0, 0.5)");
  if (!(tolerance_mm >= 0.0)) fail("tolerance_mm must be >= 0");
  if (!(max_violation_fraction >= 0.0 && max_violation_fraction < 0.5))
    fail("max_violation_fraction in [0, 0.5)");
  if (!(max_yaw_deg > 0.0 && max_yaw_deg < 45.0)) fail("max_yaw_deg in (0, 45)");
  if (!(coarse_step_deg > 0.0 && fine_step_deg > 0.0 && fine_step_deg <= coarse_step_deg))
    fail("0 < fine_step_deg <= coarse_step_deg");
  if (!(max_shift_mm >= 0.0) || !(max_normal_deg >= 0.0)) fail("max_shift_mm, max_normal_deg");
  if (!(edge_yaw_max_sigma_deg >= 0.0) || edge_yaw_min_points < 3)
    fail("edge_yaw_max_sigma_deg must be >= 0, edge_yaw_min_points >= 3");
  if (!(max_normal_sigma_deg >= 0.0) || (max_normal_sigma_deg > 0.0 && !side_planes))
    fail("max_normal_sigma_deg must be >= 0 (and > 0 only with side_planes)");
  if (!(range_sigma_mm > 0.0) || !(flatness_sigma_mm > 0.0))
    fail("range_sigma_mm and flatness_sigma_mm must be > 0");
  if (!(side_tolerance_mm > 0.0) || !(side_trim_sigmas > 0.0) || side_passes < 1)
    fail("side planes: tolerance > 0, trim sigmas > 0, passes >= 1");
  if (!(side_margin_mm >= 0.0) || side_window_grow_px < 0 || min_side_points < 3 ||
      !(min_side_span_mm >= 0.0))
    fail("side planes: margin >= 0, window grow >= 0, points >= 3, span >= 0");
  if (!(side_step_mm >= 0.0)) fail("side_step_mm must be >= 0");
  if (!(side_footprint_fraction >= 0.0 && side_footprint_fraction <= 1.0))
    fail("side_footprint_fraction in [0, 1]");
  if (!(side_min_incidence_deg > 0.0 && side_min_incidence_deg < 90.0))
    fail("side_min_incidence_deg in (0, 90)");
  if (!(max_side_chi2 > 0.0) || !(max_face_chi2_rise > 0.0))
    fail("max_side_chi2 and max_face_chi2_rise must be > 0");
}

BoxRefinement refine_verified_box(const OrganizedCloud& cloud, const SensorRays& rays, int row_min,
                                  int row_max, int col_min, int col_max,
                                  const BoxRefineConfig& config, OrientedBox& box,
                                  const OrganizedCloud* unfiltered,
                                  const Mat3& R_detect_unfiltered) {
  config.validate();
  BoxRefinement out;
  const int w = cloud.width;
  const int r0 = std::max(0, row_min - config.window_grow_px);
  const int r1 = std::min(cloud.height - 1, row_max + config.window_grow_px);
  const int c0 = std::max(0, col_min - config.window_grow_px);
  const int c1 = std::min(w - 1, col_max + config.window_grow_px);
  if (row_max < row_min || col_max < col_min || r1 < r0 || c1 < c0) {
    out.reason = "no image window";
    return out;
  }
  const int face = grasp_face_of(box);
  const FaceFrame f0 = face_frame(box, face);

  // 1. The plane of the face, from the points inside the shrunk polygon.
  const Vec2 inner = (f0.half - Vec2::Constant(config.face_margin_mm)).cwiseMax(0.5 * f0.half);
  std::vector<Vec3> pts;
  for (int r = r0; r <= r1; ++r)
    for (int col = c0; col <= c1; ++col) {
      const Vec3& p = cloud.at(r, col);
      if (!OrganizedCloud::valid(p)) continue;
      const Vec3 d = p - f0.centre;
      if (std::abs(d.dot(f0.normal)) <= config.face_tolerance_mm &&
          std::abs(d.dot(f0.u)) <= inner.x() && std::abs(d.dot(f0.v)) <= inner.y())
        pts.push_back(p);
    }
  if (static_cast<int>(pts.size()) < config.min_plane_points) {
    out.reason = "too few plane points (" + std::to_string(pts.size()) + " < " +
                 std::to_string(config.min_plane_points) + ")";
    return out;
  }
  const auto plane = trimmed_plane(pts, config, out.plane_trimmed);
  if (!plane) {
    out.reason = "plane fit failed (too few points after trimming)";
    return out;
  }
  out.plane_points = static_cast<int>(pts.size());
  out.plane_rms_mm = plane->rms;
  out.plane_rms_before_mm = rms_to(pts, f0.normal, f0.centre);
  Vec3 n = plane->normal;
  if (n.dot(f0.normal) < 0.0) n = -n;
  Vec3 plane_point = plane->centroid;
  if (!config.apply_plane) n = f0.normal, plane_point = f0.centre;
  if (config.side_planes) {
    const int g = config.side_window_grow_px;
    const SidePlanesFit sp =
        fit_side_planes(cloud, rays, std::max(0, r0 - g), std::min(cloud.height - 1, r1 + g),
                        std::max(0, c0 - g), std::min(w - 1, c1 + g), box, face, config);
    out.side_points = sp.side_points;
    out.side_planes_reason = sp.why_not;
    out.normal_sigma_rad = sp.face_sigma;
    if (sp.why_not.empty()) {
      out.side_planes_applied = true;
      out.normal_sigma_rad = sp.joint_sigma;
      n = f0.sign * sp.R.col(f0.axis);
      plane_point = sp.face_point;
    }
    if (config.max_normal_sigma_deg > 0.0 &&
        out.normal_sigma_rad > deg2rad(config.max_normal_sigma_deg)) {
      out.normal_not_fixed = true;
      out.reason = "the grasp normal is not fixed (standard error above max_normal_sigma_deg)";
      return out;
    }
  }
  out.normal_change_rad = std::acos(std::clamp(n.dot(f0.normal), -1.0, 1.0));
  if ((config.apply_plane || out.side_planes_applied) &&
      out.normal_change_rad > deg2rad(config.max_normal_deg)) {
    out.reason = "plane normal turns more than max_normal_deg";
    return out;
  }
  // The verified face turned onto the fitted plane, its centre projected onto it.
  OrientedBox tilted = box;
  const Mat3 R1 = Quat::FromTwoVectors(f0.normal, n).toRotationMatrix() * box.T_world_box.linear();
  tilted.T_world_box.linear() = R1;
  const Vec3 centre1 = f0.centre - n.dot(f0.centre - plane_point) * n;
  tilted.T_world_box.translation() = centre1 - n * box.half()[f0.axis];
  const FaceFrame f1 = face_frame(tilted, face);
  auto uv = [&](const Vec3& x) {
    const Vec3 d = x - f1.centre;
    return Vec2(d.dot(f1.u), d.dot(f1.v));
  };

  // 2. Boundary samples. Pixel classes in the window relative to the fitted plane.
  const int ww = c1 - c0 + 1, wh = r1 - r0 + 1;
  std::vector<char> cls(static_cast<size_t>(ww * wh), kInvalid);
  const Vec2 grown = f1.half + Vec2::Constant(config.boundary_band_mm);
  std::vector<size_t> queue;
  for (int r = r0; r <= r1; ++r)
    for (int col = c0; col <= c1; ++col) {
      const Vec3& p = cloud.at(r, col);
      if (!OrganizedCloud::valid(p)) continue;
      const double hgt = (p - f1.centre).dot(n);
      const size_t i = static_cast<size_t>((r - r0) * ww + (col - c0));
      char& k = cls[i];
      if (std::abs(hgt) <= config.face_tolerance_mm) {
        const Vec2 q = uv(p);
        // Level with the face: the face when connected to its inner part (below); beyond the
        // band or not connected: a neighbour at the same height (no side).
        k = kLevelOther;
        if (std::abs(q.x()) <= grown.x() && std::abs(q.y()) <= grown.y()) {
          k = kLevel;
          if (std::abs(q.x()) <= inner.x() && std::abs(q.y()) <= inner.y()) {
            k = kFace;
            queue.push_back(i);
          }
        }
      } else if (hgt <= -config.drop_mm) {
        k = kDrop;
      } else if (hgt < 0.0) {
        k = kAmbiguous;
      } else {
        k = kStop;  // above the face: an occluder or a taller neighbour; the face may go on
      }
    }
  // The face: level pixels 4-connected to the inner polygon's (a neighbour's top across a gap
  // is level with the face and within the band, but not connected). Farther than flood_free_mm
  // beyond a verified side, a pixel joins only from a neighbour nearer that side (by
  // flood_outward_step_mm): a noisy pixel in a narrow gap, level with the face, would otherwise
  // let the flood run along the level neighbour's edge beyond the gap.
  auto beyond_sides = [&](int r, int col) {
    const Vec2 q = uv(cloud.at(r + r0, col + c0));
    std::array<double, 4> o{};
    for (int sd = 0; sd < 4; ++sd) o[static_cast<size_t>(sd)] = outward(q, sd, f1.half);
    return o;
  };
  while (!queue.empty()) {
    const size_t i = queue.back();
    queue.pop_back();
    const int r = static_cast<int>(i) / ww, col = static_cast<int>(i) % ww;
    const auto out_i = beyond_sides(r, col);
    for (const auto& dd : {std::array<int, 2>{0, -1}, {0, 1}, {-1, 0}, {1, 0}}) {
      const int rr = r + dd[0], cc = col + dd[1];
      if (rr < 0 || cc < 0 || rr >= wh || cc >= ww) continue;
      char& k = cls[static_cast<size_t>(rr * ww + cc)];
      if (k != kLevel) continue;
      const auto out_j = beyond_sides(rr, cc);
      bool lateral = false;
      for (size_t sd = 0; sd < 4; ++sd)
        lateral |= out_j[sd] > config.flood_free_mm &&
                   out_j[sd] < out_i[sd] + config.flood_outward_step_mm;
      if (lateral) continue;
      k = kFace;
      queue.push_back(static_cast<size_t>(rr * ww + cc));
    }
  }
  for (char& k : cls)
    if (k == kLevel) k = kLevelOther;
  // A neighbour level with the face across a gap that no scan line meets lies on the next line:
  // 4-connected to the face. Near the verified sides, a face pixel with a level non-face pixel
  // on the adjacent scan line may be that neighbour's: not the face (the side is then not seen
  // there). Repeated while pixels change (at most the band's lines).
  if (rays.kind == SensorRays::Kind::kSwept) {
    const Vec2 core = (f1.half - Vec2::Constant(config.across_line_margin_mm)).cwiseMax(0.0);
    for (bool changed = true; changed;) {
      changed = false;
      std::vector<size_t> demote;
      for (int r = 0; r < wh; ++r)
        for (int col = 0; col < ww; ++col) {
          const size_t i = static_cast<size_t>(r * ww + col);
          if (cls[i] != kFace) continue;
          const bool next_level = (r > 0 && cls[i - static_cast<size_t>(ww)] == kLevelOther) ||
                                  (r + 1 < wh && cls[i + static_cast<size_t>(ww)] == kLevelOther);
          if (!next_level) continue;
          const Vec2 q = uv(cloud.at(r + r0, col + c0));
          if (std::abs(q.x()) > core.x() || std::abs(q.y()) > core.y()) demote.push_back(i);
        }
      for (const size_t i : demote) cls[i] = kLevelOther;
      changed = !demote.empty();
    }
  }
  auto class_at = [&](int r, int col) {
    return cls[static_cast<size_t>((r - r0) * ww + (col - c0))];
  };
  // A pixel's ray crossing of the plane and (swept rays) the half-extent of its footprint there:
  // the footprint spreads within the scan plane, about the motion.
  const double half_div = deg2rad(config.footprint_half_deg);
  // The unfiltered point of a pixel (mixed pixels removed from `cloud` are there), detection
  // frame.
  auto unfiltered_at = [&](int rr, int cc) -> std::optional<Vec3> {
    if (!unfiltered || unfiltered->width != cloud.width || unfiltered->height != cloud.height)
      return std::nullopt;
    const Vec3& p = unfiltered->at(rr, cc);
    if (!OrganizedCloud::valid(p)) return std::nullopt;
    return R_detect_unfiltered * p;
  };
  auto crossing_and_footprint = [&](const Vec3& p, Vec2& fp) -> std::optional<Vec3> {
    fp = Vec2::Zero();
    const auto x = ray_crossing(rays, p, n, f1.centre);
    if (!x || half_div <= 0.0 || rays.kind != SensorRays::Kind::kSwept) return x;
    const Vec3 o = rays.origin_for(p);
    const Vec3 d = p - o;
    const auto [a, b] = footprint_crossings(rays, o, d, half_div, n, f1.centre);
    if (a && b) fp = 0.5 * (uv(*a) - uv(*b));
    return x;
  };
  std::vector<InsideSample> inside;
  std::vector<OutsideSample> outside;
  std::vector<EdgePoint> edges;
  // The side (0..3) a sample off the face bounds: the one it lies beyond most, within the band
  // and away from the corners; -1 = none.
  auto side_of = [&](const Vec2& x) {
    int best = 0;
    for (int sd = 1; sd < 4; ++sd)
      if (outward(x, sd, f1.half) > outward(x, best, f1.half)) best = sd;
    const double along = best < 2 ? x.y() : x.x();
    const double along_half = best < 2 ? f1.half.y() : f1.half.x();
    const double o = outward(x, best, f1.half);
    return o >= -config.boundary_band_mm && o <= config.boundary_band_mm &&
                   std::abs(along) <= along_half - config.corner_margin_mm
               ? best
               : -1;
  };
  auto add_outside = [&](const Vec2& x, const Vec2& fp, bool mixed) {
    const int sd = side_of(x);
    if (sd < 0) return;
    outside.push_back({x, fp, sd, mixed});
    ++out.outside_samples[static_cast<size_t>(sd)];
  };
  auto add_inside = [&](InsideSample s) {
    for (int sd = 0; sd < 4; ++sd)
      if (outward(s.projection, sd, f1.half) >= -config.boundary_band_mm) {
        s.near_sides |= 1 << sd;
        ++out.inside_samples[static_cast<size_t>(sd)];
      }
    if (s.near_sides) inside.push_back(s);
  };
  // A mixed pixel m (range between the face and the surface `lower` beyond it): the fraction
  // of its footprint on the face follows from its range, and so does where the edge crosses the
  // footprint: an edge point (an inside and an outside sample at one place). Without a deep
  // enough surface beyond, only that the edge lies within its footprint.
  // The footprint fraction assumes the surface beyond parallel to the face (a level face over
  // a level floor or box top).
  const bool level = n.z() >= std::cos(deg2rad(config.edge_point_max_tilt_deg));
  // `settled`: the surface beyond continues level over the next pixel too; else the part of the
  // footprint off the face may have met something between (a few mm of pallet top past a
  // tray's side over the ground 1 m below: edge points 3-5 mm beyond the side).
  auto add_mixed = [&](const Vec3& m, const std::optional<Vec3>& lower, bool settled) {
    Vec2 fp;
    const auto x = crossing_and_footprint(m, fp);
    if (!x) return;
    const Vec2 xm = uv(*x);
    const int sd = side_of(xm);
    const double depth = lower ? -(*lower - f1.centre).dot(n) : 0.0;
    const Vec3 o = rays.origin_for(m);
    const Vec3 d = (m - o).normalized();
    const Vec2 side_normal =
        sd < 2 ? Vec2(sd == 1 ? 1.0 : -1.0, 0.0) : Vec2(0.0, sd == 3 ? 1.0 : -1.0);
    // A ray running toward the face past this side sees the box's own side face below the edge:
    // the part of the footprint off the face within (ray's travel toward the face per depth) x
    // (depth of the surface beyond) of the edge lands on that side face, not on the surface
    // beyond, and the range then overstates the fraction on the face.
    const double inward = -Vec2(d.dot(f1.u), d.dot(f1.v)).dot(side_normal) / std::abs(n.dot(d));
    const bool side_face_seen = inward * depth > config.edge_point_side_face_mm;
    if (sd < 0 || fp.isZero() || depth < config.edge_point_min_drop_mm || !level ||
        side_face_seen || !settled) {
      add_outside(xm, fp, true);
      return;
    }
    const double dn = n.dot(d);
    const double s_face = n.dot(f1.centre - o) / dn;
    const double s_off = n.dot(f1.centre - depth * n - o) / dn;
    const double f = std::clamp((s_off - (m - o).norm()) / (s_off - s_face), 0.0, 1.0);
    const Vec2 fp_out = fp.dot(side_normal) >= 0.0 ? fp : Vec2(-fp);
    const Vec2 e = xm + (2.0 * f - 1.0) * fp_out;
    const Vec2 spread = config.edge_point_spread * fp_out;
    add_outside(e, spread, true);
    add_inside({e, e, spread, 0});
    if (const int se = side_of(e); se >= 0) edges.push_back({e, se});
    ++out.edge_points;
  };
  // A swept scanner's beams spread within the scan plane only. A pixel on the next scan line
  // can be partly on the face only when its footprint crosses the side it is beyond; along a
  // side nearly across the sweep it does not, and a surface between the face and the one beyond
  // (e.g. the layer below a box's end) is not a mixed pixel.
  auto can_be_mixed = [&](const Vec3& p, bool across_lines) {
    if (!across_lines || rays.kind != SensorRays::Kind::kSwept) return true;
    Vec2 fp;
    const auto x = crossing_and_footprint(p, fp);
    if (!x) return false;
    const int sd = side_of(uv(*x));
    if (sd < 0) return false;
    return std::abs(sd < 2 ? fp.x() : fp.y()) >= config.tolerance_mm;
  };
  // A pixel's point, the unfiltered one where the filter removed it (a mixed pixel: a pixel
  // below the face next to it is mixed too, not wholly off the face); nullopt outside the image
  // or without a return.
  auto point_at = [&](int rr, int cc) -> std::optional<Vec3> {
    if (rr < 0 || cc < 0 || rr >= cloud.height || cc >= w) return std::nullopt;
    const Vec3& p = cloud.at(rr, cc);
    if (OrganizedCloud::valid(p)) return p;
    return unfiltered_at(rr, cc);
  };
  std::vector<char> used(cls.size(), 0);  // pixels already taken as samples off the face
  auto in_window = [&](int rr, int cc) { return rr >= r0 && cc >= c0 && rr <= r1 && cc <= c1; };
  const int dirs[4][2] = {{0, -1}, {0, 1}, {-1, 0}, {1, 0}};
  for (int r = r0; r <= r1; ++r)
    for (int col = c0; col <= c1; ++col) {
      if (class_at(r, col) != kFace) continue;
      bool boundary = false;
      // The next pixel along the scan line lies above the face (an occluder, a taller
      // neighbour): this pixel's footprint may straddle the edge, part on that surface, part on
      // the face and part below the edge (a tilted box's own side face), and such a mean range
      // can come out level with the face while its ray passes beyond the edge (eval3d jumbled
      // seed 5053: three such pixels 2 mm beyond a side turned the yaw 1.2 deg).
      bool beside_higher = false;
      for (const auto& dd : dirs) {
        std::optional<Vec3> removed;  // an unfiltered point passed on the way (maybe mixed)
        for (int k = 1; k <= config.max_walk_px; ++k) {
          const int rr = r + k * dd[0], cc = col + k * dd[1];
          if (!in_window(rr, cc)) {
            boundary = true;
            break;
          }
          const char q = class_at(rr, cc);
          if (q == kFace) break;
          boundary = true;
          beside_higher |= q == kStop && k == 1 && dd[0] == 0;
          if (q == kStop || q == kLevelOther) break;
          if (q == kInvalid) {
            if (!removed) removed = unfiltered_at(rr, cc);
            continue;
          }
          // The first valid pixel below the face, and the one beyond it.
          const size_t qi = static_cast<size_t>((rr - r0) * ww + (cc - c0));
          if (used[qi]) break;
          used[qi] = 1;
          const Vec3& qp = cloud.at(rr, cc);
          const auto beyond = point_at(rr + dd[0], cc + dd[1]);
          const auto beyond2 = point_at(rr + 2 * dd[0], cc + 2 * dd[1]);
          auto level_pair = [&](const std::optional<Vec3>& a, const std::optional<Vec3>& b) {
            return a && b && std::abs((*a - *b).dot(n)) <= config.mixed_mm;
          };
          auto add_wholly_off = [&](const Vec3& x) {
            // Its ray crossed the plane outside the face (the footprint's inner end too, but the
            // central crossing is the bound that holds for any beam profile).
            Vec2 fp;
            if (const auto c = crossing_and_footprint(x, fp))
              add_outside(uv(*c), Vec2::Zero(), false);
          };
          if (!can_be_mixed(qp, dd[0] != 0)) {
            add_wholly_off(qp);
            if (removed && (*removed - f1.centre).dot(n) <= -config.drop_mm)
              add_wholly_off(*removed);
          } else if (q == kAmbiguous || (beyond && (qp - *beyond).dot(n) > config.mixed_mm)) {
            add_mixed(qp, beyond, level_pair(beyond, beyond2));
          } else {
            add_wholly_off(qp);
            if (removed) add_mixed(*removed, qp, level_pair(qp, beyond));
          }
          break;
        }
      }
      if (!boundary) continue;
      const Vec3& p = cloud.at(r, col);
      Vec2 fp;
      const auto x = crossing_and_footprint(p, fp);
      const Vec2 proj = uv(p);
      // Beside a higher surface only part of the footprint is known to be on the face: the face
      // reaches the footprint's inner end.
      add_inside({x ? uv(*x) : proj, proj, beside_higher ? fp : Vec2::Zero(), 0});
    }
  for (int sd = 0; sd < 4; ++sd)
    if (out.outside_samples[static_cast<size_t>(sd)] >= config.min_side_samples)
      out.sides_seen |= 1 << sd;
  const std::array<bool, 2> seen{(out.sides_seen & 3) != 0, (out.sides_seen & 12) != 0};
  // Outside samples of unseen sides are too few to trust: left out.
  std::erase_if(outside, [&](const OutsideSample& s) { return !(out.sides_seen >> s.side & 1); });

  // 3. The rectangle: yaw and offsets from the feasible region of the samples.
  double theta = 0.0;
  Vec2 centre = Vec2::Zero();
  std::string kept_in_plane;
  if (!seen[0] && !seen[1]) {
    kept_in_plane = "no side seen";
  } else {
    RectangleFit fit(inside, outside, f1.half, seen, config);
    const double max_t = deg2rad(config.max_yaw_deg), coarse = deg2rad(config.coarse_step_deg);
    const int nc = static_cast<int>(std::floor(max_t / coarse));
    int first = nc + 1, last = -nc - 1;
    // Windows of kCoarsePerWindow coarse yaws, each evaluated from the samples that can decide
    // it (RectangleFit::prune: the same result).
    for (int i = -nc; i <= nc; ++i) {
      if ((i + nc) % kCoarsePerWindow == 0)
        fit.prune((i + 0.5 * (kCoarsePerWindow - 1)) * coarse,
                  (0.5 * (kCoarsePerWindow - 1) + 1) * coarse);
      if (fit.at(i * coarse).weight > 0.0) first = std::min(first, i), last = std::max(last, i);
    }
    fit.unprune();
    if (first > last) {
      kept_in_plane = "no rectangle of the model's size fits the boundary samples";
    } else if (first == -nc || last == nc) {
      // The samples do not bound the yaw within the search range: the verified yaw stays.
      const Interval at0 = fit.at(0.0);
      if (at0.weight > 0.0)
        centre = at0.centre;
      else
        kept_in_plane = "yaw not measured and the verified yaw does not fit the samples";
    } else {
      out.yaw_measured = true;
      const double fine = deg2rad(config.fine_step_deg);
      const double t0 = (first - 1) * coarse, t1 = (last + 1) * coarse;
      double sw = 0.0, st = 0.0;
      Vec2 sc = Vec2::Zero();
      double tmin = kInf, tmax = -kInf;
      // The fine yaws in windows of one coarse step (as above).
      double window_end = -kInf;
      for (double t = t0; t <= t1 + 1e-12; t += fine) {
        if (t > window_end) {
          fit.prune(t + 0.5 * coarse, 0.5 * coarse + fine);
          window_end = t + coarse;
        }
        const Interval it = fit.at(t);
        if (it.weight <= 0.0) continue;
        sw += it.weight;
        st += it.weight * t;
        sc += it.weight * it.centre;
        tmin = std::min(tmin, t);
        tmax = std::max(tmax, t);
      }
      fit.unprune();
      theta = st / sw;
      centre = sc / sw;
      out.yaw_min_rad = tmin;
      out.yaw_max_rad = tmax;
      // Edge points locate the sides to a fraction of a footprint: where they fix the yaw
      // better than the feasible region is wide, their line's direction is the yaw (if
      // feasible), the offsets the middle of their intervals there.
      if (config.edge_yaw_max_sigma_deg > 0.0)
        if (const auto ey = edge_yaw(edges, config.edge_yaw_min_points, 2.5);
            ey && ey->sigma <= deg2rad(config.edge_yaw_max_sigma_deg))
          if (const Interval it = fit.at(ey->yaw); it.weight > 0.0) {
            theta = ey->yaw;
            centre = it.centre;
            out.edge_yaw = true;
          }
    }
    out.violations_before = fit.violations(Vec2::Zero(), 0.0);
    out.violations_after = fit.violations(centre, theta);
    // The feasible region is that of the trimmed bounds: the refined rectangle may violate
    // stray samples the trimming left out, up to max_violation_fraction of all samples.
    const auto allowed = static_cast<int>(config.max_violation_fraction *
                                          static_cast<double>(inside.size() + outside.size()));
    if (kept_in_plane.empty() && out.violations_after > std::max(out.violations_before, allowed)) {
      kept_in_plane = "the refined rectangle violates more samples than the verified one";
      theta = 0.0;
      centre = Vec2::Zero();
    }
  }

  if (centre.norm() > config.max_shift_mm) {
    out.position_kept = true;
    centre = Vec2::Zero();
  }
  // 4. The refined pose: the tilted face turned by theta about its normal, moved in its plane.
  OrientedBox refined = tilted;
  const Vec3 axis = f1.u.cross(f1.v).normalized();
  refined.T_world_box.linear() = Eigen::AngleAxisd(theta, axis).toRotationMatrix() * R1;
  const Vec3 centre2 = f1.centre + centre.x() * f1.u + centre.y() * f1.v;
  refined.T_world_box.translation() = centre2 - n * box.half()[f0.axis];
  const Vec3 move = centre2 - f0.centre;
  out.shift_uv_mm = Vec2(move.dot(f0.u), move.dot(f0.v));
  out.height_change_mm = move.dot(f0.normal);
  out.shift_mm = move.norm();
  out.yaw_change_rad = theta;
  if (grasp_face_of(refined) != face) {
    out.reason = "another face would become the grasp face";
    return out;
  }
  out.applied = true;
  out.in_plane = kept_in_plane.empty();
  if (!out.in_plane) out.reason = "plane only: " + kept_in_plane;
  box = refined;
  return out;
}

std::vector<BoxRefinement> refine_detected_boxes(const OrganizedCloud& cloud,
                                                 const SensorRays& rays,
                                                 const BoxRefineConfig& config,
                                                 std::vector<DetectedBox>& boxes,
                                                 const OrganizedCloud* unfiltered,
                                                 const Mat3& R_detect_unfiltered) {
  std::vector<BoxRefinement> out(boxes.size());
  // Each box is refined from the read-only cloud alone, so the boxes are independent: two threads
  // take the next unrefined box in turn, with the same results as one after the other.
  std::atomic<size_t> next{0};
  const auto refine_some = [&] {
    for (size_t i = next++; i < boxes.size(); i = next++) {
      DetectedBox& d = boxes[i];
      out[i] = refine_verified_box(cloud, rays, d.row_min, d.row_max, d.col_min, d.col_max, config,
                                   d.box, unfiltered, R_detect_unfiltered);
      if (!out[i].applied) continue;
      const FaceFrame ff = face_frame(d.box, d.grasp_face);
      d.grasp_position = ff.centre;
      d.grasp_normal = ff.normal;
    }
  };
  if (boxes.size() < 2) {
    refine_some();
    return out;
  }
  auto helper = std::async(std::launch::async, refine_some);
  refine_some();
  helper.get();
  return out;
}

}  // namespace depal::algo
