// libFuzzer target: the MODELS.json reader. Bad input must end in InputError (never a crash or
// another exception); what was read is written and must read back with the same number of models.

#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/models_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<depal::algo::BoxModel> parsed;
  try {
    parsed = depal::io::parse_models_json(text, "MODELS.json");
  } catch (const depal::io::InputError&) {
    return 0;
  }
  const auto back =
      depal::io::parse_models_json(depal::io::format_models_json(parsed), "rewritten");
  if (back.size() != parsed.size()) std::abort();
  return 0;
}
