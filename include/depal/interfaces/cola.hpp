#pragma once
// SICK SOPAS `LMDscandata` telegrams (LMS1xx, LMS5xx, TiM5xx/7xx, MRS1000/6000, LMS4000, ...) in
// both CoLa dialects, decoded from memory buffers so that they can be fuzzed:
//   * CoLa-B (binary): 02 02 02 02, uint32 big-endian payload length, payload, 1-byte XOR of the
//     payload; numbers big-endian.
//   * CoLa-A (ASCII): STX (0x02), payload, ETX (0x03); fields separated by one space, numbers in
//     hexadecimal (a leading '+' or '-' marks a decimal number), floats as the hex of their
//     IEEE-754 bits, strings with a length as `<hex length> <characters>`.
// A payload is `<command type> <command name> <fields>`; scan data is `sSN LMDscandata` (streamed)
// or `sRA LMDscandata` (polled). The decoders never read past the buffer and never throw on bad
// bytes: damaged frames are skipped and reported (offset and reason), other telegrams are counted.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "depal/geometry/scan.hpp"

namespace depal::io::sick {

/// One output channel: DIST1..DIST5 (distance of echo 1..5), RSSI1..RSSI5 (remission), or what
/// else a device sends (ANGL, VANG, ...). Values are raw; see start_angle_deg()/step_deg().
struct LmdChannel {
  std::string content;             ///< channel name as sent (5 characters, e.g. "DIST1")
  int bits = 16;                   ///< 16 or 8 (which channel list it came in)
  float scale_factor = 1.0f;       ///< physical value = raw * scale_factor + scale_offset
  float scale_offset = 0.0f;       ///< same unit as the physical value (mm for DIST)
  std::int32_t start_angle = 0;    ///< angle of the first value, 1/10000 deg
  std::uint16_t angular_step = 0;  ///< angle between values, 1/10000 deg
  std::vector<std::uint16_t> values;

  double start_angle_deg() const { return start_angle / 10000.0; }
  double step_deg() const { return angular_step / 10000.0; }
  bool is_distance() const { return content.rfind("DIST", 0) == 0; }
};

struct LmdEncoder {
  std::uint32_t position = 0;  ///< ticks
  std::uint16_t speed = 0;     ///< ticks/mm
};

/// Sensor pose block (as configured in the device; units as the device states them).
struct LmdPosition {
  std::array<float, 3> xyz{};           ///< X, Y, Z position
  std::array<float, 3> rotation_xyz{};  ///< X, Y, Z rotation
  std::uint8_t rotation_type = 0;       ///< 0 none, 1 pitch, 2 roll, 3 free
};

struct LmdTime {
  std::uint16_t year = 0;
  std::uint8_t month = 0, day = 0, hour = 0, minute = 0, second = 0;
  std::uint32_t microsecond = 0;
};

struct LmdEvent {
  std::string type;                    ///< 4 characters, "FDIN" (fast digital input)
  std::uint32_t encoder_position = 0;  ///< ticks at the event
  std::uint32_t time_us = 0;           ///< time since start-up at the event
  std::int32_t angle = 0;              ///< angle at the event, 1/10000 deg
};

/// Every field an LMDscandata telegram states, raw as sent.
struct LmdScanData {
  std::string command_type = "sSN";  ///< sSN (event) or sRA (read answer)
  std::uint16_t version = 1;
  std::uint16_t device_number = 0;
  std::uint32_t serial_number = 0;
  std::array<std::uint8_t, 2> device_status{};  ///< 0 0 = OK
  std::uint16_t telegram_counter = 0;
  std::uint16_t scan_counter = 0;
  std::uint32_t time_since_startup_us = 0;
  std::uint32_t time_of_transmission_us = 0;
  std::array<std::uint8_t, 2> input_status{};
  std::array<std::uint8_t, 2> output_status{};
  /// Formerly reserved; the layer (elevation) angle of multi-layer devices (MRS6000: 1/200 deg,
  /// MRS1000: 1/100 deg), 0 on single-layer devices.
  std::int16_t layer_angle = 0;
  std::uint32_t scan_frequency = 0;         ///< 1/100 Hz
  std::uint32_t measurement_frequency = 0;  ///< 100 Hz (some firmware sends Hz)
  std::vector<LmdEncoder> encoders;
  std::vector<LmdChannel> channels16;
  std::vector<LmdChannel> channels8;
  std::optional<LmdPosition> position;
  std::optional<std::string> device_name;
  std::optional<std::string> comment;
  std::optional<LmdTime> time;
  std::optional<LmdEvent> event;

  /// The first distance channel (DIST1 normally), 16-bit list first; nullptr when none.
  const LmdChannel* first_distance() const;
};

/// A frame that was skipped: where it started in the input and why.
struct FrameIssue {
  std::size_t offset = 0;
  std::string reason;
};

struct ColaDecodeResult {
  std::vector<LmdScanData> scans;
  std::vector<std::size_t> scan_offsets;       ///< byte offset of each scan's frame
  std::map<std::string, int> other_telegrams;  ///< well-formed non-scan telegrams by "type name"
  std::vector<FrameIssue> skipped;             ///< damaged frames and unparsable telegrams
  std::size_t garbage_bytes = 0;               ///< bytes outside any frame (resynchronisation)
};

/// The command part of a telegram payload: `<type> <name> <fields>`.
struct TelegramHead {
  std::string type;                      ///< e.g. sSN, sRA, sAN, sEA, sWA, sFA
  std::string name;                      ///< e.g. LMDscandata, SetAccessMode
  std::span<const std::uint8_t> fields;  ///< the bytes after the name and its space
  bool is_scan_data() const { return name == "LMDscandata" && (type == "sSN" || type == "sRA"); }
};
/// nullopt when the payload does not start with a 3-letter type and a printable name.
std::optional<TelegramHead> split_telegram(std::span<const std::uint8_t> payload);

/// Incremental CoLa-B framing for a socket: append what arrives, take complete payloads.
/// Damaged frames (bad checksum, implausible length) are dropped and counted. Linear time in the
/// bytes appended, also for hostile streams full of false frame starts.
class ColaBFramer {
 public:
  void append(std::span<const std::uint8_t> bytes);
  /// The next complete payload; nullopt when more bytes are needed.
  std::optional<std::vector<std::uint8_t>> next();
  std::size_t damaged() const { return damaged_; }
  std::size_t garbage_bytes() const { return garbage_bytes_; }
  std::size_t buffered() const { return buf_.size() - head_; }

 private:
  void consume(std::size_t n);

  std::vector<std::uint8_t> buf_;  // bytes [head_, end) are not consumed yet
  std::size_t head_ = 0;
  std::vector<std::uint8_t> prefix_{0};  // XOR prefix of buf_ (size buf_.size() + 1)
  std::size_t damaged_ = 0;
  std::size_t garbage_bytes_ = 0;
};

/// Parses one LMDscandata payload without the command type and name, i.e. starting at the
/// version field. nullopt (and `why`) when it is malformed or does not end where it should.
std::optional<LmdScanData> parse_lmd_fields_b(std::span<const std::uint8_t> fields,
                                              std::string* why = nullptr);
std::optional<LmdScanData> parse_lmd_fields_a(std::span<const std::uint8_t> fields,
                                              std::string* why = nullptr);

/// Splits a byte stream into frames and decodes every LMDscandata telegram.
ColaDecodeResult decode_cola_b(std::span<const std::uint8_t> bytes);
ColaDecodeResult decode_cola_a(std::span<const std::uint8_t> bytes);

/// Telegram payloads (`<type> LMDscandata <fields>`) and framing, for simulators and tests.
std::vector<std::uint8_t> encode_lmd_payload_b(const LmdScanData& scan);
std::string encode_lmd_payload_a(const LmdScanData& scan);
std::vector<std::uint8_t> frame_cola_b(std::span<const std::uint8_t> payload);
std::string frame_cola_a(std::string_view payload);

/// Distance values below this are status codes, not ranges (telegram listing, "LMDscandata -
/// reserved values"): 0 = no echo, out of range or filtered, 1 = dazzled (e.g. by a reflector),
/// up to 15 reserved; measured values start at 16. Real devices send them: the TiM871S capture of
/// sick_scan_xd has raw 2 on dark or distant beams, which read as ranges would put returns 2 mm
/// in front of the sensor. 16 raw units (16 mm at scale 1) lie far inside every SICK scanner's
/// minimum range, so no measurement is lost.
constexpr std::uint16_t kFirstRangeRaw = 16;

/// The scan of the first distance channel: angle = start + i * step as the telegram states
/// (degrees -> radians), range = raw * scale + offset (mm); a raw value below kFirstRangeRaw is
/// no return. Empty scan when the telegram has no distance channel.
PolarScan to_polar_scan(const LmdScanData& scan);

/// Header fields (everything but the channel values) as JSON for scans.json; a distance
/// channel also lists how often each status code (raw < kFirstRangeRaw) occurs.
nlohmann::json lmd_header_json(const LmdScanData& scan);

}  // namespace depal::io::sick
