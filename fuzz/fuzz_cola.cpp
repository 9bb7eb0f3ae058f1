// libFuzzer target: the SICK CoLa-B and CoLa-A stream decoders and the incremental CoLa-B framer.
// Any bytes must decode without a crash; every scan decoded is encoded and decoded again to one
// scan with the same channels (the parser keeps every field the telegram states).

#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>

#include "depal/interfaces/cola.hpp"

namespace {

void same_channels(const depal::io::sick::LmdScanData& a, const depal::io::sick::LmdScanData& b) {
  if (a.channels16.size() != b.channels16.size() || a.channels8.size() != b.channels8.size())
    std::abort();
  if (a.scan_counter != b.scan_counter || a.telegram_counter != b.telegram_counter) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  for (const auto& scan : depal::io::sick::decode_cola_b(bytes).scans) {
    const auto frame = depal::io::sick::frame_cola_b(depal::io::sick::encode_lmd_payload_b(scan));
    const auto again = depal::io::sick::decode_cola_b(frame);
    if (again.scans.size() != 1) std::abort();
    same_channels(scan, again.scans[0]);
  }
  for (const auto& scan : depal::io::sick::decode_cola_a(bytes).scans) {
    const std::string frame =
        depal::io::sick::frame_cola_a(depal::io::sick::encode_lmd_payload_a(scan));
    const auto again = depal::io::sick::decode_cola_a(std::span<const std::uint8_t>(
        reinterpret_cast<const std::uint8_t*>(frame.data()), frame.size()));
    if (again.scans.size() != 1) std::abort();
    same_channels(scan, again.scans[0]);
  }
  // The socket framer sees the same bytes in pieces.
  depal::io::sick::ColaBFramer framer;
  for (std::size_t i = 0; i < size; i += 7) {
    framer.append(bytes.subspan(i, std::min<std::size_t>(7, size - i)));
    while (const auto payload = framer.next()) depal::io::sick::split_telegram(*payload);
  }
  return 0;
}
