#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>

#include "depal/interfaces/cola.hpp"
#include "depal/interfaces/text.hpp"
#include "support/shared_data.hpp"

namespace depal::io::sick {
namespace {

using Bytes = std::vector<std::uint8_t>;

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Explicit big-endian byte builder for hand-assembled telegrams (independent of the encoder).
struct Builder {
  Bytes b;
  Builder& text(const std::string& s) {
    b.insert(b.end(), s.begin(), s.end());
    return *this;
  }
  Builder& be(std::uint64_t v, int bytes) {
    for (int i = bytes - 1; i >= 0; --i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    return *this;
  }
  Builder& u8(std::uint8_t v) { return be(v, 1); }
  Builder& u16(std::uint16_t v) { return be(v, 2); }
  Builder& u32(std::uint32_t v) { return be(v, 4); }
  Builder& f32(float v) { return be(std::bit_cast<std::uint32_t>(v), 4); }
};

// ------------------------------------------------------------------------------------------
// The real LMS111 capture.

std::string real_capture() {
  const auto dir = depal::test::shared_data("sick_cola");
  return dir.empty() ? std::string() : read_file((dir / "lms111_from_scanner.cola").string());
}

void expect_real_lms111(const ColaDecodeResult& r) {
  ASSERT_EQ(r.scans.size(), 175u);
  EXPECT_TRUE(r.skipped.empty()) << r.skipped.front().reason;
  int others = 0;
  for (const auto& [name, n] : r.other_telegrams) others += n;
  EXPECT_EQ(others, 228 - 175);  // the start-up dialogue
  EXPECT_EQ(r.other_telegrams.at("sAN SetAccessMode"), 1);
  EXPECT_EQ(r.other_telegrams.at("sEA LMDscandata"), 1);
  int repeats = 0;
  for (std::size_t k = 0; k < r.scans.size(); ++k) {
    const LmdScanData& s = r.scans[k];
    EXPECT_EQ(s.command_type, "sSN");
    EXPECT_EQ(s.version, 1);
    EXPECT_EQ(s.serial_number, 0x0114097Au);
    EXPECT_EQ(s.scan_frequency, 5000u);  // 50 Hz
    ASSERT_EQ(s.channels16.size(), 1u);
    EXPECT_TRUE(s.channels8.empty());
    const LmdChannel& d = s.channels16[0];
    EXPECT_EQ(d.content, "DIST1");
    EXPECT_EQ(d.scale_factor, 1.0f);
    EXPECT_EQ(d.scale_offset, 0.0f);
    EXPECT_EQ(d.start_angle, -450000);
    EXPECT_EQ(d.angular_step, 5000);
    ASSERT_EQ(d.values.size(), 541u);
    ASSERT_TRUE(s.time.has_value());
    EXPECT_FALSE(s.position || s.device_name || s.comment || s.event);
    if (k > 0) {
      const LmdScanData& p = r.scans[k - 1];
      if (s.scan_counter == p.scan_counter) {
        // The capture holds 3 retransmitted copies (TCP): identical in every field and value.
        ++repeats;
        EXPECT_EQ(lmd_header_json(s), lmd_header_json(p));
        EXPECT_EQ(d.values, p.channels16[0].values);
        continue;
      }
      EXPECT_EQ(s.telegram_counter, p.telegram_counter + 1);
      EXPECT_EQ(s.scan_counter, p.scan_counter + 1);
      EXPECT_GT(s.time_since_startup_us, p.time_since_startup_us);
      // 50 Hz: 20 ms between scans (the scanner's clock, +-1 ms).
      EXPECT_NEAR(double(s.time_since_startup_us - p.time_since_startup_us), 20000.0, 1000.0);
    }
  }
  EXPECT_EQ(repeats, 3);
  const LmdScanData& first = r.scans.front();
  EXPECT_EQ(first.telegram_counter, 0xF768);
  EXPECT_EQ(first.scan_counter, 4);
  EXPECT_EQ(first.time_since_startup_us, 0x74287D59u);
  EXPECT_EQ(first.time_of_transmission_us, 0x74288993u);
  EXPECT_EQ(first.measurement_frequency, 360u);
  EXPECT_EQ(first.channels16[0].values[0], 0x5D);
  EXPECT_EQ(first.channels16[0].values[1], 0x50);
  EXPECT_EQ(first.channels16[0].values[540], 0x4D);
  EXPECT_EQ(first.time->year, 1970);
  EXPECT_EQ(first.time->minute, 0x37);
  EXPECT_EQ(first.time->second, 0x22);
  EXPECT_EQ(first.time->microsecond, 0x000D90A8u);
  EXPECT_EQ(r.scans.back().scan_counter, 0xAF);

  const PolarScan scan = to_polar_scan(first);
  ASSERT_EQ(scan.beams.size(), 541u);
  EXPECT_NEAR(rad2deg(scan.beams.front().angle_rad), -45.0, 1e-12);
  EXPECT_NEAR(rad2deg(scan.beams[1].angle_rad), -44.5, 1e-12);
  EXPECT_NEAR(rad2deg(scan.beams.back().angle_rad), 225.0, 1e-12);
  EXPECT_DOUBLE_EQ(scan.beams.front().range_mm, 93.0);
  EXPECT_DOUBLE_EQ(scan.beams.back().range_mm, 77.0);
}

TEST(ColaB, RealLms111CaptureDecodesExactly) {
  const std::string cap = real_capture();
  if (cap.empty()) GTEST_SKIP() << "shared data 'sick_cola' not found";
  const ColaDecodeResult r = decode_cola_b(bytes_of(cap));
  expect_real_lms111(r);
  EXPECT_EQ(r.garbage_bytes, 0u);
  // Every value of every scan as the telegram states it: re-read at the byte offsets.
  for (std::size_t k = 0; k < r.scans.size(); ++k) {
    // frame header 8, "sSN LMDscandata " 16, fields up to the channel count 40, channel header 21
    const std::size_t values_at = r.scan_offsets[k] + 8 + 16 + 40 + 21;
    const auto& v = r.scans[k].channels16[0].values;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const auto hi = static_cast<std::uint8_t>(cap[values_at + 2 * i]);
      const auto lo = static_cast<std::uint8_t>(cap[values_at + 2 * i + 1]);
      ASSERT_EQ(v[i], (hi << 8) | lo) << "scan " << k << " value " << i;
    }
  }
}

// A CoLa-A rendering of one real CoLa-B LMDscandata payload, walking the telegram listing's
// field widths (written for this capture's layout: no encoders, one 16-bit channel, time block).
std::string to_cola_a_text(std::span<const std::uint8_t> p) {
  std::size_t at = 0;
  std::string out;
  const auto take = [&](std::size_t n) {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v = (v << 8) | p[at++];
    char buf[20];
    std::snprintf(buf, sizeof buf, " %llX", static_cast<unsigned long long>(v));
    out += buf;
    return v;
  };
  out = std::string(reinterpret_cast<const char*>(p.data()), 15);  // "sSN LMDscandata"
  at = 16;
  for (std::size_t w : {2, 2, 4, 1, 1, 2, 2, 4, 4, 1, 1, 1, 1, 2, 4, 4}) take(w);
  take(2);  // encoders: 0
  const auto channels = take(2);
  for (std::uint64_t c = 0; c < channels; ++c) {
    out += ' ';
    out.append(reinterpret_cast<const char*>(p.data() + at), 5);
    at += 5;
    for (std::size_t w : {4, 4, 4, 2}) take(w);
    const auto n = take(2);
    for (std::uint64_t i = 0; i < n; ++i) take(2);
  }
  take(2);                              // 8-bit channels: 0
  for (int f = 0; f < 3; ++f) take(2);  // position, name, comment: 0
  if (take(2))
    for (std::size_t w : {2, 1, 1, 1, 1, 1, 4}) take(w);
  take(2);  // event: 0
  EXPECT_EQ(at, p.size());
  return out;
}

TEST(ColaA, RealLms111CaptureAsColaAGivesTheSameNumbers) {
  const std::string cap = real_capture();
  if (cap.empty()) GTEST_SKIP() << "shared data 'sick_cola' not found";
  // Re-frame every CoLa-B frame: scans as CoLa-A text, others as their raw command words.
  std::string text;
  std::size_t pos = 0;
  while (pos < cap.size()) {
    const std::size_t len = (std::size_t(std::uint8_t(cap[pos + 4])) << 24) |
                            (std::size_t(std::uint8_t(cap[pos + 5])) << 16) |
                            (std::size_t(std::uint8_t(cap[pos + 6])) << 8) |
                            std::size_t(std::uint8_t(cap[pos + 7]));
    const auto payload = bytes_of(cap).subspan(pos + 8, len);
    const std::string head(reinterpret_cast<const char*>(payload.data()), 16);
    if (head == "sSN LMDscandata ") {
      text += frame_cola_a(to_cola_a_text(payload));
    } else {
      const std::string words(reinterpret_cast<const char*>(payload.data()), len);
      text += frame_cola_a(words.substr(0, words.find(' ', 4)));
    }
    pos += 9 + len;
  }
  const ColaDecodeResult a = decode_cola_a(bytes_of(text));
  expect_real_lms111(a);
  const ColaDecodeResult b = decode_cola_b(bytes_of(cap));
  for (std::size_t k = 0; k < b.scans.size(); ++k) {
    EXPECT_EQ(lmd_header_json(a.scans[k]), lmd_header_json(b.scans[k]));
    EXPECT_EQ(a.scans[k].channels16[0].values, b.scans[k].channels16[0].values);
  }
}

// ------------------------------------------------------------------------------------------
// Hand-typed telegrams of other devices.

TEST(ColaA, HandTypedLms1xxTelegram) {
  // Layout of the telegram listing's CoLa-A example: 5 values, 25 Hz, start -45 deg, 0.5 deg.
  const std::string t = frame_cola_a(
      "sRA LMDscandata 1 1 89A27F 0 0 343 347 27477BA9 2747813B 0 0 7 0 0 9C4 168 0 1 DIST1 "
      "3F800000 00000000 FFF92230 1388 5 8A1 8A5 0 8AC 8B6 0 0 0 0 0 0");
  const ColaDecodeResult r = decode_cola_a(bytes_of(t));
  ASSERT_EQ(r.scans.size(), 1u) << (r.skipped.empty() ? "" : r.skipped[0].reason);
  const LmdScanData& s = r.scans[0];
  EXPECT_EQ(s.command_type, "sRA");
  EXPECT_EQ(s.serial_number, 0x89A27Fu);
  EXPECT_EQ(s.telegram_counter, 0x343);
  EXPECT_EQ(s.scan_counter, 0x347);
  EXPECT_EQ(s.output_status[0], 7);
  EXPECT_EQ(s.scan_frequency, 2500u);
  const PolarScan p = to_polar_scan(s);
  ASSERT_EQ(p.beams.size(), 5u);
  EXPECT_DOUBLE_EQ(p.beams[0].range_mm, 0x8A1);
  EXPECT_FALSE(p.beams[2].valid());  // raw 0 = no return
  EXPECT_NEAR(rad2deg(p.beams[4].angle_rad), -43.0, 1e-12);
}

TEST(ColaA, TimStyleTelegramWith8BitRssiAndDeviceName) {
  // TiM5xx style: 1 deg steps, 8-bit RSSI1, and a device name containing a space.
  const std::string t = frame_cola_a(
      "sSN LMDscandata 1 1 107375C 0 0 E784 E789 3D611E4A 3D612D1F 0 0 1 0 0 5DC 36 0 1 DIST1 "
      "3F800000 00000000 FFF92230 2710 4 1B8 1B3 0 1BD 1 RSSI1 3F800000 00000000 FFF92230 2710 4 "
      "9A 9D 0 97 0 1 B not defined 0 0 0");
  const ColaDecodeResult r = decode_cola_a(bytes_of(t));
  ASSERT_EQ(r.scans.size(), 1u) << (r.skipped.empty() ? "" : r.skipped[0].reason);
  const LmdScanData& s = r.scans[0];
  ASSERT_EQ(s.channels8.size(), 1u);
  EXPECT_EQ(s.channels8[0].content, "RSSI1");
  EXPECT_EQ(s.channels8[0].bits, 8);
  EXPECT_EQ(s.channels8[0].values, (std::vector<std::uint16_t>{0x9A, 0x9D, 0, 0x97}));
  ASSERT_TRUE(s.device_name.has_value());
  EXPECT_EQ(*s.device_name, "not defined");
  EXPECT_EQ(s.scan_frequency, 1500u);
  const PolarScan p = to_polar_scan(s);
  ASSERT_EQ(p.beams.size(), 4u);
  EXPECT_NEAR(rad2deg(p.beams[3].angle_rad), -42.0, 1e-12);
  EXPECT_DOUBLE_EQ(p.beams[3].range_mm, 0x1BD);
}

// ------------------------------------------------------------------------------------------
// Layouts confirmed on real captures of other devices (sick_scan_xd's emulator captures
// 20210302_lms511, 20210125-tim781s, 20210113_tim871s_elephant, 20210722_143600_ros2_mrs1104:
// every frame checked decoded to its last byte with a good checksum). The telegrams here are
// written from those layouts with a few values each, not copied.

// Header up to the channel lists, as these devices send it: no encoder.
Builder device_header(std::uint16_t version, std::uint16_t device, std::uint32_t serial,
                      std::uint8_t output0, std::int16_t layer, std::uint32_t scan_freq,
                      std::uint32_t meas_freq) {
  Builder b;
  b.text("sSN LMDscandata ");
  b.u16(version).u16(device).u32(serial).u8(0).u8(0).u16(0x556F).u16(0x556F);
  b.u32(0x0AB068CB).u32(0x0AB16720).u8(0).u8(0).u8(output0).u8(0);
  b.u16(static_cast<std::uint16_t>(layer)).u32(scan_freq).u32(meas_freq).u16(0);
  return b;
}

void channel_head(Builder& b, const char* name, std::int32_t start, std::uint16_t step,
                  std::size_t n) {
  b.text(name).f32(1.0f).f32(0.0f).u32(static_cast<std::uint32_t>(start)).u16(step);
  b.u16(static_cast<std::uint16_t>(n));
}

// No position, name or comment; the time block (1970 clock); no event.
void device_trailer(Builder& b) {
  b.u16(0).u16(0).u16(0).u16(1).u16(1970).u8(1).u8(1).u8(3).u8(0x1F).u8(0x22).u32(0x059D80);
  b.u16(0);
}

TEST(ColaB, Tim871sDistanceStatusCodesAreNoReturn) {
  // TiM871S layout: version 1, 16-bit DIST1 and 16-bit RSSI1 from -45 deg in 0.3333 deg, 15 Hz.
  // The real capture sends raw 2 (RSSI 0) on dark or distant beams: a status code, not 2 mm.
  const std::vector<std::uint16_t> dist{0x0308, 2, 1, 0, 15, 16};
  const std::vector<std::uint16_t> rssi{0x1F06, 0, 0xFFFF, 0, 0, 0x2000};
  Builder b = device_header(1, 1, 0x0119FD06, 0, 0, 1500, 162);
  b.u16(2);
  channel_head(b, "DIST1", -450000, 3333, dist.size());
  for (auto v : dist) b.u16(v);
  channel_head(b, "RSSI1", -450000, 3333, rssi.size());
  for (auto v : rssi) b.u16(v);
  b.u16(0);  // no 8-bit channel
  device_trailer(b);
  const ColaDecodeResult r = decode_cola_b(frame_cola_b(b.b));
  ASSERT_EQ(r.scans.size(), 1u) << (r.skipped.empty() ? "" : r.skipped[0].reason);
  const LmdScanData& s = r.scans[0];
  ASSERT_EQ(s.channels16.size(), 2u);
  EXPECT_EQ(s.channels16[1].content, "RSSI1");
  EXPECT_EQ(s.channels16[1].bits, 16);  // TiM7xx/8xx: 16-bit remission (TiM5xx: 8-bit)
  EXPECT_EQ(s.channels16[1].values, rssi);
  const PolarScan p = to_polar_scan(s);
  ASSERT_EQ(p.beams.size(), dist.size());
  EXPECT_DOUBLE_EQ(p.beams[0].range_mm, 0x308);
  for (std::size_t i = 1; i <= 4; ++i) EXPECT_FALSE(p.beams[i].valid()) << "raw " << dist[i];
  EXPECT_DOUBLE_EQ(p.beams[5].range_mm, 16.0);  // the first raw value that is a range
  EXPECT_NEAR(rad2deg(p.beams[5].angle_rad), -45.0 + 5 * 0.3333, 1e-12);
  const nlohmann::json codes = lmd_header_json(s).at("channels")[0].at("status_codes");
  EXPECT_EQ(codes, (nlohmann::json{{"0", 1}, {"1", 1}, {"15", 1}, {"2", 1}}));
  EXPECT_FALSE(lmd_header_json(s).at("channels")[1].contains("status_codes"));  // not a DIST
}

TEST(ColaB, Mrs1104LayerAngleOfEachLayer) {
  // MRS1104 layout: version 1, device 0, the formerly reserved word is the layer angle in
  // 1/100 deg (the capture's telegrams cycle 250, -500, 0, -250), DIST1 only from -47.5 deg in
  // 0.25 deg, 50 Hz telegrams, an empty 8-bit channel list before the trailer.
  for (const std::int16_t layer : {250, 0, -250, -500}) {
    Builder b = device_header(1, 0, 0x0104ECE1, 0, layer, 5000, 180);
    b.u16(1);
    channel_head(b, "DIST1", -475000, 2500, 3);
    b.u16(0xCC).u16(0).u16(0x0D4B);
    b.u16(0);
    device_trailer(b);
    const ColaDecodeResult r = decode_cola_b(frame_cola_b(b.b));
    ASSERT_EQ(r.scans.size(), 1u) << (r.skipped.empty() ? "" : r.skipped[0].reason);
    const LmdScanData& s = r.scans[0];
    EXPECT_EQ(s.layer_angle, layer);
    EXPECT_EQ(lmd_header_json(s).at("layer_angle_raw"), layer);
    EXPECT_EQ(s.scan_frequency, 5000u);
    EXPECT_EQ(s.device_number, 0);
    const PolarScan p = to_polar_scan(s);
    ASSERT_EQ(p.beams.size(), 3u);
    EXPECT_NEAR(rad2deg(p.beams[2].angle_rad), -47.0, 1e-12);
    EXPECT_DOUBLE_EQ(p.beams[2].range_mm, 0xD4B);
  }
}

TEST(ColaB, Lms511Version0HeaderWith8BitRssi) {
  // LMS511 layout: version 0 (the LMS111 capture sends 1), device 1, output status 3C 00,
  // 25 Hz, 16-bit DIST1 and 8-bit RSSI1 from -5 deg in 0.1667 deg (1141 values on the device).
  Builder b = device_header(0, 1, 0x01145856, 0x3C, 0, 2500, 540);
  b.u16(1);
  channel_head(b, "DIST1", -50000, 1667, 3);
  b.u16(0x051A).u16(0x0517).u16(0x0277);
  b.u16(1);
  channel_head(b, "RSSI1", -50000, 1667, 3);
  b.u8(0xFE).u8(0xFD).u8(0xD1);
  device_trailer(b);
  const ColaDecodeResult r = decode_cola_b(frame_cola_b(b.b));
  ASSERT_EQ(r.scans.size(), 1u) << (r.skipped.empty() ? "" : r.skipped[0].reason);
  const LmdScanData& s = r.scans[0];
  EXPECT_EQ(s.version, 0);
  EXPECT_EQ(s.serial_number, 18110550u);
  EXPECT_EQ(s.output_status[0], 0x3C);
  EXPECT_EQ(s.measurement_frequency, 540u);
  ASSERT_EQ(s.channels8.size(), 1u);
  EXPECT_EQ(s.channels8[0].values, (std::vector<std::uint16_t>{0xFE, 0xFD, 0xD1}));
  ASSERT_TRUE(s.time.has_value());
  EXPECT_EQ(s.time->microsecond, 0x059D80u);
  const PolarScan p = to_polar_scan(s);
  EXPECT_NEAR(rad2deg(p.beams[2].angle_rad), -5.0 + 2 * 0.1667, 1e-12);
  EXPECT_DOUBLE_EQ(p.beams[2].range_mm, 0x277);
}

// An LMS5xx/MRS-style CoLa-B telegram: encoder, three echoes, scale factor 2 and an offset,
// 16-bit RSSI1, 8-bit RSSI2, layer angle, and every optional block present.
Bytes multi_echo_telegram(bool position_name_byte, int name_length_bytes) {
  Builder b;
  b.text("sSN LMDscandata ");
  b.u16(1).u16(7).u32(12345678).u8(0).u8(0).u16(100).u16(101).u32(5000000).u32(5000400);
  b.u8(0).u8(0).u8(0).u8(0).u16(static_cast<std::uint16_t>(-250)).u32(2500).u32(540);
  b.u16(1).u32(987654).u16(12);  // one encoder
  b.u16(4);                      // 16-bit channels
  for (const char* name : {"DIST1", "DIST2", "DIST3"}) {
    b.text(name).f32(2.0f).f32(-5.0f).u32(static_cast<std::uint32_t>(-50000)).u16(1667).u16(3);
    b.u16(1000).u16(0).u16(name[4] == '1' ? 2000 : 3000);
  }
  b.text("RSSI1").f32(1.0f).f32(0.0f).u32(static_cast<std::uint32_t>(-50000)).u16(1667).u16(3);
  b.u16(900).u16(0).u16(65535);
  b.u16(1);  // 8-bit channels
  b.text("RSSI2").f32(1.0f).f32(0.0f).u32(static_cast<std::uint32_t>(-50000)).u16(1667).u16(3);
  b.u8(10).u8(0).u8(255);
  b.u16(1).f32(1.5f).f32(-2.5f).f32(1000.0f).f32(0.0f).f32(0.1f).f32(-3.0f).u8(3);  // position
  if (position_name_byte) b.u8(1);
  b.u16(1).be(5, name_length_bytes).text("lms5x");                                       // name
  b.u16(1).be(9, name_length_bytes).text("a comment");                                   // comment
  b.u16(1).u16(2024).u8(2).u8(29).u8(23).u8(59).u8(58).u32(999999);                      // time
  b.u16(1).text("FDIN").u32(4242).u32(5000100).u32(static_cast<std::uint32_t>(-12345));  // event
  return frame_cola_b(b.b);
}

TEST(ColaB, MultiEchoTelegramWithAllOptionalBlocks) {
  for (bool extra : {false, true}) {
    for (int width : {1, 2}) {
      SCOPED_TRACE(testing::Message()
                   << "position name byte " << extra << ", length bytes " << width);
      const Bytes t = multi_echo_telegram(extra, width);
      const ColaDecodeResult r = decode_cola_b(t);
      ASSERT_EQ(r.scans.size(), 1u) << (r.skipped.empty() ? "" : r.skipped[0].reason);
      const LmdScanData& s = r.scans[0];
      EXPECT_EQ(s.device_number, 7);
      EXPECT_EQ(s.layer_angle, -250);
      ASSERT_EQ(s.encoders.size(), 1u);
      EXPECT_EQ(s.encoders[0].position, 987654u);
      EXPECT_EQ(s.encoders[0].speed, 12);
      ASSERT_EQ(s.channels16.size(), 4u);
      EXPECT_EQ(s.channels16[2].content, "DIST3");
      EXPECT_EQ(s.channels16[3].values[2], 65535);
      ASSERT_EQ(s.channels8.size(), 1u);
      EXPECT_EQ(s.channels8[0].values[2], 255);
      ASSERT_TRUE(s.position.has_value());
      EXPECT_EQ(s.position->xyz[2], 1000.0f);
      EXPECT_EQ(s.position->rotation_type, 3);
      EXPECT_EQ(s.device_name.value_or(""), "lms5x");
      EXPECT_EQ(s.comment.value_or(""), "a comment");
      ASSERT_TRUE(s.time && s.event);
      EXPECT_EQ(s.time->year, 2024);
      EXPECT_EQ(s.time->microsecond, 999999u);
      EXPECT_EQ(s.event->type, "FDIN");
      EXPECT_EQ(s.event->angle, -12345);
      // First distance channel, scale 2, offset -5 mm, start -5 deg, step 0.1667 deg.
      const PolarScan p = to_polar_scan(s);
      ASSERT_EQ(p.beams.size(), 3u);
      EXPECT_DOUBLE_EQ(p.beams[0].range_mm, 1000 * 2.0 - 5.0);
      EXPECT_FALSE(p.beams[1].valid());
      EXPECT_DOUBLE_EQ(p.beams[2].range_mm, 2000 * 2.0 - 5.0);
      EXPECT_NEAR(rad2deg(p.beams[2].angle_rad), -5.0 + 2 * 0.1667, 1e-12);
      const nlohmann::json h = lmd_header_json(s);
      EXPECT_EQ(h.at("channels").size(), 5u);
      EXPECT_EQ(h.at("event").at("encoder_position"), 4242);
      EXPECT_EQ(h.at("comment"), "a comment");
    }
  }
}

// ------------------------------------------------------------------------------------------
// Encoder round trips over random telegrams of every shape.

LmdScanData random_scan(std::mt19937& rng) {
  std::uniform_int_distribution<std::uint32_t> u32;
  const auto pick = [&](int n) {
    return static_cast<int>(u32(rng) % static_cast<std::uint32_t>(n));
  };
  LmdScanData s;
  s.command_type = pick(2) ? "sSN" : "sRA";
  s.version = static_cast<std::uint16_t>(u32(rng));
  s.device_number = static_cast<std::uint16_t>(u32(rng));
  s.serial_number = u32(rng);
  s.device_status = {static_cast<std::uint8_t>(pick(256)), static_cast<std::uint8_t>(pick(256))};
  s.telegram_counter = static_cast<std::uint16_t>(u32(rng));
  s.scan_counter = static_cast<std::uint16_t>(u32(rng));
  s.time_since_startup_us = u32(rng);
  s.time_of_transmission_us = u32(rng);
  s.output_status = {static_cast<std::uint8_t>(pick(256)), 0};
  s.layer_angle = static_cast<std::int16_t>(u32(rng));
  s.scan_frequency = u32(rng);
  s.measurement_frequency = u32(rng);
  for (int i = pick(3); i > 0; --i)
    s.encoders.push_back({u32(rng), static_cast<std::uint16_t>(u32(rng))});
  const auto channel = [&](const std::string& name, int bits) {
    LmdChannel c;
    c.content = name;
    c.bits = bits;
    c.scale_factor = std::bit_cast<float>(0x3F800000u + (u32(rng) % 0x800000u));  // [1, 2)
    c.scale_offset = static_cast<float>(pick(200) - 100);
    c.start_angle = static_cast<std::int32_t>(u32(rng) % 3600000u) - 1800000;
    c.angular_step = static_cast<std::uint16_t>(1 + pick(10000));
    c.values.resize(static_cast<std::size_t>(pick(1200)));
    for (auto& v : c.values) v = static_cast<std::uint16_t>(bits == 16 ? u32(rng) : u32(rng) % 256);
    return c;
  };
  for (int e = 1 + pick(5), i = 1; i <= e; ++i)
    s.channels16.push_back(channel("DIST" + std::to_string(i), 16));
  if (pick(2)) s.channels16.push_back(channel("RSSI1", 16));
  if (pick(2)) s.channels8.push_back(channel("RSSI1", 8));
  if (pick(2))
    s.position =
        LmdPosition{{1.f, 2.f, 3.f}, {0.5f, -0.5f, 0.25f}, static_cast<std::uint8_t>(pick(4))};
  if (pick(2)) s.device_name = std::string("dev ") + std::to_string(pick(1000));
  if (pick(2)) s.comment = std::string(static_cast<std::size_t>(pick(17)), 'c');
  if (pick(2)) s.time = LmdTime{2021, 3, 2, 12, 30, 45, 123456};
  if (pick(2)) s.event = LmdEvent{"FDIN", u32(rng), u32(rng), static_cast<std::int32_t>(u32(rng))};
  return s;
}

void expect_same(const LmdScanData& a, const LmdScanData& b) {
  EXPECT_EQ(lmd_header_json(a), lmd_header_json(b));
  ASSERT_EQ(a.channels16.size(), b.channels16.size());
  for (std::size_t i = 0; i < a.channels16.size(); ++i)
    EXPECT_EQ(a.channels16[i].values, b.channels16[i].values);
  ASSERT_EQ(a.channels8.size(), b.channels8.size());
  for (std::size_t i = 0; i < a.channels8.size(); ++i)
    EXPECT_EQ(a.channels8[i].values, b.channels8[i].values);
}

TEST(Cola, EncodeDecodeRoundTripsBothDialects) {
  std::mt19937 rng(7);
  Bytes stream_b;
  std::string stream_a;
  std::vector<LmdScanData> sent;
  for (int k = 0; k < 60; ++k) {
    sent.push_back(random_scan(rng));
    const Bytes fb = frame_cola_b(encode_lmd_payload_b(sent.back()));
    stream_b.insert(stream_b.end(), fb.begin(), fb.end());
    stream_a += frame_cola_a(encode_lmd_payload_a(sent.back()));
  }
  const ColaDecodeResult rb = decode_cola_b(stream_b);
  const ColaDecodeResult ra = decode_cola_a(bytes_of(stream_a));
  ASSERT_EQ(rb.scans.size(), sent.size());
  ASSERT_EQ(ra.scans.size(), sent.size());
  for (std::size_t k = 0; k < sent.size(); ++k) {
    SCOPED_TRACE(k);
    expect_same(rb.scans[k], sent[k]);
    expect_same(ra.scans[k], sent[k]);
  }
}

// ------------------------------------------------------------------------------------------
// Damage: skipped with a reason, neighbours intact, never a crash.

Bytes three_frames() {
  std::mt19937 rng(3);
  Bytes out;
  for (int k = 0; k < 3; ++k) {
    LmdScanData s = random_scan(rng);
    s.scan_counter = static_cast<std::uint16_t>(k);
    const Bytes f = frame_cola_b(encode_lmd_payload_b(s));
    out.insert(out.end(), f.begin(), f.end());
  }
  return out;
}

TEST(ColaB, DamagedFramesAreSkippedWithAReason) {
  const Bytes good = three_frames();
  const std::size_t first_len = 9 + ((std::size_t{good[4]} << 24) | (std::size_t{good[5]} << 16) |
                                     (std::size_t{good[6]} << 8) | good[7]);
  {  // bad checksum in the first frame
    Bytes b = good;
    b[first_len - 1] ^= 0x55;
    const auto r = decode_cola_b(b);
    ASSERT_EQ(r.scans.size(), 2u);
    EXPECT_EQ(r.scans[0].scan_counter, 1);
    ASSERT_EQ(r.skipped.size(), 1u);
    EXPECT_EQ(r.skipped[0].reason, "checksum mismatch");
    EXPECT_EQ(r.skipped[0].offset, 0u);
  }
  {  // garbage before and between frames
    Bytes b = {'x', 'y', 0x02, 0x02};
    b.insert(b.end(), good.begin(), good.begin() + static_cast<std::ptrdiff_t>(first_len));
    b.insert(b.end(), {0xff, 0x00, 0x13});
    b.insert(b.end(), good.begin() + static_cast<std::ptrdiff_t>(first_len), good.end());
    const auto r = decode_cola_b(b);
    EXPECT_EQ(r.scans.size(), 3u);
    EXPECT_EQ(r.garbage_bytes, 5u);
    // The stray 02 02 before the frame form false starts: skipped for their lengths.
    ASSERT_EQ(r.skipped.size(), 2u);
    EXPECT_NE(r.skipped[0].reason.find("implausible payload length"), std::string::npos);
  }
  {  // truncated last frame
    Bytes b(good.begin(), good.end() - 10);
    const auto r = decode_cola_b(b);
    EXPECT_EQ(r.scans.size(), 2u);
    ASSERT_FALSE(r.skipped.empty());
    EXPECT_EQ(r.skipped[0].reason, "truncated frame at the end of the input");
  }
  {  // a corrupt length that points far beyond the input: the next frames are still found
    Bytes b = good;
    b[4] = 0x00;
    b[5] = 0x0f;
    const auto r = decode_cola_b(b);
    EXPECT_EQ(r.scans.size(), 2u);
    EXPECT_EQ(r.scans[0].scan_counter, 1);
  }
  {  // a valid frame whose LMDscandata fields are cut short (checksum recomputed)
    Bytes payload = encode_lmd_payload_b(random_scan(*std::make_unique<std::mt19937>(1)));
    payload.resize(payload.size() / 2);
    const auto r = decode_cola_b(frame_cola_b(payload));
    EXPECT_TRUE(r.scans.empty());
    ASSERT_EQ(r.skipped.size(), 1u);
    EXPECT_NE(r.skipped[0].reason.find("LMDscandata: "), std::string::npos) << r.skipped[0].reason;
  }
  {  // not a SOPAS telegram at all
    const Bytes junk = {0x01, 0x02, 0x03};
    const auto r = decode_cola_b(frame_cola_b(junk));
    ASSERT_EQ(r.skipped.size(), 1u);
    EXPECT_NE(r.skipped[0].reason.find("unknown telegram"), std::string::npos);
  }
}

TEST(ColaA, MalformedFieldsAreSkippedWithAReason) {
  const std::string ok =
      "sSN LMDscandata 1 1 89A27F 0 0 343 347 27477BA9 2747813B 0 0 7 0 0 9C4 168 0 1 DIST1 "
      "3F800000 00000000 FFF92230 1388 3 8A1 8A5 8AB 0 0 0 0 0 0";
  ASSERT_EQ(decode_cola_a(bytes_of(frame_cola_a(ok))).scans.size(), 1u);
  const auto reason = [](const std::string& payload) {
    const auto r = decode_cola_a(bytes_of(frame_cola_a(payload)));
    return r.skipped.size() == 1 && r.scans.empty() ? r.skipped[0].reason
                                                    : std::string("(decoded)");
  };
  std::string s = ok;
  EXPECT_NE(reason(s.replace(s.find("8A5"), 3, "8G5")).find("bad hex number '8G5'"),
            std::string::npos);
  s = ok;
  EXPECT_NE(reason(s.replace(s.find(" 0 0 343"), 4, " 100")).find("8-bit field"),
            std::string::npos);
  EXPECT_NE(reason(ok.substr(0, ok.size() - 4)).find("telegram ends"), std::string::npos);
  EXPECT_NE(reason(ok + " 5").find("left after"), std::string::npos);
  s = ok;
  EXPECT_NE(reason(s.replace(s.find(" 3 8A1"), 2, " FF")).find("states 255 values"),
            std::string::npos);
  s = ok;
  EXPECT_NE(reason(s.replace(s.size() - 12, 12, " 0 2 0 0 0 0")).find("position flag is 2"),
            std::string::npos);
  // Decimal notation is accepted, in range.
  s = ok;
  EXPECT_EQ(reason(s.replace(s.find(" 8A1"), 4, " +2209")), "(decoded)");
  // An unterminated frame followed by a good one.
  const std::string two = "\x02sSN LMDscandata 1 1" + frame_cola_a(ok);
  const auto r = decode_cola_a(bytes_of(two));
  EXPECT_EQ(r.scans.size(), 1u);
  ASSERT_EQ(r.skipped.size(), 1u);
  EXPECT_EQ(r.skipped[0].reason, "STX before ETX (truncated frame)");
}

TEST(Cola, RandomCorruptionNeverCrashesAndKeepsStructure) {
  std::mt19937 rng(11);
  const Bytes good = three_frames();
  std::string text;
  for (int k = 0; k < 2; ++k) text += frame_cola_a(encode_lmd_payload_a(random_scan(rng)));
  std::size_t decoded = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Bytes b = good;
    std::string a = text;
    for (int m = 0; m < 1 + trial % 8; ++m) {
      b[rng() % b.size()] = static_cast<std::uint8_t>(rng());
      a[rng() % a.size()] = static_cast<char>(rng());
    }
    if (trial % 5 == 0) b.resize(rng() % b.size());
    for (const ColaDecodeResult& r : {decode_cola_b(b), decode_cola_a(bytes_of(a))}) {
      decoded += r.scans.size();
      EXPECT_LE(r.scans.size(), 3u);
      for (const LmdScanData& s : r.scans)
        for (const LmdChannel& c : s.channels8)
          for (auto v : c.values) EXPECT_LT(v, 256);
    }
  }
  EXPECT_GT(decoded, 0u);  // untouched frames still decode
}

TEST(ColaB, FramerReassemblesArbitraryChunks) {
  const Bytes good = three_frames();
  std::mt19937 rng(5);
  ColaBFramer framer;
  std::vector<Bytes> got;
  Bytes with_noise = {0x41, 0x02};
  with_noise.insert(with_noise.end(), good.begin(), good.end());
  for (std::size_t at = 0; at < with_noise.size();) {
    const std::size_t n = std::min<std::size_t>(1 + rng() % 97, with_noise.size() - at);
    framer.append(std::span(with_noise).subspan(at, n));
    at += n;
    while (auto p = framer.next()) got.push_back(*p);
  }
  ASSERT_EQ(got.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto head = split_telegram(got[k]);
    ASSERT_TRUE(head && head->is_scan_data());
    const auto s = parse_lmd_fields_b(head->fields);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->scan_counter, k);
  }
  EXPECT_EQ(framer.garbage_bytes(), 1u);
  EXPECT_EQ(framer.damaged(), 1u);  // the stray 0x02 makes one false start
  EXPECT_EQ(framer.buffered(), 0u);
}

// False frame starts whose length field is plausible and whose payload is present: each one
// fails its checksum. The good frames after them must still come out, in the offline decoder and
// in the streaming framer alike, and every false start counts as damaged exactly once.
TEST(ColaBFramer, HostileFalseStartsThenGoodFrames) {
  const Bytes false_start = {0x02, 0x02, 0x02, 0x02, 0x00, 0x00, 0x10, 0x00};  // length 4096
  Bytes stream;
  for (int k = 0; k < 3000; ++k)
    stream.insert(stream.end(), false_start.begin(), false_start.end());
  stream.insert(stream.end(), 4096 + 1, 0x55);  // so that the last starts' payloads are complete
  const Bytes good = three_frames();
  stream.insert(stream.end(), good.begin(), good.end());

  const ColaDecodeResult offline = decode_cola_b(stream);
  ASSERT_EQ(offline.scans.size(), 3u);
  EXPECT_EQ(offline.skipped.size(), 3000u);

  ColaBFramer framer;
  std::size_t frames = 0;
  for (std::size_t at = 0; at < stream.size(); at += 1500) {
    framer.append(std::span(stream).subspan(at, std::min<std::size_t>(1500, stream.size() - at)));
    while (framer.next()) ++frames;
  }
  EXPECT_EQ(frames, 3u);
  EXPECT_EQ(framer.damaged(), 3000u);  // one magic per block, each failing its checksum
  EXPECT_EQ(framer.buffered(), 0u);
}

}  // namespace
}  // namespace depal::io::sick
