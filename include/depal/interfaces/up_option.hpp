#pragma once
// The `--up` option of the 3D commands: the up direction (away from the pallet/table) in the
// cloud's frame, given as "X,Y,Z" or estimated from the dominant support plane with "auto".
// Without the option a cloud's frame is taken to be z-up.

#include <optional>
#include <string>
#include <string_view>

#include "depal/algorithms/support_plane.hpp"

namespace depal::io {

struct UpOption {
  bool automatic = false;
  Vec3 up = Vec3::UnitZ();  ///< unit, cloud frame (when !automatic)
};

/// "auto" or "X,Y,Z" (three finite numbers, not all zero; normalised). Throws
/// std::invalid_argument with the offending text.
UpOption parse_up_option(std::string_view text);

struct UpFrame {
  Vec3 up = Vec3::UnitZ();              ///< unit, cloud frame
  Mat3 R_zup_cloud = Mat3::Identity();  ///< p_zup = R_zup_cloud * p_cloud has z along up
  std::optional<algo::SupportPlaneResult> estimate;  ///< the diagnostics when automatic
};

/// The up direction of a cloud named `name`: the given one, or the estimate; an estimate that
/// fails is an InputError naming the cloud and the reason.
UpFrame resolve_up(const OrganizedCloud& cloud, const UpOption& option, const std::string& name,
                   const algo::SupportPlaneConfig& config = {});

}  // namespace depal::io
