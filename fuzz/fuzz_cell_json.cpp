// libFuzzer target: the CELL.json reader. Bad input must end in InputError (never a crash or
// another exception); what was read is written and must read back.

#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "depal/interfaces/cell_json.hpp"
#include "depal/interfaces/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  depal::cell::CellConfig parsed;
  try {
    parsed = depal::io::parse_cell_json(text, "CELL.json");
  } catch (const depal::io::InputError&) {
    return 0;
  }
  depal::io::parse_cell_json(depal::io::format_cell_json(parsed), "rewritten");
  return 0;
}
