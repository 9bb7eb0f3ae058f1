#pragma once
// SICK LMS2xx serial telegrams (the LMS200 of paper 001): STX (0x02), address (0x80 + device
// address in replies), uint16 little-endian length of command + data, command byte, data, CRC16
// (little-endian, the LMS2xx CRC: generator 0x8005 over STX .. last data byte). Decoded from
// memory so that it can be fuzzed; damaged frames are skipped and reported.
//
// Measured-value replies (command 0xB0): data = uint16 LE word (bits 0-9: number of values,
// bits 11-12: partial-scan index, bits 14-15: unit, 00 = cm, 01 = mm), the values (uint16 LE:
// distance in the low bits, field/flag bits above, depending on the measuring mode), an optional
// real-time index byte, and the status byte.

#include <cstdint>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <span>
#include <vector>

#include "depal/geometry/scan.hpp"
#include "depal/interfaces/cola.hpp"

namespace depal::io::sick {

/// The LMS2xx CRC16 over `bytes`.
std::uint16_t lms2xx_crc16(std::span<const std::uint8_t> bytes);

/// What a B0 telegram does not state: the measuring mode and the angular layout.
struct Lms2xxConfig {
  /// Bits of each value that hold the distance: 13 (8 m / 80 m modes; 3 field bits above),
  /// 14 (16 m), 15 (32 m) or 16 (32 m immediate, no flags).
  int distance_bits = 13;
  /// Values this close to the top of the distance range are error codes (e.g. 8183..8191 in the
  /// 13-bit modes: dazzling, no echo, out of range): no return. 0 is no return too.
  int error_codes = 9;
  /// Angles: when unset, derived from the beam count (101/201/401 -> 100 deg field, 181/361 ->
  /// 180 deg field), centred on the sensor x axis (first beam at -field/2), so that the 100 deg
  /// LMS200 of paper 001 gives -50 .. +50 deg as in the simulator.
  std::optional<double> start_angle_deg;
  std::optional<double> step_deg;
};

/// One measured-value reply (0xB0), raw as sent.
struct Lms2xxScan {
  std::uint8_t address = 0x80;
  int partial_scan_index = 0;  ///< bits 11-12: 0..3 (interlaced modes shift by 0.25 deg each)
  int unit_code = 1;           ///< bits 14-15: 0 = cm, 1 = mm
  std::vector<std::uint16_t> values;           ///< whole 16-bit words (distance + flag bits)
  std::optional<std::uint8_t> realtime_index;  ///< when the device sends one
  std::uint8_t status = 0;                     ///< the status byte of the reply

  double unit_mm() const { return unit_code == 0 ? 10.0 : 1.0; }
};

struct Lms2xxDecodeResult {
  std::vector<Lms2xxScan> scans;
  std::vector<std::size_t> scan_offsets;        ///< byte offset of each scan's frame
  std::map<std::uint8_t, int> other_telegrams;  ///< by command byte
  std::vector<FrameIssue> skipped;
  std::size_t garbage_bytes = 0;  ///< bytes outside frames (e.g. the 0x06 ACK bytes)
};

/// Splits a serial byte stream into telegrams and decodes every B0 reply.
Lms2xxDecodeResult decode_lms2xx(std::span<const std::uint8_t> bytes);

/// A whole telegram for `payload` = command byte + data (with the status byte for replies).
std::vector<std::uint8_t> lms2xx_frame(std::uint8_t address, std::span<const std::uint8_t> payload);
/// The B0 payload (command, count word, values, optional real-time index, status).
std::vector<std::uint8_t> encode_lms2xx_b0(const Lms2xxScan& scan);

/// Beams in the sensor frame: range = (value & distance mask) * unit, error codes and 0 = no
/// return; angles per the config (see Lms2xxConfig), partial scans shifted by index * 0.25 deg.
/// Throws std::invalid_argument when the angles cannot be derived from the count.
PolarScan to_polar_scan(const Lms2xxScan& scan, const Lms2xxConfig& config = {});

nlohmann::json lms2xx_header_json(const Lms2xxScan& scan);

}  // namespace depal::io::sick
