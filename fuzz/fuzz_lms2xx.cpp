// libFuzzer target: the LMS2xx serial telegram decoder. Any bytes must decode without a crash;
// every measured-value reply decoded is framed again and decodes to the same values.

#include <cstdint>
#include <cstdlib>
#include <span>
#include <stdexcept>

#include "depal/interfaces/lms2xx.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto result = depal::io::sick::decode_lms2xx(std::span<const std::uint8_t>(data, size));
  for (const auto& scan : result.scans) {
    const auto frame =
        depal::io::sick::lms2xx_frame(scan.address, depal::io::sick::encode_lms2xx_b0(scan));
    const auto again = depal::io::sick::decode_lms2xx(frame);
    if (again.scans.size() != 1 || again.scans[0].values != scan.values) std::abort();
    try {
      depal::io::sick::to_polar_scan(scan);
    } catch (const std::invalid_argument&) {
      // documented: a beam count whose angles cannot be derived
    }
  }
  return 0;
}
