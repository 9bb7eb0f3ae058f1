#pragma once
// A box model of the model database (MODELS.json): a named cuboid.

#include <string>

#include "depal/geometry/types.hpp"

namespace depal::algo {

struct BoxModel {
  std::string name;
  Vec3 size_mm = Vec3::Zero();  ///< length >= width >= height is not required; all > 0
};

}  // namespace depal::algo
