// libFuzzer target: the PCD reader (ascii, binary, binary_compressed). Bad input must end in
// InputError; a cloud that was read is written in every encoding and reads back with the same
// size, and byte for byte in the binary encodings.

#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/pcd.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  depal::io::PcdCloud raw;
  try {
    raw = depal::io::parse_pcd_raw(bytes, "fuzz.pcd");
  } catch (const depal::io::InputError&) {
    return 0;
  }
  // What the raw reader accepts, the converting reader accepts or refuses with InputError.
  try {
    depal::io::parse_pcd(bytes, "fuzz.pcd");
  } catch (const depal::io::InputError&) {
    return 0;
  }
  for (const auto enc : {depal::io::PcdEncoding::ascii, depal::io::PcdEncoding::binary,
                         depal::io::PcdEncoding::binary_compressed}) {
    const auto back = depal::io::parse_pcd_raw(depal::io::format_pcd(raw, enc), "rewritten.pcd");
    if (back.data.size() != raw.data.size()) std::abort();
    if (enc != depal::io::PcdEncoding::ascii && back.data != raw.data) std::abort();
  }
  return 0;
}
