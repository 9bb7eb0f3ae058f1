#include "depal/algorithms/box_evidence.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "depal/algorithms/split_rows.hpp"

namespace depal::algo {

namespace {

struct Slab {
  double t_in, t_out;
  int face;  // entry face 0..5
};

// EvidenceWorkspace::state: the measurement id above kMarkBits mark bits.
constexpr int kMarkBits = 3;
constexpr uint32_t kMarkMask = (1u << kMarkBits) - 1, kMaxId = (1u << (32 - kMarkBits)) - 1;
constexpr uint32_t kRegionMark = 1, kFaceMark = 2, kFilledMark = 4;

// A box |x_i| <= h_i and the slab bounds of a ray origin o in its frame: -h_i - o_i, h_i - o_i.
struct SlabBox {
  Vec3 h, lo, hi;
};
[[gnu::always_inline]] inline SlabBox slab_box(const Vec3& h, const Vec3& o) {
  SlabBox b{h, Vec3(), Vec3()};
  for (int i = 0; i < 3; ++i) b.lo[i] = -h[i] - o[i], b.hi[i] = h[i] - o[i];
  return b;
}

// Entry / exit of the infinite ray through the box. With inv_i > 0 the entry along axis i is
// lo_i * inv_i (the -i face), with inv_i < 0 hi_i * inv_i (the +i face).
[[gnu::always_inline]] inline std::optional<Slab> slab(const Vec3& o, const Vec3& inv,
                                                       const SlabBox& b) {
  double t_in = -1e300, t_out = 1e300;
  int face = 0;
  for (int i = 0; i < 3; ++i) {
    if (inv[i] == 0.0) {
      if (std::abs(o[i]) > b.h[i]) return std::nullopt;
      continue;
    }
    const bool neg = inv[i] < 0.0;
    const double t0 = (neg ? b.hi[i] : b.lo[i]) * inv[i];
    const double t1 = (neg ? b.lo[i] : b.hi[i]) * inv[i];
    if (t0 > t_in) t_in = t0, face = 2 * i + (neg ? 1 : 0);
    t_out = std::min(t_out, t1);
  }
  if (t_in > t_out || t_out < 0.0) return std::nullopt;
  return Slab{t_in, t_out, face};
}

// What a pixel's ray meets (measure_box): nothing of the grown box, the grown box only, or the
// box: its point in front of the entry face, on it, or beyond it (through the shrunk box or not).
enum class PixelClass { kOutside, kRegion, kInFront, kSupport, kThrough, kUnsure };
struct Classified {
  PixelClass cls;
  int face = -1;  // the box's entry face (kInFront, kSupport)
};

// The faces of a box |x_i| <= H_i that face a central rays' origin O (box frame) for the
// division-free classification: axis k, side sigma (O_k's sign), distance A = |O_k| - H_k.
// A ray from O along D enters the box through such a face when it moves toward it
// (sigma D_k < 0) and crosses its plane inside the face: |O_j + (A / |D_k|) D_j| <= H_j for the
// two other axes, i.e. |O_j |D_k| + A D_j| <= H_j |D_k| (no division). Decided only by a margin
// kFaceMarginMm from the face's edges, far above the rounding of this and of the slab tests
// (~1e-12 mm at camera ranges), so it decides as they do.
constexpr double kFaceMarginMm = 1e-4;
struct FrontFaces {
  struct Face {
    int k;
    double sigma, A;
  };
  std::array<Face, 3> f{};
  int n = 0;
  Vec3 in, out;  // H -+ the margin
};
FrontFaces front_faces(const Vec3& O, const Vec3& H, int first_axis) {
  FrontFaces fr;
  fr.in = H - Vec3::Constant(kFaceMarginMm);
  fr.out = H + Vec3::Constant(kFaceMarginMm);
  for (int q = 0; q < 3; ++q) {
    const int k = (first_axis + q) % 3;
    if (std::abs(O[k]) > H[k] + kFaceMarginMm)
      fr.f[static_cast<size_t>(fr.n++)] = {k, O[k] > 0.0 ? 1.0 : -1.0, std::abs(O[k]) - H[k]};
  }
  return fr;
}
// The front face (index into fr.f) that the ray from O along D enters; -1: it misses the box;
// -2: too near an edge to tell.
[[gnu::always_inline]] inline int entered_face(const FrontFaces& fr, const Vec3& O, const Vec3& D) {
  bool unsure = false;
  for (int q = 0; q < fr.n; ++q) {
    const FrontFaces::Face& f = fr.f[static_cast<size_t>(q)];
    if (f.sigma * D[f.k] >= 0.0) continue;  // moving away from its plane
    const double a = std::abs(D[f.k]);
    int inside = 0;
    for (int j = 0; j < 3 && inside >= 0; ++j) {
      if (j == f.k) continue;
      const double x = std::abs(O[j] * a + f.A * D[j]);
      if (x <= fr.in[j] * a)
        ++inside;
      else
        unsure |= x <= fr.out[j] * a, inside = -1;
    }
    if (inside == 2) return q;
  }
  return unsure ? -2 : -1;
}

// What measure_box found along a pixel's ray (EvidenceWorkspace::codes, below the measurement's
// tag): nothing to classify (no valid point), PixelClass's classes, the entry face's being the
// grasp face or not.
enum PixelCode : uint32_t {
  kCodeNone,
  kCodeOutside,
  kCodeRegion,
  kCodeInFrontGrasp,
  kCodeInFrontOther,
  kCodeSupportGrasp,
  kCodeSupportOther,
  kCodeThrough,
};
uint32_t code_of(const Classified& k, int grasp_face) {
  switch (k.cls) {
    case PixelClass::kOutside:
      return kCodeOutside;
    case PixelClass::kInFront:
      return k.face == grasp_face ? kCodeInFrontGrasp : kCodeInFrontOther;
    case PixelClass::kSupport:
      return k.face == grasp_face ? kCodeSupportGrasp : kCodeSupportOther;
    case PixelClass::kThrough:
      return kCodeThrough;
    case PixelClass::kRegion:
    case PixelClass::kUnsure:
      break;
  }
  return kCodeRegion;
}

#if defined(__x86_64__) && defined(__GNUC__)
#define DEPAL_EVIDENCE_AVX 1
using D4 = double __attribute__((vector_size(32)));
using M4 = std::int64_t __attribute__((vector_size(32)));

[[gnu::target("avx"), gnu::always_inline]] inline D4 all4(double v) {
  return D4{v, v, v, v};
}
[[gnu::target("avx"), gnu::always_inline]] inline D4 abs4(D4 x) {
  return (D4)((M4)x & M4{INT64_MAX, INT64_MAX, INT64_MAX, INT64_MAX});
}

[[gnu::target("avx"), gnu::always_inline]] inline M4 code4(uint32_t c) {
  return M4{c, c, c, c};
}
[[gnu::target("avx"), gnu::always_inline]] inline bool any4(M4 m) {
  return __builtin_ia32_movmskpd256((D4)m) != 0;
}

// What the four-pixel slab tests need of one measurement (swept or parallel rays).
struct SlabBatch {
  Mat3 Rt;                   // box axes (rows)
  Vec3 c;                    // box centre
  std::array<Vec3, 3> half;  // grown, own, shrunk half sizes
  double tol = 0.0;          // surface tolerance along the ray
  int grasp_face = 0;
  bool swept = false;     // else parallel
  Vec3 point, direction;  // SensorRays'
  Vec3 back;              // parallel: 1e5 * direction
};

// slab() of four rays at once: lane j as slab(o_box_j, inv_j, slab_box(h, o_box_j)), with its
// operations in the same order (IEEE, no FMA): t_in, the entry face and a hit mask.
struct Slab4 {
  D4 t_in, face;
  M4 hit;
};
[[gnu::target("avx"), gnu::always_inline]] inline Slab4 slab4(const D4 (&o)[3], const D4 (&inv)[3],
                                                              const Vec3& h) {
  D4 t_in = all4(-1e300), t_out = all4(1e300), face = all4(0.0);
  M4 miss = M4{0, 0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    const D4 lo = all4(-h[i]) - o[i], hi = all4(h[i]) - o[i];
    const M4 parallel = inv[i] == 0.0;
    miss |= parallel & (abs4(o[i]) > all4(h[i]));
    const M4 neg = inv[i] < 0.0;
    const D4 t0 = (neg ? hi : lo) * inv[i];
    const D4 t1 = (neg ? lo : hi) * inv[i];
    const M4 entry = ~parallel & (t0 > t_in);
    t_in = entry ? t0 : t_in;
    face = entry ? (neg ? all4(2 * i + 1) : all4(2 * i)) : face;
    t_out = parallel ? t_out : (t1 < t_out ? t1 : t_out);  // std::min(t_out, t1)
  }
  miss |= (t_in > t_out) | (t_out < 0.0);
  return {t_in, face, ~miss};
}

// Row i of R v, summed as Eigen's 3 x 3 product does.
[[gnu::target("avx"), gnu::always_inline]] inline D4 row4(const Mat3& R, int i, const D4 (&v)[3]) {
  const D4 a0 = all4(R(i, 0)) * v[0], a1 = all4(R(i, 1)) * v[1], a2 = all4(R(i, 2)) * v[2];
  return i < 2 ? (a0 + a1) + a2 : a0 + (a1 + a2);
}

// The codes of pixels i0 .. i0 + 3 (points p, ray lengths s) as measure_box's scalar slab tests
// give them (classify_by_slabs after rays.origin_for), four lanes per operation: Eigen's
// 3 x 3 product sums rows 0 and 1 as (a0 + a1) + a2 and row 2 as a0 + (a1 + a2), its 3-vector
// dot product as (a0 + a1) + a2 (BoxEvidence.FourPixelsAtOnceAreClassifiedAsOneByOne checks
// the codes against the scalar tests bit for bit).
[[gnu::target("avx")]] void classify4_avx(const SlabBatch& b, const Vec3* p, const double* len,
                                          uint32_t* codes) {
  D4 pp[3];
  for (int k = 0; k < 3; ++k) pp[k] = D4{p[0][k], p[1][k], p[2][k], p[3][k]};
  const D4 s = D4{len[0], len[1], len[2], len[3]};
  D4 o[3];
  if (b.swept) {
    D4 q[3];
    for (int k = 0; k < 3; ++k) q[k] = pp[k] - all4(b.point[k]);
    const D4 lambda =
        (all4(b.direction[0]) * q[0] + all4(b.direction[1]) * q[1]) + all4(b.direction[2]) * q[2];
    for (int k = 0; k < 3; ++k) o[k] = all4(b.point[k]) + lambda * all4(b.direction[k]);
  } else {
    for (int k = 0; k < 3; ++k) o[k] = pp[k] - all4(b.back[k]);
  }
  D4 oc[3], d[3];
  for (int k = 0; k < 3; ++k) oc[k] = o[k] - all4(b.c[k]), d[k] = pp[k] - o[k];
  const D4 o_box[3] = {row4(b.Rt, 0, oc), row4(b.Rt, 1, oc), row4(b.Rt, 2, oc)};
  const D4 d_box[3] = {row4(b.Rt, 0, d), row4(b.Rt, 1, d), row4(b.Rt, 2, d)};
  D4 inv[3];
  for (int k = 0; k < 3; ++k) inv[k] = abs4(d_box[k]) >= all4(1e-12) * s ? s / d_box[k] : all4(0.0);
  const M4 valid = (pp[2] - pp[2]) == 0.0;  // finite z
  const M4 seen = valid & (s >= 1e-9);
  // The own box only where some lane meets the grown one, the shrunk one only where some lane
  // lies beyond the own box's surface (the other lanes' codes do not read them).
  const Slab4 grown = slab4(o_box, inv, b.half[0]);
  Slab4 own{all4(0.0), all4(0.0), M4{0, 0, 0, 0}};
  M4 front = M4{0, 0, 0, 0}, on = front, through = front;
  if (any4(seen & grown.hit)) {
    own = slab4(o_box, inv, b.half[1]);
    front = s < own.t_in - all4(b.tol);
    on = s <= own.t_in + all4(b.tol);
    if (any4(seen & grown.hit & own.hit & ~front & ~on)) {
      const Slab4 shrunk = slab4(o_box, inv, b.half[2]);
      through = shrunk.hit & (s > shrunk.t_in + all4(b.tol));
    }
  }
  // measure_box's order of the tests, last first.
  const M4 grasp = own.face == all4(b.grasp_face);
  M4 k = through ? code4(kCodeThrough) : code4(kCodeRegion);
  k = on ? (grasp ? code4(kCodeSupportGrasp) : code4(kCodeSupportOther)) : k;
  k = front ? (grasp ? code4(kCodeInFrontGrasp) : code4(kCodeInFrontOther)) : k;
  k = own.hit ? k : code4(kCodeRegion);
  k = grown.hit ? k : code4(kCodeOutside);
  k = seen ? k : code4(kCodeNone);
  for (int j = 0; j < 4; ++j) codes[j] = static_cast<uint32_t>(k[j]);
}

bool cpu_has_avx() {
  static const bool has = __builtin_cpu_supports("avx");
  return has;
}
#endif

// Where the ray from `origin` through p crosses the face's plane (nullopt: parallel to it).
std::optional<Vec3> crossing_of_face_plane(const Vec3& origin, const Vec3& p,
                                           const FaceFrame& face) {
  const Vec3 d = p - origin;
  const double dn = d.dot(face.normal);
  // |d| <= the sum of |d_i|: beyond twice that bound the ray is not parallel, without the root.
  if (std::abs(dn) < 2e-9 * d.cwiseAbs().sum() && std::abs(dn) < 1e-9 * d.norm())
    return std::nullopt;
  return Vec3(origin + d * ((face.centre - origin).dot(face.normal) / dn));
}

// Where a pixel's ray crosses the face plane near a side, and what it met there.
enum class Crossing { kFace, kOccluder, kBehind };

// Margin of each_side_crossing's strip along a sweep's motion, mm.
constexpr double kStripMarginMm = 1.0;

// Length of a side (along it) without its ends (config.corner_margin_mm each).
double side_length(const FaceFrame& face, int side, const HiddenSideConfig& config) {
  return 2.0 * ((side < 2 ? face.half.y() : face.half.x()) - config.corner_margin_mm);
}

// Calls f(o, a, class, depth behind the plane, point, ray from the origin to it) for every valid
// pixel of the evidence window (grown by window_px) whose ray crosses the face plane between
// inside_mm inside side `side` and reach_mm outside it (offset o, > 0 outside), within the side's
// length (a from 0 to side_length), and which lies on the plane (face), in front of it (occluder)
// or behind it; pixels in between are left out.
template <class F>
void each_side_crossing(const OrganizedCloud& cloud, const FaceFrame& face,
                        const BoxEvidence& evidence, int side, const SensorRays& rays,
                        const HiddenSideConfig& config, double inside_mm, double reach_mm, F&& f) {
  const bool across_u = side < 2;
  const double sign = (side & 1) ? 1.0 : -1.0;
  const Vec3& across = across_u ? face.u : face.v;
  const Vec3& along = across_u ? face.v : face.u;
  const double half = across_u ? face.half.x() : face.half.y();
  const double along_len = side_length(face, side, config);
  const int r0 = std::max(0, evidence.row_min - config.window_px);
  const int r1 = std::min(cloud.height - 1, evidence.row_max + config.window_px);
  const int c0 = std::max(0, evidence.col_min - config.window_px);
  const int c1 = std::min(cloud.width - 1, evidence.col_max + config.window_px);
  // A swept ray lies in its scan plane (perpendicular to the motion): where it crosses the face
  // plane is as far along the motion as its point (to ~1e-9 mm). Pixels whose point lies
  // outside the strip's extent along the motion (its corners', with a 1 mm margin far above
  // that rounding) cannot cross within it: they are passed over without the crossing.
  const bool swept = rays.kind == SensorRays::Kind::kSwept;
  double m_lo = std::numeric_limits<double>::infinity(), m_hi = -m_lo;
  if (swept) {
    for (const double o : {-inside_mm, reach_mm})
      for (const double a : {0.0, along_len}) {
        const Vec3 q = face.centre + (sign * (half + o)) * across + (a - 0.5 * along_len) * along;
        const double m = rays.direction.dot(q);
        m_lo = std::min(m_lo, m), m_hi = std::max(m_hi, m);
      }
    m_lo -= kStripMarginMm, m_hi += kStripMarginMm;
  }
  for (int r = r0; r <= r1; ++r)
    for (int col = c0; col <= c1; ++col) {
      const Vec3& p = cloud.at(r, col);
      if (!OrganizedCloud::valid(p)) continue;
      if (swept) {
        const double m = rays.direction.dot(p);
        if (m < m_lo || m > m_hi) continue;
      }
      const Vec3 origin = rays.origin_for(p);
      const auto at = crossing_of_face_plane(origin, p, face);
      if (!at) continue;
      const Vec3 d = *at - face.centre;
      const double o = sign * d.dot(across) - half;
      const double a = d.dot(along) + 0.5 * along_len;
      if (o < -inside_mm || o > reach_mm || a < 0.0 || a >= along_len) continue;
      const double depth = -(p - face.centre).dot(face.normal);  // > 0 behind the plane
      if (std::abs(depth) <= config.face_tolerance_mm)
        f(o, a, Crossing::kFace, depth, p, Vec3(p - origin));
      else if (depth <= -config.occluder_mm)
        f(o, a, Crossing::kOccluder, depth, p, Vec3(p - origin));
      else if (depth >= config.behind_mm)
        f(o, a, Crossing::kBehind, depth, p, Vec3(p - origin));
    }
}

}  // namespace

double BoxEvidence::min_side_support() const {
  return *std::min_element(side_support.begin(), side_support.end());
}

int grasp_face_of(const OrientedBox& box) {
  const Mat3& R = box.T_world_box.linear();
  int best = 0;
  double best_z = -2.0;
  for (int f = 0; f < 6; ++f) {
    const double z = R(2, f / 2) * ((f & 1) ? 1.0 : -1.0);
    if (z > best_z) best_z = z, best = f;
  }
  return best;
}

FaceFrame face_frame(const OrientedBox& box, int face) {
  FaceFrame f;
  f.axis = face / 2;
  f.sign = (face & 1) ? 1.0 : -1.0;
  f.a = (f.axis + 1) % 3;
  f.b = (f.axis + 2) % 3;
  if (f.a > f.b) std::swap(f.a, f.b);
  const Mat3& R = box.T_world_box.linear();
  const Vec3 h = box.half();
  f.normal = f.sign * R.col(f.axis);
  f.centre = box.centre() + h[f.axis] * f.normal;
  f.u = R.col(f.a);
  f.v = R.col(f.b);
  f.half = Vec2(h[f.a], h[f.b]);
  return f;
}

std::vector<double> ray_lengths(const OrganizedCloud& cloud, const SensorRays& rays,
                                bool parallel) {
  std::vector<double> out(cloud.points_mm.size(), 0.0);
  const bool central = rays.kind == SensorRays::Kind::kCentral;
  const auto w = static_cast<size_t>(cloud.width);
  split_rows(cloud.height, parallel, [&](int r0, int r1, int) {
    for (size_t i = static_cast<size_t>(r0) * w; i < static_cast<size_t>(r1) * w; ++i) {
      const Vec3& p = cloud.points_mm[i];
      if (OrganizedCloud::valid(p))
        out[i] = (p - (central ? rays.point : rays.origin_for(p))).norm();
    }
  });
  return out;
}

BoxEvidence measure_box(const OrganizedCloud& cloud, const OrientedBox& box, const Vec2& seed_pixel,
                        const SensorRays& rays, const EvidenceConfig& config, EvidenceWorkspace& ws,
                        std::span<const double> lengths, const EvidenceLimits* limits) {
  BoxEvidence ev;
  const int w = cloud.width, h = cloud.height;
  const size_t n = cloud.points_mm.size();
  // A fresh id per measurement marks the pixels it visited; on overflow every pixel is reset.
  if (ws.state.size() != n || ws.id >= kMaxId) {
    ws.state.assign(n, 0);
    ws.codes.clear();
    ws.id = 0;
  }
  const uint32_t tag = ++ws.id << kMarkBits;
  uint32_t* const state = ws.state.data();
  ev.grasp_face = grasp_face_of(box);
  const FaceFrame ff = face_frame(box, ev.grasp_face);
  const Mat3 Rt = box.T_world_box.linear().transpose();
  const Vec3 c = box.centre();
  const Vec3 half = box.half();
  const Vec3 grown = half + Vec3::Constant(config.margin_mm);
  const Vec3 shrunk = (half - Vec3::Constant(config.margin_mm)).cwiseMax(1.0);
  const double tol = config.surface_tolerance_mm;

  // Central rays share one origin: its box-frame position and the slab bounds of the three
  // boxes from it are computed once.
  const bool central = rays.kind == SensorRays::Kind::kCentral;
  const Vec3 origin_central_box = Rt * (rays.point - c);
  const SlabBox grown_central = slab_box(grown, origin_central_box),
                half_central = slab_box(half, origin_central_box),
                shrunk_central = slab_box(shrunk, origin_central_box);
  const Vec3* const points = cloud.points_mm.data();
  const double* const length = lengths.empty() ? nullptr : lengths.data();
  int region = 0, support = 0, on_top = 0, contradictions = 0, slab_pixels = 0;
  // Whether the pixel's ray meets the grown box (the region); if so, it is classified along its
  // ray: support (on the box's visible surface), through the box volume, or in front of it.
  // The slab tests of the three boxes along the ray (three divisions per pixel).
  auto classify_by_slabs = [&](const Vec3& o, const Vec3& d, double s)
                               __attribute__((always_inline))
                                   ->Classified {
    const Vec3 o_box = central ? origin_central_box : Vec3(Rt * (o - c));
    // 1 / the unit direction's components, s / d_i (0: parallel to that axis' faces).
    const Vec3 d_box = Rt * d;
    Vec3 inv;
    for (int k = 0; k < 3; ++k) inv[k] = std::abs(d_box[k]) >= 1e-12 * s ? s / d_box[k] : 0.0;
    if (central ? !slab(o_box, inv, grown_central) : !slab(o_box, inv, slab_box(grown, o_box)))
      return {PixelClass::kOutside};
    const auto ex =
        central ? slab(o_box, inv, half_central) : slab(o_box, inv, slab_box(half, o_box));
    if (!ex) return {PixelClass::kRegion};
    if (s < ex->t_in - tol) return {PixelClass::kInFront, ex->face};
    if (s <= ex->t_in + tol) return {PixelClass::kSupport, ex->face};
    const auto sh =
        central ? slab(o_box, inv, shrunk_central) : slab(o_box, inv, slab_box(shrunk, o_box));
    return {sh && s > sh->t_in + tol ? PixelClass::kThrough : PixelClass::kRegion};
  };
  // Central rays: the same classes without divisions where no threshold is within a margin
  // (entered_face; along the ray, s - t_in = e s / |D_k| with e the point's depth below the entry
  // face, compared with -+tol to 1e-6 mm), else kUnsure (the slab tests decide).
  const FrontFaces grown_front = front_faces(origin_central_box, grown, ff.axis),
                   half_front = front_faces(origin_central_box, half, ff.axis),
                   shrunk_front = front_faces(origin_central_box, shrunk, ff.axis);
  constexpr double kDepthMarginMm = 1e-6;
  auto classify_central = [&](const Vec3& d, double s) __attribute__((always_inline))->Classified {
    const Vec3& O = origin_central_box;
    const Vec3 D = Rt * d;
    const int qh = entered_face(half_front, O, D);
    if (qh == -1) {
      const int qg = entered_face(grown_front, O, D);
      return {qg == -1  ? PixelClass::kOutside
              : qg >= 0 ? PixelClass::kRegion
                        : PixelClass::kUnsure};
    }
    if (qh < 0) return {PixelClass::kUnsure};
    const FrontFaces::Face& f = half_front.f[static_cast<size_t>(qh)];
    const double a = std::abs(D[f.k]);
    const double es = (half[f.k] - f.sigma * (O[f.k] + D[f.k])) * s, r = tol * a,
                 m = kDepthMarginMm * a;
    const int face = 2 * f.k + (f.sigma > 0.0 ? 1 : 0);
    if (es < -r - m) return {PixelClass::kInFront, face};
    if (es > -r + m && es < r - m) return {PixelClass::kSupport, face};
    if (es <= r + m) return {PixelClass::kUnsure};
    const int qs = entered_face(shrunk_front, O, D);
    if (qs == -1) return {PixelClass::kRegion};
    if (qs < 0) return {PixelClass::kUnsure};
    const FrontFaces::Face& g = shrunk_front.f[static_cast<size_t>(qs)];
    const double as = std::abs(D[g.k]);
    const double es2 = (shrunk[g.k] - g.sigma * (O[g.k] + D[g.k])) * s, r2 = tol * as,
                 m2 = kDepthMarginMm * as;
    if (es2 > r2 + m2) return {PixelClass::kThrough};
    if (es2 < r2 - m2) return {PixelClass::kRegion};
    return {PixelClass::kUnsure};
  };
  const bool divide_free = central && !config.exact_classification;
  // The pixel's code (PixelCode); `slabs`: the slab tests decided it.
  auto classify = [&](size_t i, bool& slabs) __attribute__((always_inline))->uint32_t {
    const Vec3& p = points[i];
    if (!OrganizedCloud::valid(p)) return kCodeNone;
    const Vec3 o = central ? rays.point : rays.origin_for(p);
    const Vec3 d = p - o;
    const double s = length ? length[i] : d.norm();  // the point's distance along the ray
    if (s < 1e-9) return kCodeNone;
    Classified k{PixelClass::kUnsure};
    if (divide_free) k = classify_central(d, s);
    if (k.cls == PixelClass::kUnsure) {
      k = classify_by_slabs(o, d, s);
      slabs = true;
    }
    return code_of(k, ev.grasp_face);
  };
  // A pixel visited for the first time in this measurement: counted by its code; its mark bits.
  auto count = [&](size_t i, uint32_t code, bool slabs) __attribute__((always_inline))->uint32_t {
    slab_pixels += slabs;
    switch (code) {
      case kCodeNone:
      case kCodeOutside:
        return 0;
      case kCodeInFrontGrasp:
        ++on_top;
        break;
      case kCodeSupportGrasp:
        ++support;
        ++region;
        ws.face_pixels.push_back(static_cast<int>(i));
        return kFaceMark;
      case kCodeSupportOther:
        ++support;
        break;
      case kCodeThrough:
        ++contradictions;
        break;
      default:
        break;
    }
    ++region;
    return kRegionMark;
  };
#ifdef DEPAL_EVIDENCE_AVX
  // Swept and parallel rays with their lengths (EvidenceConfig::exact_classification false, a
  // CPU with AVX): the codes of four neighbouring pixels at once, kept until they are visited
  // (the flood fill visits a pixel's row neighbours soon; those it never visits are not counted).
  const bool four = !central && length && !config.exact_classification && cpu_has_avx();
  SlabBatch batch;
  if (four) {
    if (ws.codes.size() != n) ws.codes.assign(n, 0);
    batch.Rt = Rt;
    batch.c = c;
    batch.half = {grown, half, shrunk};
    batch.tol = tol;
    batch.grasp_face = ev.grasp_face;
    batch.swept = rays.kind == SensorRays::Kind::kSwept;
    batch.point = rays.point;
    batch.direction = rays.direction;
    batch.back = 1e5 * rays.direction;
  }
  uint32_t* const codes = four ? ws.codes.data() : nullptr;
#else
  constexpr bool four = false;
  uint32_t* const codes = nullptr;
#endif
  auto first_visit = [&](size_t i) __attribute__((always_inline))->uint32_t {
    bool slabs = false;
    if (!four) {
      const uint32_t code = classify(i, slabs);
      return count(i, code, slabs);
    }
#ifdef DEPAL_EVIDENCE_AVX
    if ((codes[i] & ~kMarkMask) != tag) {
      const size_t i0 = i & ~size_t{3};
      if (i0 + 4 <= n) {
        uint32_t four_codes[4];
        classify4_avx(batch, points + i0, length + i0, four_codes);
        for (size_t j = 0; j < 4; ++j) codes[i0 + j] = tag | four_codes[j];
      } else {
        codes[i] = tag | classify(i, slabs);
      }
    }
#endif
    const uint32_t code = codes[i] & kMarkMask;
    return count(i, code, code != kCodeNone);
  };
  // The pixel's mark bits in this measurement (0: not in the region); each pixel is counted
  // once per measurement.
  auto mark = [&](int i) __attribute__((always_inline)) {
    uint32_t v = state[i];
    if ((v & ~kMarkMask) != tag) state[i] = v = tag | first_visit(static_cast<size_t>(i));
    return v & kMarkMask;
  };
  auto in_region = [&](int row, int col) __attribute__((always_inline)) {
    return mark(row * w + col) != 0;
  };
  // Whether the ray to q crosses the grasp face's plane beyond p along `outward` (in-plane).
  auto passes_outward = [&](const Vec3& q, const Vec3& p, const Vec3& outward) {
    const auto at = crossing_of_face_plane(central ? rays.point : rays.origin_for(q), q, ff);
    return at && (*at - p).dot(outward) > 0.0;
  };
  // Only for pixels classified in this measurement.
  auto filled = [&](int row, int col) __attribute__((always_inline)) {
    return (state[row * w + col] & kFilledMark) != 0;
  };

  // The fill's seeds, each with the row and the column span it was found from (that span is filled
  // when the seed is taken, so the scan back into it is skipped: it would find nothing and
  // classify nothing): four ints per seed in ws.queue.
  auto push = [&](int seed, int from_row, int from_c0, int from_c1) {
    ws.queue.insert(ws.queue.end(), {seed, from_row, from_c0, from_c1});
  };
  // Seeds: region pixels near the seed position.
  ws.queue.clear();
  ws.face_pixels.clear();
  const int sc = static_cast<int>(std::lround(seed_pixel.x())),
            sr = static_cast<int>(std::lround(seed_pixel.y()));
  for (int r = std::max(0, sr - config.seed_window_px);
       r <= std::min(h - 1, sr + config.seed_window_px); ++r)
    for (int col = std::max(0, sc - config.seed_window_px);
         col <= std::min(w - 1, sc + config.seed_window_px); ++col)
      if (in_region(r, col)) push(r * w + col, -1, 0, -1);
  ev.seeded = !ws.queue.empty();
  ev.row_min = h;
  ev.col_min = w;
  // Flood fill over the region (4-connected), by row spans: each seed's run of region pixels
  // along its row is filled, the rows above and below it give the next seeds.
  int filled_pixels = 0;
  while (!ws.queue.empty() && filled_pixels < config.max_region_pixels) {
    const size_t top = ws.queue.size() - 4;
    const int seed = ws.queue[top], from_row = ws.queue[top + 1], from_c0 = ws.queue[top + 2],
              from_c1 = ws.queue[top + 3];
    ws.queue.resize(top);
    const int r = seed / w;
    if (filled(r, seed % w)) continue;
    int c0 = seed % w, c1 = c0;
    while (c0 > 0 && in_region(r, c0 - 1)) --c0;
    while (c1 + 1 < w && in_region(r, c1 + 1)) ++c1;
    for (int col = c0; col <= c1; ++col) state[r * w + col] |= kFilledMark;
    filled_pixels += c1 - c0 + 1;
    ev.row_min = std::min(ev.row_min, r);
    ev.row_max = std::max(ev.row_max, r);
    ev.col_min = std::min(ev.col_min, c0);
    ev.col_max = std::max(ev.col_max, c1);
    for (const int rr : {r - 1, r + 1}) {
      if (rr < 0 || rr >= h) continue;
      bool run = false;  // inside a run of region pixels that has a seed
      for (int col = c0; col <= c1; ++col) {
        if (rr == from_row && col >= from_c0 && col <= from_c1) {
          col = from_c1;  // filled: no seed there
          run = false;
          continue;
        }
        const bool in = in_region(rr, col) && !filled(rr, col);
        if (in && !run) push(rr * w + col, r, c0, c1);
        run = in;
      }
    }
  }
  if (ev.row_max < ev.row_min) ev.row_min = 0, ev.col_min = 0;
  ev.region_pixels = region;
  ev.support = support;
  ev.on_top = on_top;
  ev.contradictions = contradictions;
  ev.slab_pixels = slab_pixels;
  ev.face_points = static_cast<int>(ws.face_pixels.size());

  // The tests that refuse before the sides (recognition's order), each as soon as measured.
  if (limits && (!ev.seeded || limits->contradicted(ev))) {
    ev.complete = false;
    return ev;
  }

  // Grasp face: coverage grid, plane fit, sides backed by a height step just outside.
  const double cell = config.coverage_cell_mm;
  const int nu = std::max(1, static_cast<int>(std::ceil(2.0 * ff.half.x() / cell)));
  const int nv = std::max(1, static_cast<int>(std::ceil(2.0 * ff.half.y() / cell)));
  ws.cells.assign(static_cast<size_t>(nu * nv), 0);
  ws.points.clear();
  auto face_uv = [&](const Vec3& p) {
    const Vec3 d = p - ff.centre;
    return Vec2(d.dot(ff.u), d.dot(ff.v));
  };
  for (int idx : ws.face_pixels) {
    const Vec3& p = cloud.points_mm[static_cast<size_t>(idx)];
    ws.points.push_back(p);
    const Vec2 uv = face_uv(p);
    const int cu = std::clamp(static_cast<int>((uv.x() + ff.half.x()) / cell), 0, nu - 1);
    const int cv = std::clamp(static_cast<int>((uv.y() + ff.half.y()) / cell), 0, nv - 1);
    ws.cells[static_cast<size_t>(cv * nu + cu)] = 1;
  }
  int covered = 0;
  for (char x : ws.cells) covered += x;
  ev.coverage = static_cast<double>(covered) / (nu * nv);
  if (limits && limits->uncovered(ev)) {
    ev.complete = false;
    return ev;
  }
  ev.face_plane = fit_plane(ws.points);
  if (limits && limits->not_planar(ev, ff.normal)) {
    ev.complete = false;
    return ev;
  }

  // Heights across a side are taken from the fitted face plane, not from the side pixel: two
  // pixels of one flat face differ by more than side_step_mm often enough in range noise
  // (sigma ~5 mm each) to back a side that lies inside a face (a hypothesis shifted along it).
  auto height_of = [&](const Vec3& q, const Vec3& p) {
    if (!ev.face_plane) return (q - p).dot(ff.normal);
    const double d = ev.face_plane->signed_distance(q);
    return ev.face_plane->normal.dot(ff.normal) >= 0.0 ? d : -d;
  };
  // A band of no-return pixels explained by a gap beyond the side (no_return_incidence_deg):
  // q is the first pixel past the band, level with the face or lower, k pixels from the face
  // pixel p.
  const double graze_cos = config.no_return_incidence_deg > 0.0
                               ? std::cos(deg2rad(config.no_return_incidence_deg))
                               : 0.0;
  const double face_noise = ev.face_plane ? 3.0 * ev.face_plane->rms : 0.0;
  const double box_height = box.size_mm[ff.axis];
  auto gap_explains = [&](const Vec3& q, const Vec3& p, const Vec3& outward, double dz, int k) {
    if (dz > face_noise) return false;  // a riser: the face may continue under it
    const Vec3 d = (q - (central ? rays.point : rays.origin_for(q))).normalized();
    const double across = std::abs(d.dot(outward));
    if (across >= graze_cos) return false;  // the gap's walls would have returned
    const double tan_across = across / std::max(std::abs(d.dot(ff.normal)), 1e-9);
    // The walk crosses the band, not along it: within 45 deg of across (one of the four image
    // directions always is). The face ends within a pixel pitch past p, the neighbour starts
    // within one before q.
    const Vec3 pq = q - p;
    const double in_plane = (pq - pq.dot(ff.normal) * ff.normal).norm();
    const double width = pq.dot(outward);
    if (width < in_plane * std::sqrt(0.5)) return false;
    return width - 2.0 * in_plane / k < box_height * tan_across;
  };
  const double bin = config.side_bin_mm;
  const int bins_u = std::max(1, static_cast<int>(std::ceil(2.0 * ff.half.x() / bin)));
  const int bins_v = std::max(1, static_cast<int>(std::ceil(2.0 * ff.half.y() / bin)));
  std::array<std::vector<char>, 4> side_bins;
  for (int sd = 0; sd < 4; ++sd)
    side_bins[static_cast<size_t>(sd)].assign(static_cast<size_t>(sd < 2 ? bins_v : bins_u), 0);
  for (int idx : ws.face_pixels) {
    const Vec3& p = cloud.points_mm[static_cast<size_t>(idx)];
    const Vec2 uv = face_uv(p);
    for (int sd = 0; sd < 4; ++sd) {
      const double sign = (sd & 1) ? 1.0 : -1.0;
      const double coord = sd < 2 ? uv.x() : uv.y();
      const double lim = sd < 2 ? ff.half.x() : ff.half.y();
      const double out = sign * coord - lim;  // > 0 outside the side
      if (out < -config.side_band_mm || out > config.side_outward_mm) continue;
      const Vec3 outward = sign * (sd < 2 ? ff.u : ff.v);
      // The first valid pixel outward (in any image direction) that is not on the face must
      // step in height; one non-face pixel with a small step (a mixed pixel at the edge) may
      // come first. A riser must lie just beyond the side: over the face it is an occluder on
      // it, farther out it may be the edge of an occlusion shadow hiding the rest of the face.
      // The position of a lower surface's pixel is not used: oblique rays land far beyond the
      // edge. With side_descent_px, no-return pixels (a side face at grazing incidence) and
      // pixels below the face that lie at the side (the box's own side face seen obliquely)
      // are passed on the way to the step.
      bool step = false;
      const int r = idx / w, col = idx % w;
      const int dirs[4][2] = {{0, -1}, {0, 1}, {-1, 0}, {1, 0}};
      for (const auto& dd : dirs) {
        bool skipped = false;
        int passed = 0;  // pixels passed under side_descent_px (each extends the search by one)
        int no_return = 0;
        for (int k = 1; k <= config.side_search_px + std::min(passed, config.side_descent_px);
             ++k) {
          const int rr = r + k * dd[0], cc = col + k * dd[1];
          if (rr < 0 || cc < 0 || rr >= h || cc >= w) break;
          const int qi = rr * w + cc;
          const Vec3& q = cloud.points_mm[static_cast<size_t>(qi)];
          if (!OrganizedCloud::valid(q)) {
            ++passed;
            ++no_return;
            continue;
          }
          // A face pixel ends the search (checked first: it is the common case, and cheaper).
          if ((state[qi] & ~kMarkMask) == tag && (state[qi] & kFaceMark)) break;
          // Outward is where q's ray crosses the face plane, not where q lies: a lower surface
          // seen past the side lies "inward" of it along a tilted face's axis (its depth times
          // the tilt's sine), and an oblique ray (a scanner's fan) lands it anywhere beyond.
          if (!passes_outward(q, p, outward)) break;
          const double dz = height_of(q, p);
          const Vec3 dqc = q - ff.centre;
          const double q_out = sign * (sd < 2 ? dqc.dot(ff.u) : dqc.dot(ff.v)) - lim;
          if (std::abs(dz) <= config.side_step_mm) {
            if (config.side_descent_px > 0 && dz < 0.0 && q_out <= config.side_outward_mm) {
              ++passed;
              continue;
            }
            if (graze_cos > 0.0 && no_return > 0 && gap_explains(q, p, outward, dz, k)) {
              step = true;
              break;
            }
            // The face (or its plane) continues beyond the side: farther out than the pose
            // uncertainty, or for more than one (mixed) pixel.
            if (skipped || q_out > config.side_outward_mm) break;
            skipped = true;
            continue;
          }
          step = dz < 0.0 || (config.risers_count && q_out > -config.side_outward_mm &&
                              q_out <= config.riser_beyond_mm);
          break;
        }
        if (step) break;
      }
      if (!step) continue;
      ev.side_points[static_cast<size_t>(sd)].push_back(uv);
      const double along = sd < 2 ? uv.y() + ff.half.y() : uv.x() + ff.half.x();
      auto& sb = side_bins[static_cast<size_t>(sd)];
      sb[static_cast<size_t>(
          std::clamp(static_cast<int>(along / bin), 0, static_cast<int>(sb.size()) - 1))] = 1;
    }
  }
  for (int sd = 0; sd < 4; ++sd) {
    const auto& sb = side_bins[static_cast<size_t>(sd)];
    int hit = 0;
    for (char x : sb) hit += x;
    ev.side_support[static_cast<size_t>(sd)] =
        static_cast<double>(hit) / static_cast<double>(sb.size());
  }
  return ev;
}

std::array<std::vector<Vec2>, 4> side_profiles(const OrganizedCloud& cloud, const FaceFrame& face,
                                               const BoxEvidence& evidence, double inside_mm,
                                               double outside_mm, int window_px,
                                               const SensorRays* rays, double level_step_mm,
                                               std::array<std::vector<Vec3>, 4>* points) {
  std::array<std::vector<Vec2>, 4> out;
  auto add = [&](size_t side, double offset, double depth, const Vec3& p) {
    out[side].emplace_back(offset, depth);
    if (points) (*points)[side].push_back(p);
  };
  if (evidence.row_max < evidence.row_min) return out;
  const int r0 = std::max(0, evidence.row_min - window_px);
  const int r1 = std::min(cloud.height - 1, evidence.row_max + window_px);
  const int c0 = std::max(0, evidence.col_min - window_px);
  const int c1 = std::min(cloud.width - 1, evidence.col_max + window_px);
  auto depth_of = [&](const Vec3& q) { return -(q - face.centre).dot(face.normal); };
  // Both row neighbours on a surface parallel to the face with the pixel.
  auto level = [&](int r, int col, double depth) {
    for (const int c : {col - 1, col + 1}) {
      if (c < 0 || c >= cloud.width) return false;
      const Vec3& q = cloud.at(r, c);
      if (!OrganizedCloud::valid(q) || std::abs(depth_of(q) - depth) > level_step_mm) return false;
    }
    return true;
  };
  for (int r = r0; r <= r1; ++r)
    for (int col = c0; col <= c1; ++col) {
      const Vec3& p = cloud.at(r, col);
      if (!OrganizedCloud::valid(p)) continue;
      const Vec3 d = p - face.centre;
      const double depth = -d.dot(face.normal);
      if (level_step_mm > 0.0 && !level(r, col, depth)) continue;
      Vec3 at = d;
      if (rays) {
        const auto crossing = crossing_of_face_plane(rays->origin_for(p), p, face);
        if (!crossing) continue;
        at = *crossing - face.centre;
      }
      const double u = at.dot(face.u), v = at.dot(face.v);
      const double ou = std::abs(u) - face.half.x(), ov = std::abs(v) - face.half.y();
      // Within the side's extent (pixels near a corner inside the face count for both sides).
      if (ov <= 0.0 && ou >= -inside_mm && ou <= outside_mm) add(u < 0.0 ? 0 : 1, ou, depth, p);
      if (ou <= 0.0 && ov >= -inside_mm && ov <= outside_mm) add(v < 0.0 ? 2 : 3, ov, depth, p);
    }
  return out;
}

HiddenSide hidden_side(const OrganizedCloud& cloud, const FaceFrame& face,
                       const BoxEvidence& evidence, int side, const SensorRays& rays,
                       const HiddenSideConfig& config) {
  HiddenSide out;
  const double along_len = side_length(face, side, config);
  if (evidence.row_max < evidence.row_min || along_len <= 0.0) return out;
  out.bins = std::max(1, static_cast<int>(std::ceil(along_len / config.bin_mm)));
  // Per bin: (offset outside the side, class) of every crossing.
  std::vector<std::vector<std::pair<double, Crossing>>> bins(static_cast<size_t>(out.bins));
  std::vector<double> past;  // offsets of clear looks past the plane beyond the side
  each_side_crossing(
      cloud, face, evidence, side, rays, config, config.inside_mm, config.reach_mm,
      [&](double o, double a, Crossing cls, double depth, const Vec3&, const Vec3&) {
        ++(cls == Crossing::kFace       ? out.face_samples
           : cls == Crossing::kOccluder ? out.occluder_samples
                                        : out.behind_samples);
        if (cls == Crossing::kBehind && o > config.outward_mm && depth >= config.open_depth_mm)
          past.push_back(o);
        bins[std::min(static_cast<size_t>(a / config.bin_mm), bins.size() - 1)].emplace_back(o,
                                                                                             cls);
      });
  // A mixed or noisy pixel may land behind the plane anywhere: the face ends before the
  // open_samples-th look past it.
  if (static_cast<int>(past.size()) >= config.open_samples) {
    std::nth_element(past.begin(), past.begin() + (config.open_samples - 1), past.end());
    out.open_until_mm = past[static_cast<size_t>(config.open_samples - 1)];
  }
  const double limit = config.outward_mm + config.gap_mm;
  for (auto& bin : bins) {
    std::sort(bin.begin(), bin.end());
    // The face's end in this bin: its farthest sample up to the side's pose uncertainty.
    double face_end = -config.inside_mm;
    bool seen = false;
    for (const auto& [o, cls] : bin)
      if (cls == Crossing::kFace && o <= config.outward_mm) face_end = o, seen = true;
    // What follows it up to the side and gap_mm beyond.
    bool occluded = true, continues = false, looks_past = false;
    double last = face_end;
    std::optional<Crossing> first;
    for (const auto& [o, cls] : bin) {
      if (o <= face_end || o > limit) continue;
      if (!first) first = cls;
      if (cls == Crossing::kFace) continues = true;
      if (cls == Crossing::kBehind && o <= config.outward_mm) occluded = false, looks_past = true;
      if (cls == Crossing::kOccluder) {
        if ((seen || last > face_end) && o - last > config.gap_mm) occluded = false;
        last = o;
      }
    }
    // A look past the plane after an occluder's crossings but within the side's pose
    // uncertainty (the edge of the occluder's shadow at the side), the face seen up to the band:
    // the face ends between its last sample and that look.
    if (first == Crossing::kOccluder && looks_past && !continues && seen &&
        face_end >= -config.band_mm) {
      ++out.edge_bins, out.face_end_mm = std::max(out.face_end_mm, face_end);
      continue;
    }
    if (first == Crossing::kBehind) {
      // A look past the plane right after the face: the face ends there.
      if (!seen) continue;
      if (face_end >= -config.band_mm)
        ++out.edge_bins, out.face_end_mm = std::max(out.face_end_mm, face_end);
      else
        ++out.short_bins;
      continue;
    }
    if (first != Crossing::kOccluder || continues || !occluded || last < -config.band_mm) continue;
    if (!seen && bin.front().first > -config.inside_mm + config.gap_mm) continue;
    ++out.hidden_bins;
    out.face_end_mm = std::max(out.face_end_mm, face_end);
  }
  out.hidden = out.short_bins == 0 && out.hidden_bins > 0 &&
               out.hidden_bins + out.edge_bins >= config.min_fraction * out.bins;
  return out;
}

std::optional<double> side_offset(const OrganizedCloud& cloud, const FaceFrame& face,
                                  const BoxEvidence& evidence, int side, const SensorRays& rays,
                                  const HiddenSideConfig& config, double range_mm,
                                  int min_samples) {
  if (evidence.row_max < evidence.row_min || side_length(face, side, config) <= 0.0)
    return std::nullopt;
  // (offset, +1 face sample / -1 look past the plane); occluders say nothing about the edge.
  std::vector<std::pair<double, int>> samples;
  int faces = 0;
  each_side_crossing(cloud, face, evidence, side, rays, config, range_mm, range_mm,
                     [&](double o, double, Crossing cls, double, const Vec3&, const Vec3&) {
                       if (cls == Crossing::kOccluder) return;
                       samples.emplace_back(o, cls == Crossing::kFace ? 1 : -1);
                       faces += cls == Crossing::kFace;
                     });
  if (faces < min_samples || static_cast<int>(samples.size()) - faces < min_samples)
    return std::nullopt;
  std::sort(samples.begin(), samples.end());
  // Violations of an edge at s: face samples beyond s, looks past the plane before it. Below
  // every sample all face samples violate; each sample passed changes the count by one.
  int violations = faces, best = faces;
  double best_lo = -range_mm, best_hi = samples.front().first;
  for (size_t i = 0; i < samples.size(); ++i) {
    violations -= samples[i].second;
    const double hi = i + 1 < samples.size() ? samples[i + 1].first : range_mm;
    if (violations < best) {
      best = violations;
      best_lo = samples[i].first, best_hi = hi;
    } else if (violations == best) {
      best_hi = hi;
    }
  }
  return 0.5 * (best_lo + best_hi);
}

std::vector<WallBin> wall_extent(const OrganizedCloud& cloud, const OrientedBox& box,
                                 const BoxEvidence& evidence, int side, const SensorRays& rays,
                                 const WallConfig& config) {
  const FaceFrame top = face_frame(box, evidence.grasp_face);
  const int wall_axis = side < 2 ? top.a : top.b;
  const FaceFrame wall = face_frame(box, 2 * wall_axis + (side & 1));
  // The wall's side along the grasp face's edge.
  const int edge = (wall.a == top.axis ? 0 : 2) + (top.sign > 0.0 ? 1 : 0);
  HiddenSideConfig c;
  c.face_tolerance_mm = config.on_wall_mm;
  c.occluder_mm = config.on_wall_mm;
  c.behind_mm = config.behind_mm;
  c.bin_mm = config.bin_mm;
  c.corner_margin_mm = config.corner_margin_mm;
  c.window_px = config.window_px;
  const double along_len = side_length(wall, edge, c);
  std::vector<WallBin> bins;
  const Vec3 to_sensor = rays.origin_for(wall.centre) - wall.centre;
  if (evidence.row_max < evidence.row_min || along_len <= 0.0 ||
      to_sensor.dot(wall.normal) < std::sin(deg2rad(config.min_view_deg)) * to_sensor.norm())
    return bins;
  bins.resize(static_cast<size_t>(std::max(1, static_cast<int>(std::ceil(along_len / c.bin_mm)))));
  std::vector<std::vector<double>> on_wall(bins.size()), behind(bins.size());
  const Vec3 top_edge = top.centre + (wall.centre - box.centre());  // a point on the top edge
  each_side_crossing(
      cloud, wall, evidence, edge, rays, c, box.size_mm[top.axis] + config.below_mm, 0.0,
      [&](double o, double a, Crossing cls, double, const Vec3& p, const Vec3& ray) {
        const size_t i = std::min(static_cast<size_t>(a / c.bin_mm), bins.size() - 1);
        if (cls == Crossing::kFace) {
          // Its own depth: along a ray grazing the wall the range noise moves it along the wall.
          on_wall[i].push_back(-(p - top_edge).dot(top.normal));
        } else if (cls == Crossing::kBehind) {
          // Where it crossed, moved down by what a wall side_error_mm farther in would change.
          const double sin_view = std::abs(ray.dot(wall.normal)) / ray.norm();
          const double cot = std::sqrt(std::max(0.0, 1.0 - sin_view * sin_view)) / sin_view;
          behind[i].push_back(-o + config.side_error_mm * cot);
        }
      });
  for (size_t i = 0; i < bins.size(); ++i) {
    // The wall followed down from its top edge, sample by sample (a floor meeting its plane far
    // below is not the wall).
    std::sort(on_wall[i].begin(), on_wall[i].end());
    WallBin& b = bins[i];
    for (double d : on_wall[i]) {
      if (d - std::max(b.seen_to_mm, 0.0) > config.max_gap_mm) break;
      ++b.wall_samples;
      b.seen_to_mm = d;
    }
    if (b.wall_samples == 0) continue;
    for (double d : behind[i])
      if (d > b.seen_to_mm && (!b.ends_before_mm || d < *b.ends_before_mm)) b.ends_before_mm = d;
  }
  return bins;
}

double joint_dip_mm(double joint_mm, double footprint_mm, double depth_per_mm, double depth_mm) {
  if (joint_mm <= 0.0 || depth_mm <= 0.0) return 0.0;
  // Depth reached by a ray entering at s from the wall it moves toward: min(depth_mm, s k).
  const double s_floor = std::isfinite(depth_per_mm) ? depth_mm / depth_per_mm : 0.0;
  if (!(footprint_mm > 1e-9)) return std::min(depth_mm, joint_mm * depth_per_mm);
  auto integral = [&](double a, double b) {  // of the depth over s in [a, b] within the joint
    a = std::max(a, 0.0), b = std::min(b, joint_mm);
    if (b <= a) return 0.0;
    double sum = 0.0;
    if (a < s_floor) {
      const double m = std::min(b, s_floor);
      sum += 0.5 * depth_per_mm * (m * m - a * a);
    }
    if (b > s_floor) sum += depth_mm * (b - std::max(a, s_floor));
    return sum;
  };
  // Footprints [phase + j F, phase + (j + 1) F); the worst phase of the deepest one.
  constexpr int kPhases = 64;
  const int beams = static_cast<int>(std::ceil(joint_mm / footprint_mm)) + 1;
  double worst = depth_mm;
  for (int i = 0; i < kPhases; ++i) {
    const double phase = -footprint_mm * i / kPhases;
    double deepest = 0.0;
    for (int j = 0; j <= beams; ++j) {
      const double a = phase + j * footprint_mm;
      deepest = std::max(deepest, integral(a, a + footprint_mm) / footprint_mm);
    }
    worst = std::min(worst, deepest);
  }
  return worst;
}

SeamEvidence seam_evidence(const OrganizedCloud& cloud, const FaceFrame& face,
                           const BoxEvidence& evidence, int axis, double offset_mm,
                           const SensorRays& rays, double joint_depth_mm,
                           const SeamConfig& config) {
  SeamEvidence out;
  if (evidence.row_max < evidence.row_min) return out;
  const Vec3& across_dir = axis == 0 ? face.u : face.v;
  const Vec3& along_dir = axis == 0 ? face.v : face.u;
  const double along_lim = (axis == 0 ? face.half.y() : face.half.x()) - config.end_margin_mm;
  // The dip that a joint of min_joint_mm between the crossing pixels prev and p would give.
  auto predicted_dip = [&](const Vec3& prev, const Vec3& p) {
    const auto a0 = crossing_of_face_plane(rays.origin_for(prev), prev, face);
    const Vec3 o = rays.origin_for(p);
    const auto a1 = crossing_of_face_plane(o, p, face);
    if (!a0 || !a1) return 0.0;
    const Vec3 ray = (p - o).normalized();
    const double across = std::abs(ray.dot(across_dir));
    const double slope = across > 1e-12 ? std::abs(ray.dot(face.normal)) / across
                                        : std::numeric_limits<double>::infinity();
    return joint_dip_mm(config.min_joint_mm,
                        config.footprint_beams * std::abs((*a1 - *a0).dot(across_dir)), slope,
                        joint_depth_mm);
  };
  for (int r = evidence.row_min; r <= evidence.row_max; ++r) {
    // The row's pixels in the band, in column order: (column, across, depth below the plane).
    int prev_col = -1;
    double prev_across = 0.0, prev_depth = 0.0;
    bool crossed = false, clean = false, dip = false, decisive = false, hidden = false;
    for (int col = evidence.col_min; col <= evidence.col_max; ++col) {
      const Vec3& p = cloud.at(r, col);
      if (!OrganizedCloud::valid(p)) continue;
      const Vec3 d = p - face.centre;
      const double across = d.dot(across_dir) - offset_mm;
      if (std::abs(across) > config.band_mm || std::abs(d.dot(along_dir)) > along_lim) continue;
      const double depth = -d.dot(face.normal);
      if (depth > config.dip_mm) dip = true;
      if (prev_col >= 0 && !crossed && (prev_across < 0.0) != (across < 0.0)) {
        crossed = true;
        hidden = std::min(depth, prev_depth) < -config.occluder_mm;
        clean = col == prev_col + 1 && std::abs(depth) <= config.tolerance_mm &&
                std::abs(prev_depth) <= config.tolerance_mm;
        decisive = clean &&
                   predicted_dip(cloud.at(r, prev_col), p) >= config.dip_mm + config.dip_margin_mm;
      }
      prev_col = col;
      prev_across = across;
      prev_depth = depth;
    }
    if (!crossed) continue;
    if (hidden) {
      ++out.hidden;
      continue;
    }
    ++out.crossings;
    if (clean && !dip) {
      ++out.clean;
      out.decisive += decisive;
    } else {
      ++out.gaps;
    }
  }
  return out;
}

std::array<std::optional<FaceEdge>, 4> face_edges(std::span<const std::vector<Vec2>> profiles,
                                                  double bin_mm, double height_tolerance_mm) {
  std::array<std::optional<FaceEdge>, 4> out;
  for (size_t sd = 0; sd < profiles.size() && sd < 4; ++sd) {
    const auto& prof = profiles[sd];
    if (prof.empty()) continue;
    double lo = 1e300, hi = -1e300;
    for (const Vec2& q : prof) lo = std::min(lo, q.x()), hi = std::max(hi, q.x());
    const int bins = static_cast<int>(std::floor((hi - lo) / bin_mm)) + 1;
    std::vector<int> at(static_cast<size_t>(bins), 0), below(static_cast<size_t>(bins), 0);
    auto bin_of = [&](const Vec2& q) { return static_cast<size_t>((q.x() - lo) / bin_mm); };
    auto off = [&](const Vec2& q) { return std::abs(q.y()) > height_tolerance_mm; };
    for (const Vec2& q : prof) (off(q) ? below : at)[bin_of(q)] += 1;
    for (int b = 0; b < bins; ++b) {
      if (below[static_cast<size_t>(b)] <= at[static_cast<size_t>(b)]) continue;
      double outer = 1e300;
      for (const Vec2& q : prof)
        if (off(q) && bin_of(q) == static_cast<size_t>(b)) outer = std::min(outer, q.x());
      double inner = -1e300;
      for (const Vec2& q : prof)
        if (!off(q) && q.x() < outer) inner = std::max(inner, q.x());
      out[sd] = FaceEdge{inner > -1e300 ? inner : outer, outer};
      break;
    }
  }
  return out;
}

}  // namespace depal::algo
