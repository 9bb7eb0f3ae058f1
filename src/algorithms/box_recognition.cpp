#include "depal/algorithms/box_recognition.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <limits>
#include <numeric>

#include "depal/algorithms/evidence_prefetch.hpp"
#include "depal/algorithms/split_rows.hpp"
#include "depal/geometry/pose.hpp"

namespace depal::algo {

namespace {

struct Compatible {
  int vertex;
  int corner;
};

// Unit edge directions leaving `corner` toward its three neighbours, model frame.
Vec3 edge_dir(int corner, int axis) {
  return Vec3::Unit(axis) * ((corner >> axis) & 1 ? -1.0 : 1.0);
}

bool edges_match(const Vec3& d1, const Vec3& d2, int corner, double cos_min) {
  int axis1 = -1, axis2 = -1;
  for (int k = 0; k < 3; ++k) {
    if (edge_dir(corner, k).dot(d1) >= cos_min) axis1 = k;
    if (edge_dir(corner, k).dot(d2) >= cos_min) axis2 = k;
  }
  return axis1 >= 0 && axis2 >= 0 && axis1 != axis2;
}

double median(std::vector<double>& x) {
  std::nth_element(x.begin(), x.begin() + static_cast<long>(x.size() / 2), x.end());
  return x[x.size() / 2];
}

// The gap that two boxes `part` long across axis k (0 = u) of the grasp face need between them
// to make its two sides across k. The side points on each side lie on one box's top, at or inside
// its edge: the first box reaches at most `part` in from the -k side's points, the second at most
// `part` in from the +k side's, and the band between them is no top (a gap). Each side is taken
// at the quartile of its points farthest inside (range noise moves a point a few mm along an
// oblique ray; a box turned a little in the face). nullopt when a side has fewer than
// min_points points or the sides leave no gap.
struct RequiredSeam {
  double offset_mm;  ///< middle of the gap, across axis k from the face centre
  double joint_mm;   ///< its width at least
};
std::optional<RequiredSeam> required_seam(const BoxEvidence& ev, int k, double part,
                                          size_t min_points) {
  std::array<double, 2> inner{};
  std::vector<double> vals;
  for (size_t end = 0; end < 2; ++end) {
    const auto& pts = ev.side_points[2 * static_cast<size_t>(k) + end];
    if (pts.size() < min_points) return std::nullopt;
    vals.clear();
    for (const Vec2& p : pts) vals.push_back(p[k]);
    const size_t q = end == 0 ? vals.size() * 3 / 4 : vals.size() / 4;
    std::nth_element(vals.begin(), vals.begin() + static_cast<long>(q), vals.end());
    inner[end] = vals[q];
  }
  const double joint = inner[1] - inner[0] - 2.0 * part;
  if (!(joint > 0.0)) return std::nullopt;
  return RequiredSeam{0.5 * (inner[0] + inner[1]), joint};
}

// Where each side of the grasp face lies (face coordinate across it, mm from the face centre),
// from the median of its side points in face axes turned by theta; side points lie bias_mm inside
// the true side on average. nullopt for sides with too few points.
std::array<std::optional<double>, 4> side_positions(const BoxEvidence& ev, double theta,
                                                    double bias_mm) {
  const double c = std::cos(-theta), s = std::sin(-theta);
  std::array<std::optional<double>, 4> side_at;
  std::vector<double> vals;
  for (int sd = 0; sd < 4; ++sd) {
    const auto& pts = ev.side_points[static_cast<size_t>(sd)];
    if (pts.size() < 5) continue;
    vals.clear();
    for (const Vec2& p : pts)
      vals.push_back(sd < 2 ? c * p.x() - s * p.y() : s * p.x() + c * p.y());
    side_at[static_cast<size_t>(sd)] = median(vals) + ((sd & 1) ? 1.0 : -1.0) * bias_mm;
  }
  return side_at;
}

// The in-plane rotation of the grasp face (radians, turning u toward v) from all four sides at
// once: the side points satisfy u + theta v = c_0, c_1 (sides along v) and v - theta u = c_2, c_3
// (sides along u) for one small theta and four offsets; least squares, twice trimmed of points
// off their side (notches, corners of neighbours). 0 when no side has enough points.
double in_plane_rotation(const BoxEvidence& ev) {
  std::array<std::vector<char>, 4> keep;
  double theta = 0.0;
  for (int pass = 0; pass < 3; ++pass) {
    Eigen::Matrix<double, 5, 5> A = Eigen::Matrix<double, 5, 5>::Zero();
    Eigen::Matrix<double, 5, 1> rhs = Eigen::Matrix<double, 5, 1>::Zero();
    int used = 0;
    for (int sd = 0; sd < 4; ++sd) {
      const auto& pts = ev.side_points[static_cast<size_t>(sd)];
      auto& k = keep[static_cast<size_t>(sd)];
      if (pass == 0) k.assign(pts.size(), pts.size() >= 8 ? 1 : 0);
      for (size_t i = 0; i < pts.size(); ++i) {
        if (!k[i]) continue;
        // Row: [lever, -1 at 1 + sd] x = -along.
        const double lever = sd < 2 ? pts[i].y() : -pts[i].x();
        const double along = sd < 2 ? pts[i].x() : pts[i].y();
        Eigen::Matrix<double, 5, 1> row = Eigen::Matrix<double, 5, 1>::Zero();
        row[0] = lever;
        row[1 + sd] = -1.0;
        A += row * row.transpose();
        rhs += row * -along;
        ++used;
      }
    }
    if (used < 8) return theta;
    for (int j = 1; j < 5; ++j)
      if (A(j, j) == 0.0) A(j, j) = 1.0;  // a side without points: its offset stays 0
    const Eigen::Matrix<double, 5, 1> x = A.ldlt().solve(rhs);
    if (!x.allFinite()) return theta;
    theta = x[0];
    if (pass == 2) break;
    // Trim points farther than 2.5 rms (at least 3 mm) from their side.
    double ss = 0.0;
    std::array<std::vector<double>, 4> res;
    for (int sd = 0; sd < 4; ++sd) {
      const auto& pts = ev.side_points[static_cast<size_t>(sd)];
      for (size_t i = 0; i < pts.size(); ++i) {
        const double r = sd < 2 ? pts[i].x() + theta * pts[i].y() - x[1 + sd]
                                : pts[i].y() - theta * pts[i].x() - x[1 + sd];
        res[static_cast<size_t>(sd)].push_back(r);
        if (keep[static_cast<size_t>(sd)][i]) ss += r * r;
      }
    }
    const double lim = std::max(3.0, 2.5 * std::sqrt(ss / used));
    for (int sd = 0; sd < 4; ++sd)
      for (size_t i = 0; i < res[static_cast<size_t>(sd)].size(); ++i)
        if (keep[static_cast<size_t>(sd)][i] && std::abs(res[static_cast<size_t>(sd)][i]) > lim)
          keep[static_cast<size_t>(sd)][i] = 0;
  }
  return theta;
}

// True when some sample point of a (shrunk) lies inside b (shrunk), or vice versa.
bool overlaps(const OrientedBox& a, const OrientedBox& b, double margin) {
  auto probe = [margin](const OrientedBox& x, const OrientedBox& y) {
    OrientedBox xs = x;
    xs.size_mm = (x.size_mm - Vec3::Constant(2.0 * margin)).cwiseMax(1.0);
    const Vec3 h = xs.half();
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j)
        for (int k = -1; k <= 1; ++k)
          if (y.contains(xs.T_world_box * Vec3(i * h.x(), j * h.y(), k * h.z()), margin))
            return true;
    return false;
  };
  return probe(a, b) || probe(b, a);
}

// Whether every corner of `a` lies within tol_mm of some corner of `b` (and so back): the same
// box, whichever of its symmetric orientations each pose names.
bool same_box(const OrientedBox& a, const OrientedBox& b, double tol_mm) {
  const auto ca = a.corners_world(), cb = b.corners_world();
  auto near_all = [tol_mm](const auto& x, const auto& y) {
    for (const Vec3& p : x) {
      bool near = false;
      for (const Vec3& q : y) near = near || (p - q).norm() <= tol_mm;
      if (!near) return false;
    }
    return true;
  };
  return near_all(ca, cb) && near_all(cb, ca);
}

class Recogniser {
 public:
  // `pending`: the face regions are still being found (`regions` is then ignored).
  Recogniser(const OrganizedCloud& cloud, std::span<const SceneVertex> vertices,
             std::span<const FaceRegion> regions, const ModelDatabase& db, const SensorRays& rays,
             const RecognitionConfig& config, RecognitionResult& out,
             const std::shared_future<FaceRegionResult>* pending = nullptr)
      : cloud_(cloud),
        vertices_(vertices),
        regions_(regions),
        pending_(pending),
        db_(db),
        rays_(rays),
        config_(config),
        out_(out) {}

  void run() {
    order_.resize(vertices_.size());
    std::iota(order_.begin(), order_.end(), 0);
    std::stable_sort(order_.begin(), order_.end(),
                     [&](int a, int b) { return vertex(a).position.z() > vertex(b).position.z(); });
    used_.assign(vertices_.size(), 0);
    loose_ = config_.evidence;
    loose_.side_outward_mm += config_.hypothesis_slack_mm;
    loose_.side_band_mm += config_.hypothesis_slack_mm;
    loose_.riser_beyond_mm += config_.hypothesis_slack_mm;
    lengths_ =
        ray_lengths(cloud_, rays_,
                    split_worthwhile(config_.parallel, static_cast<long>(cloud_.points_mm.size())));
    for (int refined = 0; refined < 2; ++refined) {
      EvidenceLimits& l = limits_[static_cast<size_t>(refined)];
      l.max_contradiction_fraction = config_.max_contradiction_fraction;
      l.min_coverage = config_.min_coverage;
      l.max_plane_rms_mm = config_.max_plane_rms_mm;
      l.min_plane_cos = std::cos(
          deg2rad(refined ? config_.max_plane_angle_deg : config_.max_hypothesis_angle_deg));
    }
    line_step_ = line_step();
    std::vector<EvidencePrefetch::Request> predicted = predicted_vertex_tests();
    if (!pending_) append_region_tests(predicted);
    EvidencePrefetch prefetch(cloud_, rays_, loose_, lengths_, std::move(predicted),
                              static_cast<int>(vertices_.size()), config_.parallel, limits(false),
                              pending_ != nullptr);
    prefetch_ = &prefetch;
    // Pending regions: their tests are predicted as soon as they are found (checked before
    // every vertex hypothesis), and waited for before the first region hypothesis.
    const bool completed = each_vertex_hypothesis(true, [&](int vi, const SceneVertex& v, int l) {
      if (pending_ && pending_->wait_for(std::chrono::seconds(0)) == std::future_status::ready)
        take_regions();
      return try_hypothesis(vi, v, l);
    });
    if (pending_) {
      const auto t_wait = std::chrono::steady_clock::now();
      pending_->wait();
      out_.regions_wait_us =
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t_wait)
              .count();
      take_regions();
    }
    if (completed) run_regions();
    out_.tests_measured_ahead = prefetch.measured_ahead();
    prefetch_ = nullptr;
  }

 private:
  const SceneVertex& vertex(int i) const { return vertices_[static_cast<size_t>(i)]; }

  // Calls f(vi, v, l) for every scene vertex (highest first), LFS and, for steep faces, both
  // orders of the vertex's edges, until f returns true (verified) for the vertex. With
  // skip_used, vertices used by verified boxes are passed over. False when the test budget ran
  // out.
  template <class F>
  bool each_vertex_hypothesis(bool skip_used, F&& f) {
    auto used = [&](int vi) { return skip_used && used_[static_cast<size_t>(vi)]; };
    for (int vi : order_) {
      if (used(vi)) continue;
      adjacent(vi);
      for (size_t l = 0; l < db_.lfs.size() && !used(vi); ++l) {
        SceneVertex v = vertex(vi);
        // A steep face leaves the order of the edges (which side the box is on) open.
        const bool steep = std::abs(v.dir1.cross(v.dir2).normalized().z()) < 0.5;
        for (int order_variant = 0; order_variant < (steep ? 2 : 1); ++order_variant) {
          if (order_variant == 1) {
            std::swap(v.dir1, v.dir2);
            std::swap(v.length1_mm, v.length2_mm);
          }
          if (f(vi, v, static_cast<int>(l))) break;
          if (out_.budget_exhausted) return false;
        }
      }
    }
    return true;
  }

  // The first image tests that run() will ask for if no hypothesis is verified (a verified box
  // only drops later ones): every vertex hypothesis that passes the paper's gate, then every
  // face region's hypotheses (append_region_tests).
  std::vector<EvidencePrefetch::Request> predicted_vertex_tests() {
    std::vector<EvidencePrefetch::Request> out;
    each_vertex_hypothesis(false, [&](int vi, const SceneVertex& v, int l) {
      if (const auto f = form(v, l); f && !gated()) out.push_back({f->box, v.pixel, vi});
      return false;
    });
    return out;
  }
  void append_region_tests(std::vector<EvidencePrefetch::Request>& out) const {
    for (const FaceRegion& region : regions_)
      for (const RegionHypothesis& h : hypotheses_from_region(region, db_, config_.regions))
        out.push_back({h.box, region.seed_pixel, -1});
  }
  // The pending face regions once found: recognised from now on, their tests predicted.
  void take_regions() {
    regions_ = pending_->get().regions;
    pending_ = nullptr;
    std::vector<EvidencePrefetch::Request> predicted;
    append_region_tests(predicted);
    prefetch_->append_last(std::move(predicted));
  }

  void adjacent(int vi) {
    adjacent_.clear();
    for (size_t j = 0; j < vertices_.size(); ++j) {
      if (static_cast<int>(j) == vi) continue;
      if ((vertices_[j].position - vertex(vi).position).norm() < db_.largest_diagonal_mm)
        adjacent_.push_back(static_cast<int>(j));
    }
  }

  void reject(Rejection r) { ++out_.rejections[static_cast<size_t>(r)]; }

  struct Formed {
    int model;
    BoxKind kind;
    OrientedBox box;
  };

  // The hypothesis of vertex v (adjacent_ holds its adjacent vertices) and LFS l, and its
  // compatible vertices (compatible_).
  std::optional<Formed> form(const SceneVertex& v, int l) {
    const LocalFeatureSet& lfs = db_.lfs[static_cast<size_t>(l)];
    const auto hyp = make_hypothesis(v, db_, l);
    if (!hyp) return std::nullopt;
    const Mat3 R = hyp->T_scene_model.linear();
    const Vec3 t = hyp->T_scene_model.translation();
    const ModelEntry& model = db_.models[static_cast<size_t>(lfs.model)];
    // Paper: back-transform the adjacent vertices, look their directions up on the feature
    // sphere; added: position and edge directions must match the model vertex too.
    compatible_.clear();
    const double sphere_cos = std::cos(deg2rad(config_.sphere_angle_deg));
    const double edge_cos = std::cos(deg2rad(config_.vertex_edge_angle_deg));
    for (int a : adjacent_) {
      const SceneVertex& va = vertex(a);
      const Vec3 vm = R.transpose() * (va.position - t);
      if (vm.norm() < 1e-6) continue;
      const int corner = db_.sphere_match(lfs.model, vm.normalized(), sphere_cos);
      if (corner < 0 || corner == lfs.corner) continue;
      if ((vm - model.corners[static_cast<size_t>(corner)]).norm() > config_.vertex_distance_mm)
        continue;
      if (!edges_match(R.transpose() * va.dir1, R.transpose() * va.dir2, corner, edge_cos))
        continue;
      if (std::any_of(compatible_.begin(), compatible_.end(),
                      [&](const Compatible& c) { return c.corner == corner; }))
        continue;
      compatible_.push_back({a, corner});
    }
    BoxKind kind = BoxKind::kSurface;
    for (size_t i = 0; i < compatible_.size(); ++i)
      for (size_t j = i + 1; j < compatible_.size(); ++j) {
        const int ci = compatible_[i].corner, cj = compatible_[j].corner;
        if (!share_edge(lfs.corner, ci) && !share_edge(lfs.corner, cj) && !share_edge(ci, cj))
          kind = BoxKind::kBox;
      }
    OrientedBox box;
    box.T_world_box = hyp->T_scene_model;
    box.size_mm = model.model.size_mm;
    return Formed{lfs.model, kind, box};
  }

  // The paper's gate refuses a hypothesis without compatible vertices (after form()).
  bool gated() const { return compatible_.empty() && config_.paper_vertex_gate; }

  bool try_hypothesis(int vi, const SceneVertex& v, int l) {
    const auto f = form(v, l);
    if (!f) return false;
    ++out_.hypotheses;
    if (gated()) {
      reject(Rejection::kNoCompatibleVertex);
      return false;
    }
    return verify(vi, l, f->model, f->kind, f->box, v.pixel);
  }

  // Hypotheses from the planar face regions that no verified box explains yet (their centre
  // lies on no verified box's grasp face).
  void run_regions() {
    compatible_.clear();
    for (const FaceRegion& region : regions_) {
      const bool explained =
          std::any_of(out_.boxes.begin(), out_.boxes.end(), [&](const DetectedBox& d) {
            const FaceFrame ff = face_frame(d.box, d.grasp_face);
            const Vec3 q = region.centre - ff.centre;
            return std::abs(q.dot(ff.normal)) <= config_.region_explained_mm &&
                   std::abs(q.dot(ff.u)) <= ff.half.x() && std::abs(q.dot(ff.v)) <= ff.half.y();
          });
      if (explained) continue;
      bool verified = false;
      for (const RegionHypothesis& h : hypotheses_from_region(region, db_, config_.regions)) {
        ++out_.region_hypotheses;
        verified = verify(-1, -1, h.model, BoxKind::kSurface, h.box, region.seed_pixel);
        if (verified) break;
        if (out_.budget_exhausted) return;
      }
      if (!verified && try_split_pairs(region) && out_.budget_exhausted) return;
    }
  }

  // The row-to-row step of a sweep along its motion (median over vertically adjacent valid
  // pixels of every 8th column), mm; 0 for other rays.
  double line_step() const {
    if (rays_.kind != SensorRays::Kind::kSwept) return 0.0;
    std::vector<double> steps;
    for (int r = 0; r + 1 < cloud_.height; ++r)
      for (int c = 0; c < cloud_.width; c += 8) {
        const Vec3& p = cloud_.at(r, c);
        const Vec3& q = cloud_.at(r + 1, c);
        if (!OrganizedCloud::valid(p) || !OrganizedCloud::valid(q)) continue;
        const double d = std::abs((q - p).dot(rays_.direction));
        if (d > 1e-6 && (q - p).norm() < 60.0) steps.push_back(d);
      }
    return steps.empty() ? 0.0 : median(steps);
  }

  // The grasp-face side (0..3 as BoxEvidence::side_support) whose outward direction is nearest
  // `dir` (in the face plane).
  static int side_toward(const OrientedBox& box, const Vec3& dir) {
    const FaceFrame ff = face_frame(box, grasp_face_of(box));
    const double du = ff.u.dot(dir), dv = ff.v.dot(dir);
    return std::abs(du) >= std::abs(dv) ? (du > 0.0 ? 1 : 0) : (dv > 0.0 ? 3 : 2);
  }

  // Split pairs of a face region (RecognitionConfig::split_pairs): both faces verified with the
  // side toward the other unbacked, at one height, and no other sequence of model faces fitting
  // the distance of their outer sides; then both are accepted. True when some pair was tried.
  bool try_split_pairs(const FaceRegion& region) {
    if (!config_.split_pairs || line_step_ <= 0.0) return false;
    const auto pairs = split_pair_hypotheses(region, db_, config_.regions, rays_.direction,
                                             line_step_, config_.split_axis_deg);
    for (const SplitPairHypothesis& h : pairs) {
      std::array<std::optional<Examined>, 2> e;
      // An end that is a box verified before (from a vertex) is that box: it is not taken twice.
      std::array<bool, 2> known{};
      // An end refused only by its side tests: its face was seen, level and planar.
      bool other_face_seen = false;
      for (int i = 0; i < 2; ++i) {
        const OrientedBox& b = h.box[static_cast<size_t>(i)];
        const Vec3 inward = i == 0 ? h.along : Vec3(-h.along);
        const FaceFrame ff = face_frame(b, grasp_face_of(b));
        const Vec2 seed =
            pixel_nearest_ray(cloud_, rays_, ff.centre, region.seed_pixel, kSplitSeedWindowPx)
                .value_or(region.seed_pixel);
        ++out_.region_hypotheses;
        const size_t record = out_.trace.size();
        e[static_cast<size_t>(i)] = examine(-1, -1, h.model, b, seed, side_toward(b, inward),
                                            &known[static_cast<size_t>(i)]);
        if (!e[static_cast<size_t>(i)])
          e[static_cast<size_t>(i)] =
              verified_end(h, b, inward, region.seed_pixel, known[static_cast<size_t>(i)]);
        if (!e[static_cast<size_t>(i)]) {
          other_face_seen =
              record < out_.trace.size() && out_.trace[record].rejection == Rejection::kSideSupport;
          // The first end's face was seen (refused by its side tests only: the row's hypothesis
          // may place it off the box): the second end may still be decided alone.
          if (i == 0 && other_face_seen) continue;
          break;
        }
      }
      const double width =
          region
              .size_mm[std::abs(region.u.dot(h.along)) >= std::abs(region.v.dot(h.along)) ? 1 : 0];
      if (!e[0] || !e[1]) {
        // One end alone is not fixed by the row (its other end is the evidence), only by what
        // it stands on (lone_end_decided), and only where the other end's face was seen beyond
        // its open side (refused by its side tests): a face seen only in parts there (under an
        // occluder) would let the grasp refinement take those parts for this face.
        bool taken = false;
        for (int i = 0; i < 2; ++i) {
          auto& x = e[static_cast<size_t>(i)];
          if (!x) continue;
          if (!other_face_seen || known[static_cast<size_t>(i)] || x->hidden ||
              !lone_end_decided(h, *x, width)) {
            refuse(out_.trace[x->record], Rejection::kAmbiguousSplit);
            continue;
          }
          // Its outer side lies 0 to one line step beyond its last face row: placed mid-way.
          const Vec3 outward = i == 0 ? Vec3(-h.along) : h.along;
          x->box.T_world_box.translation() += (0.5 * line_step_ - config_.side_bias_mm) * outward;
          if (narrow_end(x->box, x->ev, outward, 0.5 * line_step_)) {
            refuse(out_.trace[x->record], Rejection::kSplitEndNotFixed);
            continue;
          }
          take(-1, -1, h.model, BoxKind::kSurface, *x);
          taken = true;
        }
        if (taken || out_.budget_exhausted) return true;
        continue;
      }
      const FaceFrame f0 = face_frame(e[0]->box, e[0]->ev.grasp_face);
      const FaceFrame f1 = face_frame(e[1]->box, e[1]->ev.grasp_face);
      // Outer sides: the faces' centres -+ half their length along the region axis; each was
      // placed side_bias_mm beyond its last face row. The pair's gap hidden between two rows
      // says how far beyond them both lie (split_outer_offset): the faces move apart by that.
      const double row_span =
          (f1.centre - f0.centre).dot(h.along) + h.length_mm - 2.0 * config_.side_bias_mm;
      const auto beyond = split_outer_offset(row_span, h.length_mm, h.faces, line_step_);
      const double total = row_span + 2.0 * beyond.value_or(0.0);
      const bool level =
          std::abs((f1.centre - f0.centre).dot(f0.normal)) <= config_.split_max_height_mm;
      if (beyond) {
        const double shift = *beyond - config_.side_bias_mm;
        e[0]->box.T_world_box.translation() -= shift * h.along;
        e[1]->box.T_world_box.translation() += shift * h.along;
      }
      // A hidden side leaves the row's extent open: the outer sides would not be measured.
      if (!beyond || !level || e[0]->hidden || e[1]->hidden ||
          overlaps(e[0]->box, e[1]->box, config_.overlap_margin_mm) ||
          !split_decided(
              h, e[0]->box, e[0]->ev, e[1]->box, e[1]->ev,
              split_explanations(total, width, h.length_mm, h.faces, db_, config_.regions,
                                 line_step_, config_.split_tolerance_mm))) {
        for (const auto& x : e) refuse(out_.trace[x->record], Rejection::kAmbiguousSplit);
        continue;
      }
      // Each end is placed from its own outer side: one beside a narrow gap is refused alone.
      for (int i = 0; i < 2; ++i) {
        const Examined& x = *e[static_cast<size_t>(i)];
        if (known[static_cast<size_t>(i)])
          refuse(out_.trace[x.record], Rejection::kOverlap);
        else if (narrow_end(x.box, x.ev, i == 0 ? Vec3(-h.along) : h.along, *beyond))
          refuse(out_.trace[x.record], Rejection::kSplitEndNotFixed);
        else
          take(-1, -1, h.model, BoxKind::kSurface, x);
      }
      return true;
    }
    return !pairs.empty();
  }

  // Whether a face level with a split row's end face lies beyond its outer side within two scan
  // lines (RecognitionConfig::split_narrow_fraction): the gap there holds one line at most, so
  // the side lies next to that line rather than anywhere within the line step. The side was
  // placed `beyond` outside its last face row: the gap's line lies a step further, a level face
  // past it from half a step beyond that line on. Level pixels nearer are the end's own face (its
  // last row, a degree of yaw or a row the refinement left out put it a few mm past the side).
  bool narrow_end(const OrientedBox& box, const BoxEvidence& ev, const Vec3& outward,
                  double beyond) const {
    const FaceFrame ff = face_frame(box, ev.grasp_face);
    const auto profiles =
        side_profiles(cloud_, ff, ev, 0.0, 2.5 * line_step_ - beyond, config_.support_window_px);
    const double past_gap_line = 1.5 * line_step_ - beyond;
    int band = 0, level = 0;
    for (const Vec2& q : profiles[static_cast<size_t>(side_toward(box, outward))]) {
      if (q.x() <= 0.0) continue;
      ++band;
      if (q.x() >= past_gap_line && std::abs(q.y()) <= config_.support_tolerance_mm) ++level;
    }
    return level >= config_.split_narrow_min_pixels &&
           level >= config_.split_narrow_fraction * band;
  }

  // The image tests, the refinement and the final tests of one hypothesis (vi, l = -1: from a
  // face region); a verified box is added to the result.
  bool verify(int vi, int l, int model, BoxKind kind, OrientedBox box, const Vec2& seed_pixel) {
    const auto e = examine(vi, l, model, box, seed_pixel);
    if (!e) return false;
    take(vi, l, model, kind, *e);
    return true;
  }

  struct Examined {
    OrientedBox box;  // refined
    BoxEvidence ev;   // of the refined pose
    bool tiled = false;
    int hidden = 0;     // bits: sides hidden by an occluder (check)
    size_t record = 0;  // index into out_.trace
  };

  void take(int vi, int l, int model, BoxKind kind, const Examined& e) {
    accept(vi, l, model, kind, e.box, e.ev);
    out_.boxes.back().may_be_touching_boxes = e.tiled;
    out_.boxes.back().hidden_sides = e.hidden;
    out_.boxes.back().trace_record = static_cast<int>(e.record);
  }

  // A split pair's end whose hypothesis was refused (placed with the row's gaps at half a line
  // step, it may lie off the box) can be a box verified before, of the row's model with its face
  // of the row's length along the row, overlapping that end: the end is examined at the verified
  // pose, its side toward the row open, and stands for that box (`known`: not reported twice).
  std::optional<Examined> verified_end(const SplitPairHypothesis& h, const OrientedBox& end,
                                       const Vec3& inward, const Vec2& region_seed, bool& known) {
    for (const DetectedBox& d : out_.boxes) {
      if (d.model != h.model || !overlaps(d.box, end, config_.overlap_margin_mm)) continue;
      const FaceFrame ff = face_frame(d.box, grasp_face_of(d.box));
      const bool along_u = std::abs(ff.u.dot(h.along)) >= std::abs(ff.v.dot(h.along));
      if (std::abs(2.0 * (along_u ? ff.half.x() : ff.half.y()) - h.length_mm) > 1.0) continue;
      const Vec2 seed = pixel_nearest_ray(cloud_, rays_, ff.centre, region_seed, kSplitSeedWindowPx)
                            .value_or(region_seed);
      ++out_.region_hypotheses;
      auto x = examine(-1, -1, h.model, d.box, seed, side_toward(d.box, inward), &known);
      if (x && !known) {  // moved off the verified box by the refinement: not that box
        refuse(out_.trace[x->record], Rejection::kOverlap);
        return std::nullopt;
      }
      return x;
    }
    return std::nullopt;
  }

  // verify() up to the acceptance: nullopt when refused. open_side (0..3 as
  // BoxEvidence::side_support, -1: none) needs no backing and gives the refinement no points
  // (a split pair's side toward the other face). With `known`, a box that is a verified box of
  // the same model (same_box) is not refused for overlapping it: *known tells so.
  std::optional<Examined> examine(int vi, int l, int model, OrientedBox box, const Vec2& seed_pixel,
                                  int open_side = -1, bool* known = nullptr) {
    if (out_.evidence_tests >= config_.max_evidence_tests) {
      out_.budget_exhausted = true;
      return std::nullopt;
    }
    ++out_.evidence_tests;
    const size_t record = out_.trace.size();
    HypothesisRecord& rec = out_.trace.emplace_back();
    rec.vertex = vi;
    rec.lfs = l;
    rec.model = model;
    rec.hypothesis = box;
    // The unrefined pose is only as good as one vertex: its sides are searched more widely
    // (loose_); measured ahead on the second thread when predicted.
    auto refused = [&](Rejection why) -> std::optional<Examined> {
      refuse(out_.trace[record], why);
      return std::nullopt;
    };
    // A split pair's open side: unbacked by design, so it neither decides nor moves the pose.
    auto open = [open_side](BoxEvidence& ev) {
      if (open_side < 0) return;
      ev.side_support[static_cast<size_t>(open_side)] = 1.0;
      ev.side_points[static_cast<size_t>(open_side)].clear();
    };
    BoxEvidence ev = prefetch_->measure(box, seed_pixel, ws_);
    note(rec, box, ev);
    open(ev);
    // A face region has no vertex behind it: its sides must be backed more fully.
    const double min_side = vi >= 0 ? config_.min_side_support : config_.region_min_side_support;
    int hidden = 0;  // bit s: side s is hidden by an occluder
    if (const auto why = check(ev, box, false, min_side, hidden)) return refused(*why);
    const OrientedBox first = box;
    for (int it = 0; it < config_.refine_iterations; ++it) {
      box = refine_box_pose(box, ev, config_.side_bias_mm);
      // Across a hidden side, the box is placed from the opposite side's edge.
      for (int sd = 0; sd < 4; ++sd)
        if (hidden & (1 << sd)) box = placed_from_side(box, ev, sd ^ 1);
      ev = measure_box(cloud_, box, seed_pixel, rays_, config_.evidence, ws_, lengths_,
                       limits(true));
      auto& r = out_.trace[record];
      r.stage = it + 1;
      note(r, box, ev);
      open(ev);
      if (const auto why = check(ev, box, true, min_side, hidden)) return refused(*why);
    }
    if ((box.centre() - first.centre()).norm() > config_.max_refine_shift_mm ||
        rotation_angle_between(box.T_world_box.linear(), first.T_world_box.linear()) >
            deg2rad(config_.max_refine_rotation_deg))
      return refused(Rejection::kRefinement);
    const bool tiled = ambiguous_tiling(box, ev);
    if (tiled && config_.refuse_ambiguous_tiling) return refused(Rejection::kAmbiguousTiling);
    // With a hidden side, the extent across it is what the data leave open, not measured.
    if (hidden ? hidden_extent_ambiguous(box, ev, hidden) : ambiguous_size(box, ev, open_side))
      return refused(hidden ? Rejection::kHiddenExtent : Rejection::kAmbiguousSize);
    if (ambiguous_depth(box, ev)) return refused(Rejection::kAmbiguousDepth);
    for (const DetectedBox& d : out_.boxes) {
      if (!overlaps(d.box, box, config_.overlap_margin_mm)) continue;
      if (!known || d.model != model || !same_box(d.box, box, config_.split_tolerance_mm))
        return refused(Rejection::kOverlap);
      *known = true;
    }
    return Examined{box, ev, tiled, hidden, record};
  }

  static void note(HypothesisRecord& rec, const OrientedBox& box, const BoxEvidence& ev) {
    rec.box = box;
    rec.coverage = ev.coverage;
    rec.contradiction_fraction = ev.contradiction_fraction();
    rec.plane_rms_mm = ev.face_plane ? ev.face_plane->rms : 0.0;
    rec.side_support = ev.side_support;
  }

  // Whether the split pair is the only explanation of its region: it fits, each end is seen
  // standing on a surface one own box height below some side of its face (a surface beside one
  // end only may be a neighbour's top: what the row stands on is under both), and every other
  // sequence of model faces has an end face of another length whose box height the surroundings
  // refute there (none of them shows a surface at the other box's height; heights nearer than 2
  // support tolerances are compared within half their difference, support_resolution_mm).
  bool split_decided(const SplitPairHypothesis& h, const OrientedBox& b0, const BoxEvidence& e0,
                     const OrientedBox& b1, const BoxEvidence& e1,
                     const SplitExplanations& ex) const {
    if (!ex.row_fits || !ex.searched) return false;
    const std::array<const OrientedBox*, 2> boxes{&b0, &b1};
    const std::array<const BoxEvidence*, 2> evs{&e0, &e1};
    std::array<std::array<std::vector<Vec2>, 4>, 2> profiles;
    std::array<double, 2> own{};
    for (size_t i = 0; i < 2; ++i) {
      const FaceFrame ff = face_frame(*boxes[i], evs[i]->grasp_face);
      own[i] = boxes[i]->size_mm[ff.axis];
      profiles[i] = side_profiles(cloud_, ff, *evs[i], 0.0, config_.support_band_outer_mm,
                                  config_.support_window_px, nullptr, config_.support_level_mm);
      if (!surface_below(profiles[i], own[i], config_.min_support_pixels,
                         config_.min_support_fraction))
        return false;
    }
    for (const SplitAlternative& alt : ex.others) {
      bool refuted = false;
      for (size_t i = 0; i < 2 && !refuted; ++i)
        refuted = std::abs(alt.length_mm[i] - h.length_mm) > config_.split_tolerance_mm &&
                  height_refuted(profiles[i], own[i], alt.height_mm[i]);
      // One face spanning the row is one box under both ends: a surface at its height beside
      // either end may be what it stands on (a tilted box's top, its support seen beside one end).
      if (refuted && alt.faces == 1)
        for (size_t i = 0; i < 2; ++i)
          refuted = refuted && height_refuted(profiles[i], own[i], alt.height_mm[i]);
      if (!refuted) return false;
    }
    return true;
  }

  // Whether the surroundings of a face (its side profiles) refute a box of other_height under it
  // where the box's own height is own: no surface at the other height; heights nearer than two
  // support tolerances are told apart by surfaces within half their difference
  // (support_resolution_mm at least), the own one seen within it too.
  bool height_refuted(const std::array<std::vector<Vec2>, 4>& profiles, double own,
                      double other_height) const {
    const double tol = std::min(config_.support_tolerance_mm, 0.5 * std::abs(other_height - own));
    if (tol < config_.support_resolution_mm) return false;
    return (tol >= config_.support_tolerance_mm ||
            surface_below(profiles, own, config_.min_support_pixels, config_.min_support_fraction,
                          tol)) &&
           !surface_below(profiles, other_height, config_.alternative_support_pixels,
                          config_.alternative_support_fraction, tol);
  }

  // Whether a split row's end verified while its other end was not is fixed by what it stands on
  // alone: its own box height below two of its sides (a surface beside one side only may be a
  // neighbour's top, the face part of a taller box), and every other model face of its width
  // (row_face_kinds: a longer or shorter face of another height, or of its height but another
  // length, across its open side) refuted by the heights below it (height_refuted). A face of
  // another length at the end's own height is never refuted: such ends are not decided.
  bool lone_end_decided(const SplitPairHypothesis& h, const Examined& x, double width) const {
    const FaceFrame ff = face_frame(x.box, x.ev.grasp_face);
    const double own = x.box.size_mm[ff.axis];
    const auto profiles =
        side_profiles(cloud_, ff, x.ev, 0.0, config_.support_band_outer_mm,
                      config_.support_window_px, nullptr, config_.support_level_mm);
    if (sides_below(profiles, own, config_.min_support_pixels, config_.min_support_fraction) < 2)
      return false;
    for (const Vec2& kind : row_face_kinds(width, db_, config_.regions)) {
      const bool itself =
          std::abs(kind.x() - h.length_mm) <= config_.split_tolerance_mm && kind.y() == own;
      if (!itself && !height_refuted(profiles, own, kind.y())) return false;
    }
    return true;
  }

  // True when some side's profile (side_profiles) shows a surface `height` below the face: at
  // least min_pixels of its pixels support_band_inner_mm or more outside, and min_fraction of
  // those there lower than lower_pixel_depth_mm, within `tolerance` of that depth (0:
  // support_tolerance_mm).
  bool surface_below(const std::array<std::vector<Vec2>, 4>& profiles, double height,
                     int min_pixels, double min_fraction, double tolerance = 0.0) const {
    return sides_below(profiles, height, min_pixels, min_fraction, tolerance) > 0;
  }
  // How many sides show it (surface_below). With `ranges` (support_ranges, one per profile
  // pixel), a pixel is at `height` when height lies within tolerance of its range.
  int sides_below(const std::array<std::vector<Vec2>, 4>& profiles, double height, int min_pixels,
                  double min_fraction, double tolerance = 0.0,
                  const std::array<std::vector<Vec2>, 4>* ranges = nullptr) const {
    if (tolerance <= 0.0) tolerance = config_.support_tolerance_mm;
    int sides = 0;
    for (size_t sd = 0; sd < 4; ++sd) {
      const auto& side = profiles[sd];
      int lower = 0, at = 0;
      for (size_t i = 0; i < side.size(); ++i) {
        const double d = side[i].y();
        if (side[i].x() < config_.support_band_inner_mm || d < config_.lower_pixel_depth_mm)
          continue;
        ++lower;
        const Vec2 range = ranges ? (*ranges)[sd][i] : Vec2(d, d);
        if (height >= range.x() - tolerance && height <= range.y() + tolerance) ++at;
      }
      sides += at >= min_pixels && at >= min_fraction * lower;
    }
    return sides;
  }

  // Which box heights could stand on each level surface pixel beside a face (points: the pixels
  // of a side_profiles call, z up): (least, most), mm. A box h tall under a face tilted by theta
  // has its bottom h cos(theta) below the face in height. Standing on a level surface at the
  // pixel's height z, the bottom reaches down to z (its lowest point, under the face's lowest
  // corner, lies at or below z: least = that corner's height above z / cos) and does not pass
  // into the surface where the surface meets the box (the bottom under the face point nearest
  // the pixel lies at or above z: most = that point's height above z / cos). A level face: one
  // height, the pixel's depth below it; a tilted one stands on a surface seen deeper beside its
  // higher parts.
  static std::array<std::vector<Vec2>, 4> support_ranges(
      const FaceFrame& ff, const std::array<std::vector<Vec3>, 4>& points) {
    double lowest = std::numeric_limits<double>::infinity();
    for (const double a : {-1.0, 1.0})
      for (const double b : {-1.0, 1.0})
        lowest =
            std::min(lowest, (ff.centre + a * ff.half.x() * ff.u + b * ff.half.y() * ff.v).z());
    const double c = std::max(ff.normal.z(), 1e-6);
    std::array<std::vector<Vec2>, 4> out;
    for (size_t sd = 0; sd < 4; ++sd)
      for (const Vec3& p : points[sd]) {
        const Vec3 d = p - ff.centre;
        const double u = std::clamp(d.dot(ff.u), -ff.half.x(), ff.half.x());
        const double v = std::clamp(d.dot(ff.v), -ff.half.y(), ff.half.y());
        const double near = (ff.centre + u * ff.u + v * ff.v).z();
        out[sd].emplace_back((lowest - p.z()) / c, (near - p.z()) / c);
      }
    return out;
  }

  bool refuse(HypothesisRecord& rec, Rejection why) {
    rec.rejection = why;
    reject(why);
    ++out_.refused;
    return false;
  }

  // True when the face (A x B) equals an n x k grid (n * k >= 2) of some model face plus gaps and
  // the data do not show that it is one box. In this order: n >= 2 boxes side by side across an
  // axis (k = 1) longer together than the face there are refuted by its measured extent
  // (extent_tells, as ambiguous_size); a seam where the smaller boxes would
  // meet (scan lines crossing it dip or break) supports them (refused); every seam line crossed
  // cleanly by scan lines that would have shown a narrow joint there (seam_evidence) while no
  // neighbour stands level with the face (a narrow joint that hides itself would hide the
  // neighbours' joints too) refutes them (accepted), and so do two boxes whose gap the face's
  // sides require (required_seam) crossed cleanly where a gap that wide would have shown; so does a
  // side wall seen continuing below the tiling boxes' height and ending before a flush box under
  // them could (walls_refute); otherwise a surface one tiling-box height below some side supports
  // them (refused), and the surface one box height below some side (what the box stands on) refutes
  // them (accepted).
  bool ambiguous_tiling(const OrientedBox& box, const BoxEvidence& ev) const {
    const FaceFrame ff = face_frame(box, ev.grasp_face);
    const Vec2 size = 2.0 * ff.half;
    const double tol = config_.tiling_tolerance_mm;
    auto fits = [tol](double side, double part) {
      const int n = static_cast<int>(std::lround(side / part));
      return n >= 1 && std::abs(side - n * part) <= tol ? n : 0;
    };
    std::optional<std::array<std::vector<Vec2>, 4>> profiles;
    auto side_pixels = [&]() -> const std::array<std::vector<Vec2>, 4>& {
      if (!profiles)
        profiles = side_profiles(cloud_, ff, ev, 0.0, config_.support_band_outer_mm,
                                 config_.support_window_px);
      return *profiles;
    };
    // True when some side shows a surface that a box `height` tall could stand on
    // (support_ranges).
    std::optional<std::array<std::vector<Vec2>, 4>> surfaces;
    std::array<std::vector<Vec2>, 4> ranges;
    auto stands_on = [&](double height, int min_pixels, double min_fraction) {
      if (!surfaces) {
        std::array<std::vector<Vec3>, 4> points;
        surfaces =
            side_profiles(cloud_, ff, ev, 0.0, config_.support_band_outer_mm,
                          config_.support_window_px, nullptr, config_.support_level_mm, &points);
        ranges = support_ranges(ff, points);
      }
      return sides_below(*surfaces, height, min_pixels, min_fraction, 0.0, &ranges) > 0;
    };
    auto level_neighbour = [&]() {
      for (const auto& side : side_pixels()) {
        int level = 0;
        for (const Vec2& q : side)
          if (q.x() >= config_.support_band_inner_mm && q.x() <= config_.level_band_outer_mm &&
              std::abs(q.y()) <= config_.support_tolerance_mm)
            ++level;
        if (level >= config_.alternative_support_pixels) return true;
      }
      return false;
    };
    std::optional<std::array<std::optional<FaceEdge>, 4>> edges;
    const double height = box.size_mm[ff.axis];
    for (const ModelEntry& m : db_.models) {
      const Vec3& s = m.model.size_mm;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          if (i == j) continue;
          const std::array<int, 2> parts{fits(size.x(), s[i]), fits(size.y(), s[j])};
          if (parts[0] * parts[1] < 2) continue;
          // Boxes side by side across axis k (one across the other: their spans there overlap,
          // so across k they are disjoint) reach at least their summed length across k.
          bool too_long = false;
          for (int k = 0; k < 2 && !too_long; ++k) {
            const auto kk = static_cast<size_t>(k);
            const double together = parts[kk] * (k == 0 ? s[i] : s[j]);
            if (parts[kk] < 2 || parts[1 - kk] != 1 || together < size[k] + 2.0) continue;
            if (!edges) edges = measured_edges(ff, ev);
            too_long = extent_tells(*edges, k, size[k], together, parts[kk]);
          }
          if (too_long) continue;
          const double tile_height = s[3 - i - j];
          if (std::abs(tile_height - height) <= 2.0 * config_.support_tolerance_mm) return true;
          bool seams_clean = true, gaps_required = true;
          for (int k = 0; k < 2; ++k)
            for (int cut = 1; cut < parts[static_cast<size_t>(k)]; ++cut) {
              double offset = size[k] * (cut / double(parts[static_cast<size_t>(k)]) - 0.5);
              // Two boxes side by side that the face's sides hold apart: the scan lines across
              // their gap must show a joint that wide (where it lies: between the sides).
              SeamConfig seam = config_.seam;
              const auto gap =
                  parts[static_cast<size_t>(k)] == 2 && parts[1 - static_cast<size_t>(k)] == 1
                      ? required_seam(ev, k, k == 0 ? s[i] : s[j],
                                      static_cast<size_t>(config_.seam_side_points))
                      : std::nullopt;
              if (gap && gap->joint_mm > seam.min_joint_mm) {
                offset = gap->offset_mm;
                seam.min_joint_mm = gap->joint_mm;
              } else {
                gaps_required = false;
              }
              const SeamEvidence se =
                  seam_evidence(cloud_, ff, ev, k, offset, rays_, tile_height, seam);
              if (se.gaps >= config_.seam_min_gaps &&
                  se.gaps >= config_.seam_gap_fraction * se.crossings)
                return true;
              seams_clean = seams_clean && config_.seam_min_decisive > 0 &&
                            se.decisive >= config_.seam_min_decisive &&
                            se.gaps <= config_.seam_max_clean_gaps;
            }
          // Scan lines crossing every seam line cleanly outweigh a surface at the tiling boxes'
          // height nearby (in a pile, any height shows somewhere around a box).
          // A neighbour level with the face matters only for joints too narrow to show.
          if (seams_clean && (gaps_required || !level_neighbour())) continue;
          if (walls_refute(box, ev, tile_height)) continue;
          if (stands_on(tile_height, config_.alternative_support_pixels,
                        config_.alternative_support_fraction))
            return true;
          if (!stands_on(height, config_.min_support_pixels, config_.min_support_fraction))
            return true;
        }
    }
    return false;
  }

  // True when some side wall of the box is seen continuing wall_margin_mm or more below
  // `tile_height` and ending before tile_height plus the smallest model size, on wall_min_bins
  // bins of one side: tiling boxes that tall would stand flush on a box shorter than any model.
  bool walls_refute(const OrientedBox& box, const BoxEvidence& ev, double tile_height) const {
    double smallest = std::numeric_limits<double>::infinity();
    for (const ModelEntry& m : db_.models)
      smallest = std::min(smallest, m.model.size_mm.minCoeff());
    return walls_show(box, ev, [&](const WallBin& b) {
      return b.seen_to_mm >= tile_height + config_.wall_margin_mm && b.ends_before_mm &&
             *b.ends_before_mm < tile_height + smallest;
    });
  }

  // True when some side wall of the box is seen down to its own height (within wall_margin_mm)
  // and ending (a look past the wall) more than wall_margin_mm above `height`, on wall_min_bins
  // bins of one side: no box that tall stands under the face.
  bool walls_end_above(const OrientedBox& box, const BoxEvidence& ev, double height) const {
    const double own = box.size_mm[face_frame(box, ev.grasp_face).axis];
    return walls_show(box, ev, [&](const WallBin& b) {
      return b.seen_to_mm >= own - config_.wall_margin_mm && b.ends_before_mm &&
             *b.ends_before_mm < height - config_.wall_margin_mm;
    });
  }

  // True when wall_min_bins bins of some side's wall (wall_extent) satisfy `shows`.
  template <class Shows>
  bool walls_show(const OrientedBox& box, const BoxEvidence& ev, Shows shows) const {
    if (config_.wall_min_bins <= 0) return false;
    for (int side = 0; side < 4; ++side) {
      int bins = 0;
      for (const WallBin& b : wall_extent(cloud_, box, ev, side, rays_, config_.wall))
        bins += shows(b);
      if (bins >= config_.wall_min_bins) return true;
    }
    return false;
  }

  // True when another model face of nearly the same size (within the tiling tolerance) fits the
  // measured extent of the grasp face (between opposite sides): along every axis where they
  // differ the extent does not tell them apart (unmeasured, or another model's size within what
  // the edges leave open). One axis that tells refutes that face. A split row's end (open_side
  // >= 0, as examine) has no edge across its open side: a face of a length along the row more
  // than split_tolerance_mm off is one of the row's split_explanations, which split_decided must
  // refute by the surroundings' height, so that axis is left to it (a tray's 300 x 200 top vs a
  // carton's 300 x 180 end, 20 mm apart along the row); a nearer length would agree with the
  // row there, so it must still be told apart by the extent.
  bool ambiguous_size(const OrientedBox& box, const BoxEvidence& ev, int open_side = -1) const {
    const FaceFrame ff = face_frame(box, ev.grasp_face);
    const Vec2 own = 2.0 * ff.half;
    const double tol = config_.tiling_tolerance_mm;
    const auto edges = measured_edges(ff, ev);
    for (const ModelEntry& m : db_.models) {
      const Vec3& s = m.model.size_mm;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          if (i == j) continue;
          const Vec2 other(s[i], s[j]);
          const Vec2 diff = (other - own).cwiseAbs();
          if (diff.maxCoeff() > tol || diff.maxCoeff() < 2.0) continue;
          bool untold = false, told = false;
          for (int k = 0; k < 2; ++k) {
            const bool left_to_row =
                open_side >= 0 && open_side / 2 == k && diff[k] > config_.split_tolerance_mm;
            if (diff[k] < 2.0 || left_to_row) continue;
            (extent_tells(edges, k, own[k], other[k]) ? told : untold) = true;
          }
          if (untold && !told) return true;
        }
    }
    return false;
  }

  // True when another model face of the face's size (both sides within 2 mm, as ambiguous_size:
  // no edge tells them apart) lies over a box of another height (its third size over 2 mm off)
  // that the data do not refute. A side wall refutes it: a shorter box when the wall is seen
  // continuing below that height and ending before a box flush under it could (walls_refute, as
  // for tiling boxes), a taller one when the wall, seen down to the own height, ends above
  // (walls_end_above). Else what the face stands on: the own box height below two of its sides
  // (one may be a neighbour's top, as lone_end_decided) and the other height refuted there
  // (height_refuted). The grasp face is the same, the box is not: its height is what a robot
  // lifts clear of the pile (a model's end that is another model's top, two models of one
  // footprint).
  bool ambiguous_depth(const OrientedBox& box, const BoxEvidence& ev) const {
    const FaceFrame ff = face_frame(box, ev.grasp_face);
    const Vec2 own = 2.0 * ff.half;
    const double depth = box.size_mm[ff.axis];
    std::optional<std::array<std::vector<Vec2>, 4>> profiles;
    auto stands_on_own = [&]() {
      if (!profiles)
        profiles = side_profiles(cloud_, ff, ev, 0.0, config_.support_band_outer_mm,
                                 config_.support_window_px, nullptr, config_.support_level_mm);
      return sides_below(*profiles, depth, config_.min_support_pixels,
                         config_.min_support_fraction) >= 2;
    };
    for (const ModelEntry& m : db_.models) {
      const Vec3& s = m.model.size_mm;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const double other = s[3 - i - j];
          if (i == j || (Vec2(s[i], s[j]) - own).cwiseAbs().maxCoeff() >= 2.0 ||
              std::abs(other - depth) < 2.0)
            continue;
          if (other < depth ? walls_refute(box, ev, other) : walls_end_above(box, ev, other))
            continue;
          if (!stands_on_own() || !height_refuted(*profiles, depth, other)) return true;
        }
    }
    return false;
  }

  // Where the face's real edges may lie across its sides: face_edges of the profiles along the
  // rays, each interval widened by what may put a sample beyond the edge: size_margin_mm
  // outward, edge_inner_margin_mm plus wall_reach inward. nullopt where unmeasured, or "ending"
  // well inside a side that the side test found backed by drops: the profiles do not measure
  // this face there.
  std::array<std::optional<FaceEdge>, 4> measured_edges(const FaceFrame& ff,
                                                        const BoxEvidence& ev) const {
    const double tol = config_.tiling_tolerance_mm;
    const auto profiles =
        side_profiles(cloud_, ff, ev, tol, tol, config_.support_window_px, &rays_);
    auto edges = face_edges(profiles, config_.edge_bin_mm, config_.evidence.side_step_mm);
    for (int sd = 0; sd < 4; ++sd) {
      auto& e = edges[static_cast<size_t>(sd)];
      if (!e) continue;
      if (e->outer < -config_.max_edge_inside_mm) {
        e.reset();
        continue;
      }
      e->inner -= config_.edge_inner_margin_mm + wall_reach(ff, sd);
      e->outer += config_.size_margin_mm;
    }
    return edges;
  }

  // How far beyond side `side` a sample of the wall under it, less than side_step_mm below the
  // face (on the face plane for face_edges), crosses the face plane along its ray: where the
  // wall faces the sensor, side_step_mm times the tangent of the rays' angle to the face normal
  // across the side (the largest at the side's ends and middle); 0 where it faces away.
  double wall_reach(const FaceFrame& ff, int side) const {
    const Vec3 out = (side & 1 ? 1.0 : -1.0) * (side < 2 ? ff.u : ff.v);
    const Vec3 along = side < 2 ? ff.v : ff.u;
    const double half_out = side < 2 ? ff.half.x() : ff.half.y();
    const double half_along = side < 2 ? ff.half.y() : ff.half.x();
    double reach = 0.0;
    for (const double t : {-1.0, 0.0, 1.0}) {
      const Vec3 p = ff.centre + half_out * out + t * half_along * along;
      const Vec3 d = p - rays_.origin_for(p);
      const double down = -d.dot(ff.normal);
      if (d.dot(out) < 0.0 && down > 0.0)
        reach = std::max(reach, config_.evidence.side_step_mm * -d.dot(out) / down);
    }
    return reach;
  }

  // Whether the extent measured between the face's edges across axis k (0 = u) rules `other`
  // out: the face's extent lies between the sums of where its edges may lie (measured_edges);
  // it tells when other, made of `boxes` real boxes each up to model_size_tolerance_mm off its
  // model, lies outside. Unmeasured edges tell nothing.
  bool extent_tells(const std::array<std::optional<FaceEdge>, 4>& edges, int k, double own,
                    double other, int boxes = 1) const {
    const auto& lo = edges[static_cast<size_t>(2 * k)];
    const auto& hi = edges[static_cast<size_t>(2 * k + 1)];
    if (!lo || !hi) return false;
    const double slack = boxes * config_.model_size_tolerance_mm;
    return other + slack < own + lo->inner + hi->inner ||
           other - slack > own + lo->outer + hi->outer;
  }

  // The box moved across side `side` so that the side lies at the face's edge there
  // (side_offset); unchanged when the edge is not located.
  OrientedBox placed_from_side(const OrientedBox& box, const BoxEvidence& ev, int side) const {
    const FaceFrame ff = face_frame(box, ev.grasp_face);
    const auto at = side_offset(cloud_, ff, ev, side, rays_, config_.hidden,
                                config_.hidden_edge_range_mm, config_.hidden_edge_samples);
    if (!at) return box;
    OrientedBox out = box;
    out.T_world_box.translation() += *at * ((side & 1) ? 1.0 : -1.0) * (side < 2 ? ff.u : ff.v);
    return out;
  }

  // True when another model face fits a face whose sides `hidden` (bits) an occluder hides:
  // across an axis with a hidden side, an extent that the data leave open (from the face's
  // farthest sample to the nearest look past the plane beyond the side); across the other axis
  // the face's extent within the tiling tolerance, unless the measured extent tells them apart.
  bool hidden_extent_ambiguous(const OrientedBox& box, const BoxEvidence& ev, int hidden) const {
    const FaceFrame ff = face_frame(box, ev.grasp_face);
    const Vec2 own = 2.0 * ff.half;
    const double slack = config_.hidden_extent_slack_mm;
    std::array<double, 2> lo{}, hi{};
    std::array<bool, 2> open{};
    for (int k = 0; k < 2; ++k) {
      const int sd = (hidden >> (2 * k)) & 1 ? 2 * k : (hidden >> (2 * k + 1)) & 1 ? 2 * k + 1 : -1;
      if (sd < 0) continue;
      const HiddenSide hs = hidden_side(cloud_, ff, ev, sd, rays_, config_.hidden);
      if (!hs.hidden) return true;
      open[static_cast<size_t>(k)] = true;
      lo[static_cast<size_t>(k)] = own[k] + hs.face_end_mm - slack;
      hi[static_cast<size_t>(k)] = hs.open_until_mm ? own[k] + *hs.open_until_mm + slack : 1e300;
    }
    std::optional<std::array<std::optional<FaceEdge>, 4>> edges;
    auto fits = [&](const Vec2& other, int k) {
      const auto kk = static_cast<size_t>(k);
      if (open[kk]) return other[k] >= lo[kk] && other[k] <= hi[kk];
      const double diff = std::abs(other[k] - own[k]);
      if (diff > config_.tiling_tolerance_mm) return false;
      if (diff < 2.0) return true;
      if (!edges) edges = measured_edges(ff, ev);
      return !extent_tells(*edges, k, own[k], other[k]);
    };
    for (const ModelEntry& m : db_.models) {
      const Vec3& s = m.model.size_mm;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const Vec2 other(s[i], s[j]);
          if (i == j || (other - own).cwiseAbs().maxCoeff() < 2.0) continue;
          if (fits(other, 0) && fits(other, 1)) return true;
        }
    }
    return false;
  }

  // The image tests of one measurement. `hidden` becomes the sides (bits) that an occluder hides
  // where no drop backs them (RecognitionConfig::hidden_sides; at most one per axis: the other
  // places the box), else 0. `refined`: the pose is refined (else the hidden sides are searched
  // with the hypothesis slack).
  std::optional<Rejection> check(const BoxEvidence& ev, const OrientedBox& box, bool refined,
                                 double min_side_support, int& hidden) const {
    hidden = 0;
    const EvidenceLimits& lim = limits_[refined ? 1 : 0];
    if (!ev.seeded) return Rejection::kNoSeed;
    if (lim.contradicted(ev)) return Rejection::kContradiction;
    if (lim.uncovered(ev)) return Rejection::kCoverage;
    const FaceFrame ff = face_frame(box, ev.grasp_face);
    if (lim.not_planar(ev, ff.normal)) return Rejection::kPlaneFit;
    if (ev.min_side_support() < min_side_support) {
      if (!config_.hidden_sides) return Rejection::kSideSupport;
      HiddenSideConfig hc = config_.hidden;
      if (!refined) {
        hc.outward_mm += config_.hypothesis_slack_mm;
        hc.band_mm += config_.hypothesis_slack_mm;
      }
      for (int sd = 0; sd < 4; ++sd)
        if (ev.side_support[static_cast<size_t>(sd)] < min_side_support) hidden |= 1 << sd;
      // Both sides of an axis unbacked: refused whatever the occluders show (the other side
      // places the box), so no side is searched for them.
      if ((hidden & 3) == 3 || (hidden & 12) == 12) {
        hidden = 0;
        return Rejection::kSideSupport;
      }
      for (int sd = 0; sd < 4; ++sd) {
        if (!(hidden & (1 << sd))) continue;
        const HiddenSide hs = hidden_side(cloud_, ff, ev, sd, rays_, hc);
        const double extent = 2.0 * (sd < 2 ? ff.half.x() : ff.half.y());
        if (!hs.hidden || hs.face_end_mm < -(1.0 - config_.hidden_min_seen) * extent) {
          hidden = 0;
          return Rejection::kSideSupport;
        }
      }
    }
    return std::nullopt;
  }

  void accept(int vi, int l, int model, BoxKind kind, const OrientedBox& box,
              const BoxEvidence& ev) {
    DetectedBox d;
    d.model = model;
    d.kind = kind;
    d.box = box;
    d.grasp_face = ev.grasp_face;
    const FaceFrame ff = face_frame(box, ev.grasp_face);
    d.grasp_position = ff.centre;
    d.grasp_normal = ff.normal;
    d.on_top = ev.on_top;
    d.free = ev.on_top < config_.on_top_min_pixels;
    d.vertex = vi;
    d.lfs = l;
    d.compatible_vertices = static_cast<int>(compatible_.size());
    d.coverage = ev.coverage;
    d.contradiction_fraction = ev.contradiction_fraction();
    d.plane_rms_mm = ev.face_plane ? ev.face_plane->rms : 0.0;
    d.min_side_support = ev.min_side_support();
    d.row_min = ev.row_min, d.row_max = ev.row_max, d.col_min = ev.col_min, d.col_max = ev.col_max;
    out_.boxes.push_back(d);
    if (vi >= 0) use(vi);
    for (const Compatible& c : compatible_) use(c.vertex);
    // Vertices at the verified box's corners with edges along its edges belong to it (a close
    // neighbour's corner vertex, its edges pointing away from this box, stays in the list).
    const auto corners = box.corners_world();
    const Mat3 Rt = box.T_world_box.linear().transpose();
    const double edge_cos = std::cos(deg2rad(config_.vertex_edge_angle_deg));
    for (size_t j = 0; j < vertices_.size(); ++j)
      for (int k = 0; k < 8; ++k)
        if ((vertices_[j].position - corners[static_cast<size_t>(k)]).norm() <
                config_.vertex_distance_mm &&
            edges_match(Rt * vertices_[j].dir1, Rt * vertices_[j].dir2, k, edge_cos))
          use(static_cast<int>(j));
  }

  // Vertex j belongs to a verified box: it generates no more hypotheses.
  void use(int j) {
    used_[static_cast<size_t>(j)] = 1;
    prefetch_->skip_vertex(j);
  }

  const OrganizedCloud& cloud_;
  std::span<const SceneVertex> vertices_;
  std::span<const FaceRegion> regions_;
  const std::shared_future<FaceRegionResult>* pending_;  // regions still being found, or null
  const ModelDatabase& db_;
  const SensorRays& rays_;
  const RecognitionConfig& config_;
  RecognitionResult& out_;
  std::vector<int> order_;  // vertex indices, highest first
  std::vector<char> used_;
  EvidenceConfig loose_;  // the evidence config of unrefined hypotheses
  // check()'s limits before the sides, unrefined / refined pose.
  std::array<EvidenceLimits, 2> limits_;
  // What measure_box may stop at: the limits, or nothing when every test is traced in full.
  const EvidenceLimits* limits(bool refined) const {
    return config_.trace_evidence ? nullptr : &limits_[refined ? 1 : 0];
  }
  EvidencePrefetch* prefetch_ = nullptr;
  std::vector<double> lengths_;  // ray_lengths(cloud_, rays_)
  double line_step_ = 0.0;       // line_step(): a sweep's row step, 0 for other rays
  static constexpr int kSplitSeedWindowPx = 60;
  std::vector<int> adjacent_;
  std::vector<Compatible> compatible_;
  EvidenceWorkspace ws_;
};

}  // namespace

// Pose from the grasp face: plane normal and height from the plane fit, in-plane rotation from
// the side points' lines, in-plane position from opposite sides (or one side and the size).
OrientedBox refine_box_pose(const OrientedBox& box, const BoxEvidence& ev, double side_bias_mm) {
  FaceFrame ff = face_frame(box, ev.grasp_face);
  OrientedBox out = box;
  Mat3 R = box.T_world_box.linear();
  Vec3 face_centre = ff.centre;
  if (ev.face_plane) {
    Vec3 n = ev.face_plane->normal;
    if (n.dot(ff.normal) < 0.0) n = -n;
    R = Quat::FromTwoVectors(ff.normal, n).toRotationMatrix() * R;
    face_centre -= n.dot(face_centre - ev.face_plane->centroid) * n;
  }
  const double theta = in_plane_rotation(ev);
  // theta turns u toward v: a rotation about u x v (after the plane correction).
  const Vec3 axis = R.col(ff.a).cross(R.col(ff.b));
  out.T_world_box.linear() = Eigen::AngleAxisd(theta, axis).toRotationMatrix() * R;
  // In-plane position from the side points rotated into the refined face axes.
  const auto side_at = side_positions(ev, theta, side_bias_mm);
  Vec2 shift = Vec2::Zero();
  for (int k = 0; k < 2; ++k) {
    const auto& lo = side_at[static_cast<size_t>(2 * k)];
    const auto& hi = side_at[static_cast<size_t>(2 * k + 1)];
    const double half = ff.half[k];
    if (lo && hi)
      shift[k] = 0.5 * (*lo + *hi);
    else if (hi)
      shift[k] = *hi - half;
    else if (lo)
      shift[k] = *lo + half;
  }
  const FaceFrame nf = face_frame(out, ev.grasp_face);
  face_centre += shift.x() * nf.u + shift.y() * nf.v;
  out.T_world_box.translation() = face_centre - nf.normal * box.half()[ff.axis];
  return out;
}

const char* to_string(Rejection r) {
  switch (r) {
    case Rejection::kNoCompatibleVertex:
      return "no_compatible_vertex";
    case Rejection::kNoSeed:
      return "no_image_support";
    case Rejection::kContradiction:
      return "seen_through_box";
    case Rejection::kCoverage:
      return "grasp_face_not_seen";
    case Rejection::kPlaneFit:
      return "grasp_face_not_planar";
    case Rejection::kSideSupport:
      return "side_without_edge";
    case Rejection::kRefinement:
      return "refinement_diverged";
    case Rejection::kOverlap:
      return "overlaps_verified_box";
    case Rejection::kAmbiguousTiling:
      return "may_be_touching_boxes";
    case Rejection::kAmbiguousSize:
      return "may_be_another_model";
    case Rejection::kAmbiguousDepth:
      return "may_be_another_height";
    case Rejection::kHiddenExtent:
      return "hidden_side_ambiguous";
    case Rejection::kAmbiguousSplit:
      return "may_be_another_split";
    case Rejection::kSplitEndNotFixed:
      return "split_end_not_fixed";
    case Rejection::kNormalNotFixed:
      return "grasp_normal_not_fixed";
    case Rejection::kCount:
      break;
  }
  return "unknown";
}

namespace {

RecognitionResult timed_recognition(const OrganizedCloud& cloud,
                                    std::span<const SceneVertex> vertices,
                                    std::span<const FaceRegion> regions,
                                    const std::shared_future<FaceRegionResult>* pending,
                                    const ModelDatabase& db, const SensorRays& rays,
                                    const RecognitionConfig& config) {
  const auto t0 = std::chrono::steady_clock::now();
  RecognitionResult out;
  Recogniser(cloud, vertices, regions, db, rays, config, out, pending).run();
  out.time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

RecognitionResult recognise_boxes(const OrganizedCloud& cloud,
                                  std::span<const SceneVertex> vertices, const ModelDatabase& db,
                                  const SensorRays& rays, const RecognitionConfig& config,
                                  std::span<const FaceRegion> regions) {
  return timed_recognition(cloud, vertices, regions, nullptr, db, rays, config);
}

RecognitionResult recognise_boxes(const OrganizedCloud& cloud,
                                  std::span<const SceneVertex> vertices, const ModelDatabase& db,
                                  const SensorRays& rays, const RecognitionConfig& config,
                                  const std::shared_future<FaceRegionResult>& regions) {
  return timed_recognition(cloud, vertices, {}, &regions, db, rays, config);
}

}  // namespace depal::algo
