#include "depal/interfaces/up_option.hpp"

#include <cmath>
#include <stdexcept>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {

UpOption parse_up_option(std::string_view text) {
  UpOption out;
  if (trim(text) == "auto") {
    out.automatic = true;
    return out;
  }
  const auto fields = split(text, ',');
  const std::string bad =
      "--up: expected 'auto' or X,Y,Z (a non-zero direction), got '" + std::string(text) + "'";
  if (fields.size() != 3) throw std::invalid_argument(bad);
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    const auto d = parse_double(fields[static_cast<size_t>(i)]);
    if (!d || !std::isfinite(*d)) throw std::invalid_argument(bad);
    v[i] = *d;
  }
  if (v.norm() < 1e-9) throw std::invalid_argument(bad);
  out.up = v.normalized();
  return out;
}

UpFrame resolve_up(const OrganizedCloud& cloud, const UpOption& option, const std::string& name,
                   const algo::SupportPlaneConfig& config) {
  UpFrame f;
  if (option.automatic) {
    f.estimate = algo::estimate_support_plane(cloud, config);
    if (!f.estimate->ok)
      throw InputError(
          name, 0,
          "--up auto: no support plane found (" + f.estimate->reason + "); give --up X,Y,Z");
    f.up = f.estimate->up;
  } else {
    f.up = option.up.normalized();
  }
  f.R_zup_cloud = algo::rotation_to_z_up(f.up);
  return f;
}

}  // namespace depal::io
