// libFuzzer target: the SCENE.json reader. Bad input must end in InputError (never a crash or
// another exception); what was read is written and must read back with the same number of boxes.

#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/scene_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  depal::sim::Scene parsed;
  try {
    parsed = depal::io::parse_scene_json(text, "SCENE.json");
  } catch (const depal::io::InputError&) {
    return 0;
  }
  const auto back = depal::io::parse_scene_json(depal::io::format_scene_json(parsed), "rewritten");
  if (back.boxes.size() != parsed.boxes.size()) std::abort();
  return 0;
}
