#include "depal/interfaces/pcap_json.hpp"

#include <charconv>
#include <nlohmann/json.hpp>

#include "depal/interfaces/error.hpp"

namespace depal::io::sick {

PcapJsonPayloads parse_pcap_json(std::string_view json_text, const std::string& name) {
  const nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) throw InputError(name, 0, "not valid JSON");
  if (!doc.is_array()) throw InputError(name, 0, "expected a JSON array of captured packets");
  PcapJsonPayloads out;
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const nlohmann::json* p = &doc[i];
    for (const char* key : {"_source", "layers", "tcp", "tcp.payload"}) {
      if (!p->is_object() || !p->contains(key)) {
        p = nullptr;
        break;
      }
      p = &(*p)[key];
    }
    if (!p || !p->is_string()) {
      ++out.skipped;
      continue;
    }
    const std::string& hex = p->get_ref<const std::string&>();
    for (std::size_t at = 0; at < hex.size(); at += 3) {
      unsigned v = 0;
      const char* end = hex.data() + std::min(hex.size(), at + 2);
      const auto [ptr, ec] = std::from_chars(hex.data() + at, end, v, 16);
      if (ec != std::errc() || ptr != end || end - (hex.data() + at) != 2 ||
          (at + 2 < hex.size() && hex[at + 2] != ':'))
        throw InputError(name, 0,
                         "packet " + std::to_string(i) +
                             ": tcp.payload is not colon-separated hex at " + "character " +
                             std::to_string(at));
      out.bytes.push_back(static_cast<std::uint8_t>(v));
    }
    ++out.packets;
  }
  return out;
}

}  // namespace depal::io::sick
