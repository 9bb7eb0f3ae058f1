#include "depal/algorithms/model_db.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace depal::algo {

namespace {

Vec3 corner_of(const Vec3& half, int corner) {
  return Vec3((corner & 1) ? half.x() : -half.x(), (corner & 2) ? half.y() : -half.y(),
              (corner & 4) ? half.z() : -half.z());
}

// The LFS at `corner` whose edges run along +/- axes a and b (toward the other corners).
LocalFeatureSet make_lfs(int model, const Vec3& size, int corner, int a, int b) {
  LocalFeatureSet l;
  l.model = model;
  l.corner = corner;
  l.vertex_mm = corner_of(0.5 * size, corner);
  l.dir1 = Vec3::Unit(a) * ((corner >> a) & 1 ? -1.0 : 1.0);
  l.dir2 = Vec3::Unit(b) * ((corner >> b) & 1 ? -1.0 : 1.0);
  l.face_axis = 3 - a - b;
  l.face_size_mm = Vec2(size[a], size[b]);
  l.face_area_mm2 = size[a] * size[b];
  return l;
}

}  // namespace

int ModelDatabase::sphere_match(int model, const Vec3& dir_model, double cos_min) const {
  const auto& s = models[static_cast<size_t>(model)].sphere;
  int best = -1;
  double best_cos = cos_min;
  for (int i = 0; i < 8; ++i) {
    const double c = s[static_cast<size_t>(i)].dot(dir_model);
    if (c >= best_cos) best_cos = c, best = i;
  }
  return best;
}

ModelDatabase build_model_database(std::span<const BoxModel> models) {
  if (models.empty()) throw std::invalid_argument("model database: no models");
  ModelDatabase db;
  std::set<std::string> names;
  for (size_t m = 0; m < models.size(); ++m) {
    const BoxModel& bm = models[m];
    if (!bm.size_mm.allFinite() || (bm.size_mm.array() <= 0.0).any())
      throw std::invalid_argument("model database: model '" + bm.name + "' needs three sizes > 0");
    if (!names.insert(bm.name).second)
      throw std::invalid_argument("model database: duplicate model name '" + bm.name + "'");
    ModelEntry e;
    e.model = bm;
    for (int c = 0; c < 8; ++c) {
      e.corners[static_cast<size_t>(c)] = corner_of(0.5 * bm.size_mm, c);
      e.sphere[static_cast<size_t>(c)] = e.corners[static_cast<size_t>(c)].normalized();
    }
    e.diagonal_mm = bm.size_mm.norm();
    db.largest_diagonal_mm = std::max(db.largest_diagonal_mm, e.diagonal_mm);
    db.models.push_back(e);
    // Two LFSs per face pair (edge a first, or edge b first); the corner is chosen so that
    // dir1 x dir2 points along its third edge, into the box.
    for (int k = 0; k < 3; ++k) {
      const int a = (k + 1) % 3, b = (k + 2) % 3;
      for (const auto& [first, second] : {std::pair{a, b}, std::pair{b, a}}) {
        for (int corner = 0; corner < 8; ++corner) {
          const LocalFeatureSet l =
              make_lfs(static_cast<int>(m), bm.size_mm, corner, first, second);
          const Vec3 third = Vec3::Unit(k) * ((corner >> k) & 1 ? -1.0 : 1.0);
          // One corner per orientation suffices: the box's symmetry maps the others onto it.
          if (l.dir1.cross(l.dir2).dot(third) > 0.5 && ((corner >> first) & 1) == 0) {
            db.lfs.push_back(l);
            break;
          }
        }
      }
    }
  }
  std::stable_sort(db.lfs.begin(), db.lfs.end(),
                   [](const LocalFeatureSet& x, const LocalFeatureSet& y) {
                     return x.face_area_mm2 > y.face_area_mm2;
                   });
  return db;
}

}  // namespace depal::algo
