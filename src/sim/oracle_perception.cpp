#include "depal/sim/oracle_perception.hpp"

#include <cmath>
#include <map>

namespace depal::sim {

cell::LayerDetector oracle_layer_detector(const Scene& scene, const SimLineScanner& scanner,
                                          bool full_sides) {
  return [&scene, &scanner, full_sides](const PolarScan&) {
    const Iso3 T_ps = scanner.T_pallet_sensor();
    const Vec3 s = T_ps.translation();
    std::vector<cell::LayerCorner> out;
    for (size_t i = 0; i < scene.boxes.size(); ++i) {
      const SceneBox& b = scene.boxes[i];
      if (!b.present) continue;
      const Vec3 c = b.box.centre(), h = b.box.half();
      if (std::abs(s.z() - c.z()) > h.z()) continue;  // the scan plane misses the box
      const Mat3 R = b.box.T_world_box.linear();
      for (const int sx : {-1, 1})
        for (const int sy : {-1, 1}) {
          const Vec3 ax = sx * R.col(0), ay = sy * R.col(1);
          Vec3 k = c + h.x() * ax + h.y() * ay;
          k.z() = s.z();
          // A convex corner shows only when both of its faces face the sensor...
          if ((s - k).dot(ax) <= 0.0 || (s - k).dot(ay) <= 0.0) continue;
          // ... and nothing stands between.
          const auto hit = raycast(scene, s, (k - s).normalized(), 1e6);
          if (!hit || hit->what != static_cast<int>(i) || hit->distance_mm < (k - s).norm() - 2.0)
            continue;
          cell::LayerCorner lc;
          lc.p_sensor = (T_ps.inverse() * k).head<2>();
          lc.side_a = (T_ps.linear().transpose() * -ax).head<2>().normalized();
          lc.side_b = (T_ps.linear().transpose() * -ay).head<2>().normalized();
          if (full_sides) {
            lc.seen_a_mm = 2.0 * h.x();
            lc.seen_b_mm = 2.0 * h.y();
          }
          out.push_back(lc);
        }
    }
    return out;
  };
}

cell::SweepDetector oracle_sweep_detector(const Scene& scene, int min_pixels) {
  return [&scene, min_pixels](const OrganizedCloud& cloud) {
    std::map<int, int> pixels;
    for (size_t i = 0; i < cloud.label.size(); ++i)
      if (cloud.label[i] > 0 && OrganizedCloud::valid(cloud.points_mm[i]))
        ++pixels[static_cast<int>(cloud.label[i]) - 1];
    std::vector<cell::BoxDetection> out;
    for (const auto& [index, n] : pixels) {
      if (n < min_pixels) continue;
      const SceneBox& b = scene.boxes[static_cast<size_t>(index)];
      out.push_back({b.box.T_world_box, b.box.size_mm, b.model, true, 1.0});
    }
    return out;
  };
}

}  // namespace depal::sim
