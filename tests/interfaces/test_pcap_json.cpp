#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "depal/interfaces/cola.hpp"
#include "depal/interfaces/error.hpp"
#include "depal/interfaces/pcap_json.hpp"
#include "depal/interfaces/text.hpp"
#include "support/shared_data.hpp"

namespace depal::io::sick {
namespace {

std::string packet(const std::string& hex) {
  std::string p = R"({"_source": {"layers": {"tcp": {"tcp.payload": ")";
  p += hex;
  p += R"("}}}})";
  return p;
}

// A JSON array of the given items (appended piecewise: GCC 12 warns on "literal" + string).
std::string array_of(std::initializer_list<std::string> items) {
  std::string a = "[";
  for (const std::string& i : items) {
    if (a.size() > 1) a += ", ";
    a += i;
  }
  a += "]";
  return a;
}

TEST(PcapJson, ConcatenatesPayloadsInOrder) {
  const std::string doc = array_of({packet("02:02:02:02"), R"({"other": 1})", packet("00:0a:FF")});
  const PcapJsonPayloads p = parse_pcap_json(doc, "cap.json");
  EXPECT_EQ(p.bytes, (std::vector<std::uint8_t>{2, 2, 2, 2, 0, 0x0a, 0xff}));
  EXPECT_EQ(p.packets, 2);
  EXPECT_EQ(p.skipped, 1);
}

TEST(PcapJson, BadInputNamesTheFileAndPacket) {
  const auto error_of = [](const std::string& text) {
    try {
      parse_pcap_json(text, "cap.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of("[1, 2"), "cap.json: not valid JSON");
  EXPECT_EQ(error_of("{}"), "cap.json: expected a JSON array of captured packets");
  EXPECT_NE(error_of(array_of({packet("02:0g")}))
                .find("packet 0: tcp.payload is not colon-separated hex"),
            std::string::npos);
  EXPECT_NE(error_of(array_of({packet("02;03")})).find("not colon-separated"), std::string::npos);
  EXPECT_NE(error_of(array_of({packet("2:03")})).find("not colon-separated"), std::string::npos);
}

// The original JSON capture (both directions) gives exactly the scans of the raw byte capture.
TEST(PcapJson, RealLms111CaptureMatchesTheRawBytes) {
  DEPAL_REQUIRE_SHARED_DATA(dir, "sick_cola");
  const PcapJsonPayloads p =
      parse_pcap_json(read_file((dir / "20210302_lms111.pcapng.json").string()), "lms111.json");
  const ColaDecodeResult from_json = decode_cola_b(p.bytes);
  const std::string raw = read_file((dir / "lms111_from_scanner.cola").string());
  const ColaDecodeResult from_raw =
      decode_cola_b({reinterpret_cast<const std::uint8_t*>(raw.data()), raw.size()});
  ASSERT_EQ(from_json.scans.size(), 175u);
  ASSERT_EQ(from_raw.scans.size(), 175u);
  EXPECT_TRUE(from_json.skipped.empty());
  for (std::size_t k = 0; k < 175; ++k) {
    EXPECT_EQ(lmd_header_json(from_json.scans[k]), lmd_header_json(from_raw.scans[k]));
    EXPECT_EQ(from_json.scans[k].channels16[0].values, from_raw.scans[k].channels16[0].values);
  }
  // The client's side of the dialogue is in the JSON too.
  EXPECT_EQ(from_json.other_telegrams.at("sMN SetAccessMode"), 1);
  EXPECT_EQ(from_json.other_telegrams.at("sEN LMDscandata"), 1);
}

}  // namespace
}  // namespace depal::io::sick
