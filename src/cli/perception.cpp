#include "perception.hpp"

#include <stdexcept>

namespace depal::cli {

sim::Perception make_perception(const std::string& name,
                                const std::vector<algo::BoxModel>& /*models*/) {
  if (name == "oracle") return sim::Perception::oracle();
  if (name == "real")
    throw std::invalid_argument(
        "--perception real: the 2D corner detector (issue 2) and the 3D box detector (issue 3) "
        "are not in this build yet; use --perception oracle");
  throw std::invalid_argument("--perception must be real or oracle, got '" + name + "'");
}

}  // namespace depal::cli
