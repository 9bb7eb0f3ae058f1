#pragma once
// TCP captures as exported by sick_scan_xd's pcap_json_converter (the `.pcapng.json` files of
// its emulator): a JSON array of packets, each `{"_source": {"layers": {"tcp": {"tcp.payload":
// "02:02:02:02:..."}}}}` with the payload as colon-separated hex bytes. Both directions are in
// the file, in capture order.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace depal::io::sick {

struct PcapJsonPayloads {
  std::vector<std::uint8_t> bytes;  ///< every packet's payload, concatenated in capture order
  int packets = 0;                  ///< packets with a payload
  int skipped = 0;                  ///< array entries without a tcp.payload
};

/// Throws InputError (naming `name`) when the text is not such a JSON array or a payload is not
/// colon-separated hex.
PcapJsonPayloads parse_pcap_json(std::string_view json_text, const std::string& name);

}  // namespace depal::io::sick
