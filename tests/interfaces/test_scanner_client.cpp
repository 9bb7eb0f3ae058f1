#include <gtest/gtest.h>

#include <algorithm>
#include <asio.hpp>
#include <cmath>

#include "depal/interfaces/scanner_client.hpp"
#include "depal/interfaces/scanner_sim.hpp"

namespace depal::io::sick {
namespace {

using namespace std::chrono_literals;

// A simulated scanner on a free loopback port, fast, that stops with the test.
struct SimFixture {
  explicit SimFixture(ScannerSimConfig c) : server((c.port = 0, c.scan_rate_hz = 200.0, c)) {
    server.start();
  }
  ScannerClientConfig client() const {
    ScannerClientConfig c;
    c.port = server.port();
    c.connect_timeout = 1000ms;
    c.reply_timeout = 1000ms;
    c.scan_timeout = 1000ms;
    c.reconnect_delay = 10ms;
    return c;
  }
  ScannerSimServer server;
};

// The message of the ScannerError that connect() throws ("" when it connects).
std::string connect_error(ScannerClient& client) {
  try {
    client.connect();
  } catch (const ScannerError& e) {
    return e.what();
  }
  return "";
}

TEST(ScannerClient, StreamsSimulatedLayerScansOverLoopback) {
  ScannerSimConfig sc = default_layer_scene();
  SimFixture sim(sc);
  ScannerClient client(sim.client());
  client.connect();
  const sim::LmsScanner ideal(sc.lms);
  const PolarScan truth = ideal.scan_ideal(sc.scene, sc.T_world_sensor);
  std::uint16_t last_counter = 0;
  for (int k = 0; k < 20; ++k) {
    const LmdScanData s = client.next_scan();
    if (k > 0) {
      EXPECT_EQ(s.scan_counter, static_cast<std::uint16_t>(last_counter + 1));
    }
    last_counter = s.scan_counter;
    EXPECT_EQ(s.serial_number, sc.serial_number);
    EXPECT_EQ(s.scan_frequency, 20000u);  // 200 Hz
    const PolarScan p = to_polar_scan(s);
    ASSERT_EQ(p.beams.size(), truth.beams.size());
    EXPECT_NEAR(rad2deg(p.beams.front().angle_rad), sc.lms.start_angle_deg, 1e-9);
    // Ranges agree with the noise-free truth within the LMS200 model's quantisation and noise
    // (10 mm steps, 5 mm sigma) except at jump edges (mixed pixels).
    int compared = 0, close = 0;
    for (std::size_t i = 0; i < p.beams.size(); ++i) {
      if (!p.beams[i].valid() || !truth.beams[i].valid()) continue;
      ++compared;
      close += std::abs(p.beams[i].range_mm - truth.beams[i].range_mm) < 30.0;
    }
    EXPECT_GT(compared, 100);  // the 570 mm wide layer spans about 32 deg = 128 beams
    EXPECT_GT(close, compared * 95 / 100);
  }
  EXPECT_EQ(client.stats().connects, 1);
  EXPECT_EQ(client.stats().scans, 20u);
  client.close();
}

TEST(ScannerClient, ReconnectsWhenTheScannerDropsTheLink) {
  ScannerSimConfig sc = default_layer_scene();
  sc.close_after_scans = 4;
  SimFixture sim(sc);
  ScannerClient client(sim.client());
  for (int k = 0; k < 10; ++k) EXPECT_EQ(to_polar_scan(client.next_scan()).beams.size(), 401u);
  EXPECT_GE(client.stats().connects, 3);
  EXPECT_GE(sim.server.stats().connections.load(), 3);
}

TEST(ScannerClient, ReconnectsWhenTheStreamStalls) {
  ScannerSimConfig sc = default_layer_scene();
  sc.stall_after_scans = 3;
  SimFixture sim(sc);
  ScannerClientConfig cc = sim.client();
  cc.scan_timeout = 200ms;
  ScannerClient client(cc);
  for (int k = 0; k < 5; ++k) client.next_scan();
  EXPECT_EQ(client.stats().connects, 2);
  EXPECT_GE(client.stats().timeouts, 1);
}

TEST(ScannerClient, SkipsCorruptedFrames) {
  ScannerSimConfig sc = default_layer_scene();
  sc.corrupt_every = 3;
  SimFixture sim(sc);
  ScannerClient client(sim.client());
  for (int k = 0; k < 8; ++k) EXPECT_EQ(client.next_scan().channels16.at(0).values.size(), 401u);
  EXPECT_GE(client.stats().damaged_frames, 3u);
  EXPECT_EQ(client.stats().connects, 1);
}

TEST(ScannerClient, RefusedLoginFailsAfterTheAttempts) {
  ScannerSimConfig sc = default_layer_scene();
  sc.password_hash = 0x12345678;
  SimFixture sim(sc);
  ScannerClientConfig cc = sim.client();
  cc.max_attempts = 2;
  ScannerClient client(cc);
  EXPECT_NE(connect_error(client).find("SetAccessMode failed"), std::string::npos);
  EXPECT_EQ(client.stats().failed_attempts, 2);
}

TEST(ScannerClient, TimesOutOnASilentPeerAndFailsOnAClosedPort) {
  // A listening socket that never answers: the TCP handshake completes, the dialogue times out.
  asio::io_context io;
  asio::ip::tcp::acceptor silent(io,
                                 asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  ScannerClientConfig cc;
  cc.port = silent.local_endpoint().port();
  cc.reply_timeout = 150ms;
  cc.max_attempts = 2;
  cc.reconnect_delay = 10ms;
  {
    ScannerClient client(cc);
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_THROW(client.connect(), ScannerError);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
    EXPECT_EQ(client.stats().timeouts, 2);
  }
  silent.close();  // now nothing listens there
  ScannerClient client(cc);
  EXPECT_NE(connect_error(client).find("cannot connect"), std::string::npos);
}

}  // namespace
}  // namespace depal::io::sick
