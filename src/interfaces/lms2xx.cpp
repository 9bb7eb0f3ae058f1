#include "depal/interfaces/lms2xx.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace depal::io::sick {

namespace {

constexpr std::uint8_t kStx = 0x02;
constexpr std::uint8_t kMeasuredValues = 0xB0;
// The longest LMS2xx telegram is 812 bytes; anything far beyond is a false start.
constexpr std::size_t kMaxLength = 2048;

std::uint16_t le16(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8));
}

// Parses the payload (command byte first) of a B0 reply; nullopt + reason when malformed.
std::optional<Lms2xxScan> parse_b0(std::uint8_t address, std::span<const std::uint8_t> p,
                                   std::string& why) {
  if (p.size() < 4) {
    why = "B0 reply shorter than its count word and status";
    return std::nullopt;
  }
  Lms2xxScan s;
  s.address = address;
  const std::uint16_t word = le16(p, 1);
  const std::size_t count = word & 0x03FF;
  s.partial_scan_index = (word >> 11) & 0x3;
  s.unit_code = (word >> 14) & 0x3;
  if (s.unit_code > 1) {
    why = "B0 reply with unknown unit bits " + std::to_string(s.unit_code);
    return std::nullopt;
  }
  const std::size_t tail = p.size() - 3 - std::min(p.size() - 3, 2 * count);
  if (p.size() < 3 + 2 * count || (tail != 1 && tail != 2)) {
    why = "B0 reply states " + std::to_string(count) + " values but carries " +
          std::to_string(p.size() - 3) + " data bytes";
    return std::nullopt;
  }
  s.values.resize(count);
  for (std::size_t i = 0; i < count; ++i) s.values[i] = le16(p, 3 + 2 * i);
  if (tail == 2) s.realtime_index = p[p.size() - 2];
  s.status = p.back();
  return s;
}

// Beam counts of the LMS2xx fields and resolutions -> (field of view, step) in degrees.
std::optional<std::pair<double, double>> layout_for_count(std::size_t n) {
  switch (n) {
    case 101:
      return std::pair{100.0, 1.0};
    case 201:
      return std::pair{100.0, 0.5};
    case 401:
      return std::pair{100.0, 0.25};
    case 181:
      return std::pair{180.0, 1.0};
    case 361:
      return std::pair{180.0, 0.5};
    default:
      return std::nullopt;
  }
}

}  // namespace

std::uint16_t lms2xx_crc16(std::span<const std::uint8_t> bytes) {
  std::uint16_t crc = 0;
  std::uint8_t prev = 0;
  for (std::uint8_t b : bytes) {
    crc = (crc & 0x8000) ? static_cast<std::uint16_t>(((crc & 0x7FFF) << 1) ^ 0x8005)
                         : static_cast<std::uint16_t>(crc << 1);
    crc ^= static_cast<std::uint16_t>(b | (prev << 8));
    prev = b;
  }
  return crc;
}

Lms2xxDecodeResult decode_lms2xx(std::span<const std::uint8_t> b) {
  Lms2xxDecodeResult out;
  // Bytes between accepted frames: garbage; when they hold an STX, a damaged telegram.
  const auto account_gap = [&](std::size_t from, std::size_t to, const char* what) {
    out.garbage_bytes += to - from;
    for (std::size_t i = from; i < to; ++i)
      if (b[i] == kStx) {
        out.skipped.push_back({i, what});
        return;
      }
  };
  std::size_t pos = 0;
  std::size_t gap_from = 0;
  // Any 0x02 may start a telegram: a frame is accepted only when its CRC matches, so stray
  // bytes (ACKs, noise) and data bytes equal to STX are passed over.
  while (pos < b.size()) {
    if (b[pos] != kStx || b.size() - pos < 4) {
      ++pos;
      continue;
    }
    const std::size_t len = le16(b, pos + 2);
    if (len == 0 || len > kMaxLength || b.size() - pos < 4 + len + 2 ||
        lms2xx_crc16(b.subspan(pos, 4 + len)) != le16(b, pos + 4 + len)) {
      ++pos;
      continue;
    }
    account_gap(gap_from, pos, "damaged telegram (length or CRC does not match)");
    const auto payload = b.subspan(pos + 4, len);
    if (payload[0] == kMeasuredValues) {
      std::string why;
      if (auto s = parse_b0(b[pos + 1], payload, why)) {
        out.scans.push_back(std::move(*s));
        out.scan_offsets.push_back(pos);
      } else {
        out.skipped.push_back({pos, why});
      }
    } else {
      ++out.other_telegrams[payload[0]];
    }
    pos += 4 + len + 2;
    gap_from = pos;
  }
  account_gap(gap_from, b.size(), "truncated or damaged telegram at the end of the input");
  return out;
}

std::vector<std::uint8_t> lms2xx_frame(std::uint8_t address,
                                       std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> f;
  f.reserve(payload.size() + 6);
  f.push_back(kStx);
  f.push_back(address);
  f.push_back(static_cast<std::uint8_t>(payload.size() & 0xFF));
  f.push_back(static_cast<std::uint8_t>(payload.size() >> 8));
  for (std::uint8_t v : payload) f.push_back(v);
  const std::uint16_t crc = lms2xx_crc16(f);
  f.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  f.push_back(static_cast<std::uint8_t>(crc >> 8));
  return f;
}

std::vector<std::uint8_t> encode_lms2xx_b0(const Lms2xxScan& s) {
  std::vector<std::uint8_t> p{kMeasuredValues};
  const auto word =
      static_cast<std::uint16_t>((s.values.size() & 0x03FF) | ((s.partial_scan_index & 0x3) << 11) |
                                 ((s.unit_code & 0x3) << 14));
  p.push_back(static_cast<std::uint8_t>(word & 0xFF));
  p.push_back(static_cast<std::uint8_t>(word >> 8));
  for (std::uint16_t v : s.values) {
    p.push_back(static_cast<std::uint8_t>(v & 0xFF));
    p.push_back(static_cast<std::uint8_t>(v >> 8));
  }
  if (s.realtime_index) p.push_back(*s.realtime_index);
  p.push_back(s.status);
  return p;
}

PolarScan to_polar_scan(const Lms2xxScan& s, const Lms2xxConfig& config) {
  if (config.distance_bits < 13 || config.distance_bits > 16)
    throw std::invalid_argument("LMS2xx distance_bits must be 13..16, got " +
                                std::to_string(config.distance_bits));
  if (config.error_codes < 0 || config.error_codes > 64)
    throw std::invalid_argument("LMS2xx error_codes must be 0..64");
  double start = 0.0, step = 0.0;
  if (config.start_angle_deg && config.step_deg) {
    start = *config.start_angle_deg;
    step = *config.step_deg;
    if (!(step > 0.0) || !std::isfinite(start))
      throw std::invalid_argument("LMS2xx: the angular step must be > 0 and the start finite");
  } else if (const auto layout = layout_for_count(s.values.size())) {
    start = -layout->first / 2.0;
    step = layout->second;
  } else {
    throw std::invalid_argument("LMS2xx: cannot derive the angles of a " +
                                std::to_string(s.values.size()) +
                                "-value scan; give the start angle and step");
  }
  start += 0.25 * s.partial_scan_index;
  const std::uint32_t mask = (1u << config.distance_bits) - 1;
  const std::uint32_t first_error = mask + 1 - static_cast<std::uint32_t>(config.error_codes);
  PolarScan out;
  out.beams.resize(s.values.size());
  for (std::size_t i = 0; i < s.values.size(); ++i) {
    Beam& b = out.beams[i];
    b.angle_rad = deg2rad(start + static_cast<double>(i) * step);
    const std::uint32_t d = s.values[i] & mask;
    if (d != 0 && d < first_error) b.range_mm = d * s.unit_mm();
  }
  return out;
}

nlohmann::json lms2xx_header_json(const Lms2xxScan& s) {
  nlohmann::json j = {{"address", s.address},
                      {"values", s.values.size()},
                      {"partial_scan_index", s.partial_scan_index},
                      {"unit_mm", s.unit_mm()},
                      {"status", s.status}};
  if (s.realtime_index) j["realtime_index"] = *s.realtime_index;
  return j;
}

}  // namespace depal::io::sick
