#include <gtest/gtest.h>

#include <asio.hpp>
#include <cmath>

#include "depal/interfaces/cola.hpp"
#include "depal/interfaces/scanner_sim.hpp"

namespace depal::io::sick {
namespace {

using Bytes = std::vector<std::uint8_t>;

// A bare CoLa-B peer written with blocking Asio calls (independent of ScannerClient).
struct RawPeer {
  explicit RawPeer(std::uint16_t port) : socket(io) {
    socket.connect(asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  }
  Bytes ask(const std::string& words, const Bytes& args = {}) {
    Bytes p(words.begin(), words.end());
    if (!args.empty()) {
      p.push_back(' ');
      p.insert(p.end(), args.begin(), args.end());
    }
    asio::write(socket, asio::buffer(frame_cola_b(p)));
    return ask_next();
  }
  Bytes ask_next() {
    std::array<std::uint8_t, 8192> buf{};
    while (true) {
      if (auto r = framer.next()) return *r;
      const std::size_t n = socket.read_some(asio::buffer(buf));
      framer.append(std::span(buf).first(n));
    }
  }
  asio::io_context io;
  asio::ip::tcp::socket socket;
  ColaBFramer framer;
};

std::string text(const Bytes& b) {
  return std::string(b.begin(), b.end());
}

TEST(ScannerSim, AnswersTheDialogueAndPolledScans) {
  ScannerSimConfig c = default_layer_scene();
  c.port = 0;
  ScannerSimServer server(c);
  server.start();
  ASSERT_NE(server.port(), 0);
  RawPeer peer(server.port());
  EXPECT_EQ(peer.ask("sMN SetAccessMode", {0x03, 0xF4, 0x72, 0x47, 0x44}),
            Bytes({'s', 'A', 'N', ' ', 'S', 'e', 't', 'A', 'c', 'c', 'e', 's', 's', 'M', 'o', 'd',
                   'e', ' ', 1}));
  EXPECT_EQ(peer.ask("sMN SetAccessMode", {0x03, 0, 0, 0, 0}).back(), 0);  // wrong hash
  EXPECT_EQ(text(peer.ask("sMN LMCstartmeas")), std::string("sAN LMCstartmeas \0", 18));
  EXPECT_EQ(text(peer.ask("sMN Run")), "sAN Run \x01");
  EXPECT_EQ(text(peer.ask("sXX Nonsense")).substr(0, 3), "sFA");

  const Bytes polled = peer.ask("sRN LMDscandata");
  const auto head = split_telegram(polled);
  ASSERT_TRUE(head.has_value());
  EXPECT_EQ(head->type, "sRA");
  const auto scan = parse_lmd_fields_b(head->fields);
  ASSERT_TRUE(scan.has_value());
  ASSERT_EQ(scan->channels16.size(), 1u);
  EXPECT_EQ(scan->channels16[0].values.size(), 401u);
  EXPECT_EQ(scan->channels16[0].start_angle, -500000);
  EXPECT_EQ(scan->channels16[0].angular_step, 2500);
  // Beam 160 (-10 deg) meets the front face of the left front box, 990 mm ahead: 1005 mm.
  const PolarScan p = to_polar_scan(*scan);
  EXPECT_NEAR(p.beams[160].range_mm, 990.0 / std::cos(deg2rad(10.0)), 20.0);

  EXPECT_EQ(text(peer.ask("sEN LMDscandata", {1})), "sEA LMDscandata \x01");
  // Streamed scans may arrive before the reply to the stop request.
  int streamed = 0;
  for (Bytes r = peer.ask("sEN LMDscandata", {0}); text(r) != std::string("sEA LMDscandata \0", 17);
       r = peer.ask_next()) {
    const auto h = split_telegram(r);
    ASSERT_TRUE(h && h->type == "sSN" && h->is_scan_data()) << text(r).substr(0, 20);
    ++streamed;
  }
  server.stop();
  EXPECT_EQ(server.stats().commands.load(), 8);
  EXPECT_EQ(server.stats().scans_sent.load(), streamed);
}

TEST(ScannerSim, RejectsABadBindAddress) {
  ScannerSimConfig c;
  c.host = "not-an-address";
  ScannerSimServer server(c);
  EXPECT_THROW(server.start(), std::runtime_error);
}

}  // namespace
}  // namespace depal::io::sick
