// libFuzzer target: the SCAN.csv reader. Bad input must end in InputError, never a crash; a scan
// that was read is written and read back with the same number of beams and the same validity.

#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/scan_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  depal::PolarScan scan;
  try {
    scan = depal::io::parse_scan_csv(in, "fuzz.csv");
  } catch (const depal::io::InputError&) {
    return 0;
  }
  std::ostringstream out;
  depal::io::write_scan_csv(out, scan);
  std::istringstream again(out.str());
  const depal::PolarScan back = depal::io::parse_scan_csv(again, "rewritten.csv");
  if (back.beams.size() != scan.beams.size()) std::abort();
  for (size_t i = 0; i < scan.beams.size(); ++i)
    if (back.beams[i].valid() != scan.beams[i].valid()) std::abort();
  return 0;
}
