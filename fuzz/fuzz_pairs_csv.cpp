// libFuzzer target: the PAIRS.csv reader. Bad input must end in InputError (never a crash or
// another exception); what was read is written and must read back with the same number of pairs.

#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/pairs_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  depal::io::PointPairs parsed;
  try {
    parsed = [&] {
      std::istringstream in(text);
      return depal::io::parse_pairs_csv(in, "PAIRS.csv");
    }();
  } catch (const depal::io::InputError&) {
    return 0;
  }
  std::ostringstream out;
  depal::io::write_pairs_csv(out, parsed);
  std::istringstream again(out.str());
  if (depal::io::parse_pairs_csv(again, "rewritten").p_sensor.size() != parsed.p_sensor.size())
    std::abort();
  return 0;
}
