#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>

#include "depal/interfaces/lms2xx.hpp"
#include "depal/sim/lms_scanner.hpp"

namespace depal::io::sick {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes frame_of(const Lms2xxScan& s) {
  return lms2xx_frame(s.address, encode_lms2xx_b0(s));
}

TEST(Lms2xx, Crc16MatchesTheTelegramListingExamples) {
  // "Request measured values" and "switch to continuous output" / "stop" as documented.
  EXPECT_EQ(lms2xx_crc16(Bytes{0x02, 0x00, 0x02, 0x00, 0x30, 0x01}), 0x1831);
  EXPECT_EQ(lms2xx_crc16(Bytes{0x02, 0x00, 0x02, 0x00, 0x20, 0x24}), 0x0834);
  EXPECT_EQ(lms2xx_crc16(Bytes{0x02, 0x00, 0x02, 0x00, 0x20, 0x25}), 0x0835);
  EXPECT_EQ(lms2xx_frame(0x00, Bytes{0x20, 0x24}),
            (Bytes{0x02, 0x00, 0x02, 0x00, 0x20, 0x24, 0x34, 0x08}));
}

// Ground truth from the simulator: an LMS200 (paper 001 config) in front of a box; the scan
// travels as a B0 telegram in mm mode and comes back beam for beam.
TEST(Lms2xx, SimulatedLms200ScanRoundTripsThroughB0) {
  sim::Scene scene;
  sim::SceneBox b;
  b.box.T_world_box.translation() = Vec3(1500, 0, 500);
  b.box.size_mm = Vec3(400, 2000, 1000);
  scene.boxes.push_back(b);
  Iso3 T_world_sensor = Iso3::Identity();
  T_world_sensor.translation() = Vec3(0, 0, 500);
  sim::LmsScanner lms(sim::LmsConfig::lms200_paper());
  const PolarScan truth = lms.scan(scene, T_world_sensor);
  ASSERT_EQ(truth.beams.size(), 401u);

  Lms2xxScan s;
  s.unit_code = 1;
  s.status = 0x10;
  int valid = 0;
  for (const Beam& beam : truth.beams) {
    s.values.push_back(beam.valid() ? static_cast<std::uint16_t>(std::lround(beam.range_mm))
                                    : 8191);
    valid += beam.valid();
  }
  ASSERT_GT(valid, 300);
  const Lms2xxDecodeResult r = decode_lms2xx(frame_of(s));
  ASSERT_EQ(r.scans.size(), 1u);
  EXPECT_EQ(r.scans[0].status, 0x10);
  const PolarScan back = to_polar_scan(r.scans[0]);
  ASSERT_EQ(back.beams.size(), truth.beams.size());
  for (std::size_t i = 0; i < back.beams.size(); ++i) {
    EXPECT_NEAR(back.beams[i].angle_rad, truth.beams[i].angle_rad, 1e-12) << i;
    ASSERT_EQ(back.beams[i].valid(), truth.beams[i].valid()) << i;
    if (truth.beams[i].valid()) {
      EXPECT_NEAR(back.beams[i].range_mm, truth.beams[i].range_mm, 0.5);
    }
  }
}

TEST(Lms2xx, UnitsFlagsErrorCodesPartialScansAndRealTimeIndex) {
  Lms2xxScan s;
  s.unit_code = 0;  // cm
  s.partial_scan_index = 2;
  s.realtime_index = 0x77;
  s.values.assign(181, 100);
  s.values[1] = 100 | 0xE000;  // field A/B/C bits above the 13 distance bits
  s.values[2] = 8191;          // error codes
  s.values[3] = 8183;
  s.values[4] = 8182;  // the largest distance
  s.values[5] = 0;
  const Lms2xxDecodeResult r = decode_lms2xx(frame_of(s));
  ASSERT_EQ(r.scans.size(), 1u);
  const Lms2xxScan& d = r.scans[0];
  EXPECT_EQ(d.partial_scan_index, 2);
  EXPECT_EQ(d.realtime_index, std::optional<std::uint8_t>(0x77));
  EXPECT_EQ(d.values, s.values);
  const PolarScan p = to_polar_scan(d);
  ASSERT_EQ(p.beams.size(), 181u);
  EXPECT_NEAR(rad2deg(p.beams[0].angle_rad), -90.0 + 0.5, 1e-12);  // 180 deg field, shifted
  EXPECT_NEAR(rad2deg(p.beams[180].angle_rad), 90.0 + 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(p.beams[0].range_mm, 1000.0);  // 100 cm
  EXPECT_DOUBLE_EQ(p.beams[1].range_mm, 1000.0);
  EXPECT_FALSE(p.beams[2].valid());
  EXPECT_FALSE(p.beams[3].valid());
  EXPECT_DOUBLE_EQ(p.beams[4].range_mm, 81820.0);
  EXPECT_FALSE(p.beams[5].valid());
  // In the 16-bit (32 m immediate) mode the top bits are distance.
  Lms2xxConfig c;
  c.distance_bits = 16;
  EXPECT_DOUBLE_EQ(to_polar_scan(d, c).beams[1].range_mm, (100 | 0xE000) * 10.0);
  const nlohmann::json h = lms2xx_header_json(d);
  EXPECT_EQ(h.at("unit_mm"), 10.0);
  EXPECT_EQ(h.at("realtime_index"), 0x77);
}

TEST(Lms2xx, AnglesNeedAKnownCountOrAConfig) {
  Lms2xxScan s;
  s.values.assign(50, 1000);
  EXPECT_THROW(to_polar_scan(s), std::invalid_argument);
  Lms2xxConfig c;
  c.start_angle_deg = -10.0;
  c.step_deg = 0.5;
  const PolarScan p = to_polar_scan(s, c);
  EXPECT_NEAR(rad2deg(p.beams[49].angle_rad), -10.0 + 49 * 0.5, 1e-12);
  for (std::size_t n : {101u, 201u, 401u}) {
    s.values.assign(n, 1000);
    EXPECT_NEAR(rad2deg(to_polar_scan(s).beams.back().angle_rad), 50.0, 1e-12) << n;
  }
  c.distance_bits = 12;
  EXPECT_THROW(to_polar_scan(s, c), std::invalid_argument);
}

TEST(Lms2xx, StreamWithAcksOtherRepliesAndDamage) {
  Lms2xxScan s;
  s.values.assign(401, 0x0202);  // data bytes equal to STX must not confuse the framing
  Bytes stream = {0x06, 0x06};   // ACK bytes as the serial line carries them
  const Bytes mode_reply = lms2xx_frame(0x80, Bytes{0xA0, 0x00, 0x10});
  stream.insert(stream.end(), mode_reply.begin(), mode_reply.end());
  for (int k = 0; k < 3; ++k) {
    s.status = static_cast<std::uint8_t>(k);
    const Bytes f = frame_of(s);
    stream.insert(stream.end(), f.begin(), f.end());
  }
  const std::size_t frame_len = frame_of(s).size();
  {
    const Lms2xxDecodeResult r = decode_lms2xx(stream);
    ASSERT_EQ(r.scans.size(), 3u);
    EXPECT_EQ(r.other_telegrams.at(0xA0), 1);
    EXPECT_EQ(r.garbage_bytes, 2u);
    EXPECT_TRUE(r.skipped.empty());
  }
  {  // a flipped bit in the middle frame: skipped, its neighbours intact
    Bytes b = stream;
    b[2 + mode_reply.size() + frame_len + 100] ^= 0x10;
    const Lms2xxDecodeResult r = decode_lms2xx(b);
    ASSERT_EQ(r.scans.size(), 2u);
    EXPECT_EQ(r.scans[0].status, 0);
    EXPECT_EQ(r.scans[1].status, 2);
    ASSERT_EQ(r.skipped.size(), 1u);
    EXPECT_EQ(r.skipped[0].offset, 2 + mode_reply.size() + frame_len);
    EXPECT_NE(r.skipped[0].reason.find("damaged telegram"), std::string::npos);
  }
  {  // truncated at the end
    const Bytes b(stream.begin(), stream.end() - 7);
    const Lms2xxDecodeResult r = decode_lms2xx(b);
    EXPECT_EQ(r.scans.size(), 2u);
    ASSERT_EQ(r.skipped.size(), 1u);
    EXPECT_NE(r.skipped[0].reason.find("truncated"), std::string::npos);
  }
  {  // a well-framed B0 whose count word disagrees with its length
    Bytes payload = encode_lms2xx_b0(s);
    payload[1] = 0x50;
    const Lms2xxDecodeResult r = decode_lms2xx(lms2xx_frame(0x80, payload));
    EXPECT_TRUE(r.scans.empty());
    ASSERT_EQ(r.skipped.size(), 1u);
    EXPECT_NE(r.skipped[0].reason.find("states"), std::string::npos) << r.skipped[0].reason;
  }
}

TEST(Lms2xx, RandomCorruptionNeverCrashes) {
  std::mt19937 rng(9);
  Lms2xxScan s;
  for (int i = 0; i < 361; ++i) s.values.push_back(static_cast<std::uint16_t>(rng() % 8192));
  Bytes good;
  for (int k = 0; k < 4; ++k) {
    const Bytes f = frame_of(s);
    good.insert(good.end(), f.begin(), f.end());
  }
  std::size_t decoded = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Bytes b = good;
    for (int m = 0; m < 1 + trial % 6; ++m) b[rng() % b.size()] = static_cast<std::uint8_t>(rng());
    if (trial % 4 == 0) b.resize(rng() % b.size());
    const Lms2xxDecodeResult r = decode_lms2xx(b);
    EXPECT_LE(r.scans.size(), 4u);
    for (const Lms2xxScan& d : r.scans) EXPECT_EQ(d.values.size(), 361u);
    decoded += r.scans.size();
  }
  EXPECT_GT(decoded, 0u);
}

}  // namespace
}  // namespace depal::io::sick
