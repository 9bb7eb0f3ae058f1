#include "depal/sim/oracle_perception.hpp"

#include <cmath>
#include <map>

namespace depal::sim {

cell::LayerDetector oracle_layer_detector(const Scene& scene, const SimLineScanner& scanner) {
  return [&scene, &scanner](const PolarScan&) {
    const Iso3 T_ps = scanner.T_pallet_sensor();
    const Vec3 s = T_ps.translation();
    cell::LayerDetection out;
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
          algo::Corner corner;
          corner.position = (T_ps.inverse() * k).head<2>();
          const Vec3 a_sensor = T_ps.linear().transpose() * -ax;
          const Vec3 b_sensor = T_ps.linear().transpose() * -ay;
          corner.side_rad = {std::atan2(a_sensor.y(), a_sensor.x()),
                             std::atan2(b_sensor.y(), b_sensor.x())};
          corner.side_length_mm = {2.0 * h.x(), 2.0 * h.y()};
          corner.magnitude_rad = 0.5 * kPi;
          out.corners.push_back(corner);
        }
    }
    return out;
  };
}

cell::SweepDetector oracle_sweep_detector(const Scene& scene, int min_pixels) {
  return [&scene, min_pixels](const OrganizedCloud& cloud, const cell::SweepView&) {
    std::map<int, int> pixels;
    for (size_t i = 0; i < cloud.label.size(); ++i)
      if (cloud.label[i] > 0 && OrganizedCloud::valid(cloud.points_mm[i]))
        ++pixels[static_cast<int>(cloud.label[i]) - 1];
    std::vector<cell::BoxDetection> out;
    for (const auto& [index, n] : pixels) {
      if (n < min_pixels) continue;
      const SceneBox& b = scene.boxes[static_cast<size_t>(index)];
      cell::BoxDetection d;
      d.T_pallet_box = b.box.T_world_box;
      d.size_mm = b.box.size_mm;
      d.model = b.model;
      d.verified = true;
      d.score = 1.0;
      out.push_back(std::move(d));
    }
    return out;
  };
}

}  // namespace depal::sim
