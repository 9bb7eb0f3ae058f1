#include "depal/interfaces/cola.hpp"

#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>

namespace depal::io::sick {

namespace {

constexpr std::size_t kMaxPayload = 1u << 20;  // far above any scanner's telegram (< 64 KiB)
constexpr std::uint8_t kStx = 0x02;
constexpr std::uint8_t kEtx = 0x03;

// Thrown inside the field readers; caught at the telegram level and turned into a reason.
struct Malformed {
  std::string what;
};

// ---------------------------------------------------------------------------------------------
// Readers: the same field sequence read from CoLa-B bytes or CoLa-A tokens.

class BinaryReader {
 public:
  BinaryReader(std::span<const std::uint8_t> b, int name_length_bytes)
      : b_(b), name_length_bytes_(name_length_bytes) {}

  std::uint32_t u(int bits) {
    const std::size_t n = static_cast<std::size_t>(bits / 8);
    need(n, "number");
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v = (v << 8) | b_[pos_ + i];
    pos_ += n;
    return v;
  }
  std::int32_t i32() { return static_cast<std::int32_t>(u(32)); }
  std::int16_t i16() { return static_cast<std::int16_t>(u(16)); }
  float f32() { return std::bit_cast<float>(u(32)); }
  std::string fixed_string(std::size_t n) {
    need(n, "string");
    std::string s(reinterpret_cast<const char*>(b_.data() + pos_), n);
    pos_ += n;
    return s;
  }
  std::string counted_string() {
    const std::size_t n = u(8 * name_length_bytes_);
    return fixed_string(n);
  }
  // Upper bound on how many values of `bits` can still follow (guards counts before reserve).
  std::size_t room(int bits) const {
    return (b_.size() - pos_) / static_cast<std::size_t>(bits / 8);
  }
  bool at_end() const { return pos_ == b_.size(); }
  std::size_t left() const { return b_.size() - pos_; }
  std::size_t tell() const { return pos_; }
  void seek(std::size_t p) { pos_ = p; }

 private:
  void need(std::size_t n, const char* what) const {
    if (b_.size() - pos_ < n)
      throw Malformed{std::string("telegram ends inside a ") + what + " field at byte " +
                      std::to_string(pos_)};
  }
  std::span<const std::uint8_t> b_;
  std::size_t pos_ = 0;
  int name_length_bytes_;
};

class AsciiReader {
 public:
  explicit AsciiReader(std::span<const std::uint8_t> b)
      : s_(reinterpret_cast<const char*>(b.data()), b.size()) {}

  std::uint32_t u(int bits) {
    const std::string_view t = token("number");
    std::uint64_t v = 0;
    if (t[0] == '+' || t[0] == '-') {  // SOPAS decimal notation
      std::uint64_t d = 0;
      const auto [p, ec] = std::from_chars(t.data() + 1, t.data() + t.size(), d);
      if (ec != std::errc() || p != t.data() + t.size()) throw bad("decimal number", t);
      const std::uint64_t span = 1ull << bits;
      if (t[0] == '+' ? d >= span : d > span / 2)
        throw bad("value for a " + std::to_string(bits) + "-bit field", t);
      // A negative decimal keeps its two's complement bits in the field's width.
      v = t[0] == '-' ? (span - d) & (span - 1) : d;
    } else {
      if (t.size() > 8) throw bad("hex number", t);
      const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v, 16);
      if (ec != std::errc() || p != t.data() + t.size()) throw bad("hex number", t);
      if (bits < 32 && v >> bits)
        throw bad("value for a " + std::to_string(bits) + "-bit field", t);
    }
    return static_cast<std::uint32_t>(v);
  }
  std::int32_t i32() { return static_cast<std::int32_t>(u(32)); }
  std::int16_t i16() { return static_cast<std::int16_t>(u(16)); }
  float f32() { return std::bit_cast<float>(u(32)); }
  std::string fixed_string(std::size_t max) {
    const std::string_view t = token("string");
    if (t.size() > max) throw bad("string", t);
    return std::string(t);
  }
  // `<hex length> <characters>`: the characters may contain spaces.
  std::string counted_string() {
    const std::size_t n = u(16);
    if (n == 0) return {};
    if (pos_ >= s_.size() || s_[pos_] != ' ' || s_.size() - pos_ - 1 < n)
      throw Malformed{"telegram ends inside a string of length " + std::to_string(n)};
    std::string out(s_.substr(pos_ + 1, n));
    pos_ += 1 + n;
    return out;
  }
  std::size_t room(int) const { return (s_.size() - pos_ + 1) / 2; }  // "v v v": >= 2 chars each
  bool at_end() const { return s_.find_first_not_of(' ', pos_) == std::string_view::npos; }
  std::size_t left() const { return s_.size() - pos_; }
  std::size_t tell() const { return pos_; }
  void seek(std::size_t p) { pos_ = p; }

 private:
  std::string_view token(const char* what) {
    while (pos_ < s_.size() && s_[pos_] == ' ') ++pos_;
    const std::size_t b = pos_;
    while (pos_ < s_.size() && s_[pos_] != ' ') ++pos_;
    if (pos_ == b)
      throw Malformed{std::string("telegram ends where a ") + what + " field was expected"};
    return s_.substr(b, pos_ - b);
  }
  static Malformed bad(const std::string& what, std::string_view t) {
    return Malformed{"bad " + what + " '" + std::string(t.substr(0, 16)) + "'"};
  }
  std::string_view s_;
  std::size_t pos_ = 0;
};

// ---------------------------------------------------------------------------------------------
// The LMDscandata field sequence (SICK telegram listing, "LMDscandata" answer).

template <class R>
bool flag(R& r, const char* block) {
  const std::uint32_t f = r.u(16);
  if (f > 1) throw Malformed{std::string(block) + " flag is " + std::to_string(f) + ", not 0 or 1"};
  return f == 1;
}

template <class R>
void read_channels(R& r, int bits, std::vector<LmdChannel>& out) {
  const std::uint32_t n = r.u(16);
  for (std::uint32_t c = 0; c < n; ++c) {
    LmdChannel ch;
    ch.bits = bits;
    ch.content = r.fixed_string(5);
    ch.scale_factor = r.f32();
    ch.scale_offset = r.f32();
    ch.start_angle = r.i32();
    ch.angular_step = static_cast<std::uint16_t>(r.u(16));
    const std::uint32_t count = r.u(16);
    if (count > r.room(bits))
      throw Malformed{"channel " + ch.content + " states " + std::to_string(count) +
                      " values but the telegram is shorter"};
    ch.values.reserve(count);
    for (std::uint32_t i = 0; i < count; ++i)
      ch.values.push_back(static_cast<std::uint16_t>(r.u(bits)));
    out.push_back(std::move(ch));
  }
}

// The optional blocks after the channels. Devices differ in one detail: some (LMS4000 listing)
// send an extra byte after the rotation type; the variant that reads the telegram through to its
// last byte wins.
template <class R>
void read_trailer(R& r, LmdScanData& s, bool position_name_byte) {
  s.position.reset();
  s.device_name.reset();
  s.comment.reset();
  s.time.reset();
  s.event.reset();
  if (flag(r, "position")) {
    LmdPosition p;
    for (float& v : p.xyz) v = r.f32();
    for (float& v : p.rotation_xyz) v = r.f32();
    p.rotation_type = static_cast<std::uint8_t>(r.u(8));
    if (position_name_byte) r.u(8);
    s.position = p;
  }
  if (flag(r, "name")) s.device_name = r.counted_string();
  if (flag(r, "comment")) s.comment = r.counted_string();
  if (flag(r, "time")) {
    LmdTime t;
    t.year = static_cast<std::uint16_t>(r.u(16));
    t.month = static_cast<std::uint8_t>(r.u(8));
    t.day = static_cast<std::uint8_t>(r.u(8));
    t.hour = static_cast<std::uint8_t>(r.u(8));
    t.minute = static_cast<std::uint8_t>(r.u(8));
    t.second = static_cast<std::uint8_t>(r.u(8));
    t.microsecond = r.u(32);
    s.time = t;
  }
  if (flag(r, "event")) {
    LmdEvent e;
    e.type = r.fixed_string(4);
    e.encoder_position = r.u(32);
    e.time_us = r.u(32);
    e.angle = r.i32();
    s.event = e;
  }
  if (!r.at_end())
    throw Malformed{std::to_string(r.left()) + " bytes left after the telegram's last field"};
}

template <class R>
void read_header_and_channels(R& r, LmdScanData& s) {
  s.version = static_cast<std::uint16_t>(r.u(16));
  s.device_number = static_cast<std::uint16_t>(r.u(16));
  s.serial_number = r.u(32);
  for (auto& v : s.device_status) v = static_cast<std::uint8_t>(r.u(8));
  s.telegram_counter = static_cast<std::uint16_t>(r.u(16));
  s.scan_counter = static_cast<std::uint16_t>(r.u(16));
  s.time_since_startup_us = r.u(32);
  s.time_of_transmission_us = r.u(32);
  for (auto& v : s.input_status) v = static_cast<std::uint8_t>(r.u(8));
  for (auto& v : s.output_status) v = static_cast<std::uint8_t>(r.u(8));
  s.layer_angle = r.i16();
  s.scan_frequency = r.u(32);
  s.measurement_frequency = r.u(32);
  const std::uint32_t encoders = r.u(16);
  for (std::uint32_t i = 0; i < encoders; ++i) {
    LmdEncoder e;
    e.position = r.u(32);
    e.speed = static_cast<std::uint16_t>(r.u(16));
    s.encoders.push_back(e);
  }
  read_channels(r, 16, s.channels16);
  read_channels(r, 8, s.channels8);
}

// Reads the fields with each trailer variant; the first that consumes the telegram exactly wins.
template <class MakeReader>
std::optional<LmdScanData> parse_variants(MakeReader make, int name_widths, std::string* why) {
  std::string first_error;
  LmdScanData s;
  std::size_t trailer_at = 0;
  try {
    auto r = make(1);
    read_header_and_channels(r, s);
    trailer_at = r.tell();
  } catch (const Malformed& m) {
    if (why) *why = m.what;
    return std::nullopt;
  }
  for (int width = 1; width <= name_widths; ++width) {
    for (bool extra : {false, true}) {
      auto r = make(width);
      r.seek(trailer_at);
      try {
        read_trailer(r, s, extra);
        return s;
      } catch (const Malformed& m) {
        if (first_error.empty()) first_error = m.what;
      }
    }
  }
  if (why) *why = first_error;
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Writers (the simulator's and the tests' encoder).

class BinaryWriter {
 public:
  void u(int bits, std::uint32_t v) {
    for (int shift = bits - 8; shift >= 0; shift -= 8)
      out.push_back(static_cast<std::uint8_t>(v >> shift));
  }
  void f32(float v) { u(32, std::bit_cast<std::uint32_t>(v)); }
  void fixed_string(const std::string& s, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
      out.push_back(i < s.size() ? static_cast<std::uint8_t>(s[i]) : ' ');
  }
  void counted_string(const std::string& s) {
    u(16, static_cast<std::uint32_t>(s.size()));
    out.insert(out.end(), s.begin(), s.end());
  }
  std::vector<std::uint8_t> out;
};

class AsciiWriter {
 public:
  void u(int, std::uint32_t v) {
    char buf[16];
    const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v, 16);
    std::string t(buf, p);
    for (char& c : t) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    sep();
    out += t;
  }
  void f32(float v) { u(32, std::bit_cast<std::uint32_t>(v)); }
  void fixed_string(const std::string& s, std::size_t) {
    sep();
    out += s;
  }
  void counted_string(const std::string& s) {
    u(16, static_cast<std::uint32_t>(s.size()));
    if (!s.empty()) out += " " + s;
  }
  std::string out;

 private:
  void sep() {
    if (!out.empty()) out += ' ';
  }
};

template <class W>
void write_fields(W& w, const LmdScanData& s) {
  w.u(16, s.version);
  w.u(16, s.device_number);
  w.u(32, s.serial_number);
  for (auto v : s.device_status) w.u(8, v);
  w.u(16, s.telegram_counter);
  w.u(16, s.scan_counter);
  w.u(32, s.time_since_startup_us);
  w.u(32, s.time_of_transmission_us);
  for (auto v : s.input_status) w.u(8, v);
  for (auto v : s.output_status) w.u(8, v);
  w.u(16, static_cast<std::uint16_t>(s.layer_angle));
  w.u(32, s.scan_frequency);
  w.u(32, s.measurement_frequency);
  w.u(16, static_cast<std::uint32_t>(s.encoders.size()));
  for (const auto& e : s.encoders) {
    w.u(32, e.position);
    w.u(16, e.speed);
  }
  for (const auto* list : {&s.channels16, &s.channels8}) {
    w.u(16, static_cast<std::uint32_t>(list->size()));
    for (const LmdChannel& ch : *list) {
      w.fixed_string(ch.content, 5);
      w.f32(ch.scale_factor);
      w.f32(ch.scale_offset);
      w.u(32, static_cast<std::uint32_t>(ch.start_angle));
      w.u(16, ch.angular_step);
      w.u(16, static_cast<std::uint32_t>(ch.values.size()));
      const int bits = list == &s.channels16 ? 16 : 8;
      for (auto v : ch.values) w.u(bits, v);
    }
  }
  w.u(16, s.position.has_value());
  if (s.position) {
    for (float v : s.position->xyz) w.f32(v);
    for (float v : s.position->rotation_xyz) w.f32(v);
    w.u(8, s.position->rotation_type);
  }
  w.u(16, s.device_name.has_value());
  if (s.device_name) w.counted_string(*s.device_name);
  w.u(16, s.comment.has_value());
  if (s.comment) w.counted_string(*s.comment);
  w.u(16, s.time.has_value());
  if (s.time) {
    w.u(16, s.time->year);
    for (auto v : {s.time->month, s.time->day, s.time->hour, s.time->minute, s.time->second})
      w.u(8, v);
    w.u(32, s.time->microsecond);
  }
  w.u(16, s.event.has_value());
  if (s.event) {
    w.fixed_string(s.event->type, 4);
    w.u(32, s.event->encoder_position);
    w.u(32, s.event->time_us);
    w.u(32, static_cast<std::uint32_t>(s.event->angle));
  }
}

// ---------------------------------------------------------------------------------------------
// Framing.

enum class FrameKind { kComplete, kIncomplete, kDamaged, kNone };

struct Frame {
  FrameKind kind = FrameKind::kNone;
  std::size_t begin = 0;  // where the frame (or damaged bytes) start
  std::size_t size = 0;   // bytes to consume from begin
  std::span<const std::uint8_t> payload;
  std::string reason;
};

bool is_magic_b(std::span<const std::uint8_t> b, std::size_t at) {
  return b.size() - at >= 4 && b[at] == kStx && b[at + 1] == kStx && b[at + 2] == kStx &&
         b[at + 3] == kStx;
}

// XOR prefix of a byte buffer: prefix[i] = b[0] ^ ... ^ b[i-1], so the checksum of any candidate
// frame costs O(1). Without it a hostile stream of false frame starts with large plausible lengths
// costs a full payload XOR per start, quadratic in the input.
void extend_xor_prefix(std::vector<std::uint8_t>& prefix, std::span<const std::uint8_t> bytes) {
  if (prefix.empty()) prefix.push_back(0);
  prefix.reserve(prefix.size() + bytes.size());
  for (std::uint8_t v : bytes) prefix.push_back(prefix.back() ^ v);
}

// `prefix` is the XOR prefix of `b` (size b.size() + 1).
Frame find_frame_b(std::span<const std::uint8_t> b, std::span<const std::uint8_t> prefix,
                   std::size_t from) {
  Frame f;
  std::size_t p = from;
  while (p < b.size() && !is_magic_b(b, p)) ++p;
  f.begin = p;
  if (p >= b.size()) return f;  // kNone
  if (b.size() - p < 8) {
    f.kind = FrameKind::kIncomplete;
    return f;
  }
  const std::size_t len = (std::size_t{b[p + 4]} << 24) | (std::size_t{b[p + 5]} << 16) |
                          (std::size_t{b[p + 6]} << 8) | std::size_t{b[p + 7]};
  if (len == 0 || len > kMaxPayload) {
    f.kind = FrameKind::kDamaged;
    f.size = 1;
    f.reason = "implausible payload length " + std::to_string(len);
    return f;
  }
  if (b.size() - p - 8 < len + 1) {
    f.kind = FrameKind::kIncomplete;
    return f;
  }
  f.payload = b.subspan(p + 8, len);
  const std::uint8_t x = prefix[p + 8] ^ prefix[p + 8 + len];
  const std::size_t end = p + 9 + len;
  if (x != b[p + 8 + len]) {
    f.kind = FrameKind::kDamaged;
    // Trust the length only when the next frame starts right after it; else resynchronise.
    f.size = (end == b.size() || is_magic_b(b, end)) ? end - p : 1;
    f.reason = "checksum mismatch";
    return f;
  }
  f.kind = FrameKind::kComplete;
  f.size = end - p;
  return f;
}

Frame find_frame_a(std::span<const std::uint8_t> b, std::size_t from) {
  Frame f;
  std::size_t p = from;
  while (p < b.size() && b[p] != kStx) ++p;
  f.begin = p;
  if (p >= b.size()) return f;
  for (std::size_t q = p + 1; q < b.size(); ++q) {
    if (q - p - 1 > kMaxPayload) {
      f.kind = FrameKind::kDamaged;
      f.size = 1;
      f.reason = "no ETX within " + std::to_string(kMaxPayload) + " bytes";
      return f;
    }
    if (b[q] == kStx) {
      f.kind = FrameKind::kDamaged;
      f.size = q - p;
      f.reason = "STX before ETX (truncated frame)";
      return f;
    }
    if (b[q] == kEtx) {
      f.kind = FrameKind::kComplete;
      f.payload = b.subspan(p + 1, q - p - 1);
      f.size = q + 1 - p;
      return f;
    }
  }
  f.kind = FrameKind::kIncomplete;
  return f;
}

std::string_view as_text(std::span<const std::uint8_t> b) {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

// Classifies one complete payload and decodes it when it is scan data.
template <class Parse>
void handle_payload(std::span<const std::uint8_t> payload, std::size_t offset, Parse parse,
                    ColaDecodeResult& out) {
  const auto head = split_telegram(payload);
  if (!head) {
    out.skipped.push_back({offset, "unknown telegram (no SOPAS command type and name)"});
    return;
  }
  if (!head->is_scan_data()) {
    ++out.other_telegrams[head->type + " " + head->name];
    return;
  }
  std::string why;
  if (auto s = parse(head->fields, &why)) {
    s->command_type = head->type;
    out.scans.push_back(std::move(*s));
    out.scan_offsets.push_back(offset);
  } else {
    out.skipped.push_back({offset, "LMDscandata: " + why});
  }
}

template <class Find, class Parse>
ColaDecodeResult decode_stream(std::span<const std::uint8_t> bytes, Find find, Parse parse) {
  ColaDecodeResult out;
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    Frame f = find(bytes, pos);
    out.garbage_bytes += std::min(f.begin, bytes.size()) - pos;
    if (f.kind == FrameKind::kNone) break;
    if (f.kind == FrameKind::kIncomplete) {
      out.skipped.push_back({f.begin, "truncated frame at the end of the input"});
      pos = f.begin + 1;  // later frames may still be intact (a corrupt length field)
      continue;
    }
    if (f.kind == FrameKind::kDamaged) {
      out.skipped.push_back({f.begin, f.reason});
    } else {
      handle_payload(f.payload, f.begin, parse, out);
    }
    pos = f.begin + f.size;
  }
  return out;
}

nlohmann::json channel_json(const LmdChannel& c) {
  nlohmann::json j = {{"content", c.content},
                      {"bits", c.bits},
                      {"scale_factor", c.scale_factor},
                      {"scale_offset", c.scale_offset},
                      {"start_angle_deg", c.start_angle_deg()},
                      {"angular_step_deg", c.step_deg()},
                      {"count", c.values.size()}};
  if (c.is_distance()) {
    std::map<std::string, int> codes;  // e.g. {"0": 210, "2": 35}
    for (std::uint16_t v : c.values)
      if (v < kFirstRangeRaw) ++codes[std::to_string(v)];
    j["status_codes"] = codes;
  }
  return j;
}

}  // namespace

std::optional<TelegramHead> split_telegram(std::span<const std::uint8_t> payload) {
  const std::string_view t = as_text(payload);
  if (t.size() < 5 || t[0] != 's' || t[3] != ' ') return std::nullopt;
  TelegramHead h;
  h.type = std::string(t.substr(0, 3));
  const std::size_t sp = t.find(' ', 4);
  const std::size_t end = sp == std::string_view::npos ? t.size() : sp;
  h.name = std::string(t.substr(4, end - 4));
  for (char c : h.type + h.name)
    if (c <= ' ' || c >= 127) return std::nullopt;
  if (h.name.empty()) return std::nullopt;
  h.fields = payload.subspan(sp == std::string_view::npos ? t.size() : sp + 1);
  return h;
}

void ColaBFramer::append(std::span<const std::uint8_t> bytes) {
  buf_.insert(buf_.end(), bytes.begin(), bytes.end());
  extend_xor_prefix(prefix_, bytes);
}

void ColaBFramer::consume(std::size_t n) {
  head_ += n;
  // Compact only once the consumed part dominates: amortised O(1) per byte, where erasing the
  // front on every frame made a stream of damaged one-byte frames quadratic.
  if (head_ < 4096 || 2 * head_ < buf_.size()) return;
  buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(head_));
  head_ = 0;
  prefix_.clear();
  extend_xor_prefix(prefix_, buf_);
}

std::optional<std::vector<std::uint8_t>> ColaBFramer::next() {
  while (true) {
    const Frame f = find_frame_b(buf_, prefix_, head_);
    if (f.kind == FrameKind::kNone) {
      // Keep a possible partial magic at the end.
      const std::size_t keep = std::min<std::size_t>(buf_.size() - head_, 3);
      garbage_bytes_ += buf_.size() - head_ - keep;
      consume(buf_.size() - head_ - keep);
      return std::nullopt;
    }
    garbage_bytes_ += f.begin - head_;
    if (f.kind == FrameKind::kIncomplete) {
      consume(f.begin - head_);
      return std::nullopt;
    }
    if (f.kind == FrameKind::kDamaged) {
      ++damaged_;
      consume(f.begin + f.size - head_);
      continue;
    }
    std::vector<std::uint8_t> payload(f.payload.begin(), f.payload.end());
    consume(f.begin + f.size - head_);
    return payload;
  }
}

const LmdChannel* LmdScanData::first_distance() const {
  for (const auto* list : {&channels16, &channels8})
    for (const LmdChannel& c : *list)
      if (c.is_distance()) return &c;
  return nullptr;
}

std::optional<LmdScanData> parse_lmd_fields_b(std::span<const std::uint8_t> fields,
                                              std::string* why) {
  return parse_variants([&](int width) { return BinaryReader(fields, width); }, 2, why);
}

std::optional<LmdScanData> parse_lmd_fields_a(std::span<const std::uint8_t> fields,
                                              std::string* why) {
  return parse_variants([&](int) { return AsciiReader(fields); }, 1, why);
}

ColaDecodeResult decode_cola_b(std::span<const std::uint8_t> bytes) {
  std::vector<std::uint8_t> prefix;
  extend_xor_prefix(prefix, bytes);
  const auto find = [&prefix](std::span<const std::uint8_t> b, std::size_t from) {
    return find_frame_b(b, prefix, from);
  };
  return decode_stream(bytes, find, parse_lmd_fields_b);
}

ColaDecodeResult decode_cola_a(std::span<const std::uint8_t> bytes) {
  return decode_stream(bytes, find_frame_a, parse_lmd_fields_a);
}

std::vector<std::uint8_t> encode_lmd_payload_b(const LmdScanData& scan) {
  BinaryWriter w;
  const std::string head = scan.command_type + " LMDscandata ";
  w.out.assign(head.begin(), head.end());
  write_fields(w, scan);
  return std::move(w.out);
}

std::string encode_lmd_payload_a(const LmdScanData& scan) {
  AsciiWriter w;
  write_fields(w, scan);
  return scan.command_type + " LMDscandata " + w.out;
}

std::vector<std::uint8_t> frame_cola_b(std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> f{kStx, kStx, kStx, kStx};
  const auto n = static_cast<std::uint32_t>(payload.size());
  for (int shift = 24; shift >= 0; shift -= 8) f.push_back(static_cast<std::uint8_t>(n >> shift));
  std::uint8_t x = 0;
  for (std::uint8_t v : payload) x ^= v;
  f.insert(f.end(), payload.begin(), payload.end());
  f.push_back(x);
  return f;
}

std::string frame_cola_a(std::string_view payload) {
  std::string f;
  f.reserve(payload.size() + 2);
  f += static_cast<char>(kStx);
  f += payload;
  f += static_cast<char>(kEtx);
  return f;
}

PolarScan to_polar_scan(const LmdScanData& scan) {
  PolarScan out;
  const LmdChannel* d = scan.first_distance();
  if (!d) return out;
  out.beams.resize(d->values.size());
  const double start = d->start_angle_deg();
  const double step = d->step_deg();
  for (std::size_t i = 0; i < d->values.size(); ++i) {
    Beam& b = out.beams[i];
    b.angle_rad = deg2rad(start + static_cast<double>(i) * step);
    if (d->values[i] >= kFirstRangeRaw)
      b.range_mm = static_cast<double>(d->values[i]) * static_cast<double>(d->scale_factor) +
                   static_cast<double>(d->scale_offset);
  }
  return out;
}

nlohmann::json lmd_header_json(const LmdScanData& s) {
  nlohmann::json j = {{"command_type", s.command_type},
                      {"version", s.version},
                      {"device_number", s.device_number},
                      {"serial_number", s.serial_number},
                      {"device_status", s.device_status},
                      {"telegram_counter", s.telegram_counter},
                      {"scan_counter", s.scan_counter},
                      {"time_since_startup_us", s.time_since_startup_us},
                      {"time_of_transmission_us", s.time_of_transmission_us},
                      {"input_status", s.input_status},
                      {"output_status", s.output_status},
                      {"layer_angle_raw", s.layer_angle},
                      {"scan_frequency_hz", s.scan_frequency / 100.0},
                      {"measurement_frequency_raw", s.measurement_frequency}};
  nlohmann::json enc = nlohmann::json::array();
  for (const auto& e : s.encoders) enc.push_back({{"position", e.position}, {"speed", e.speed}});
  j["encoders"] = enc;
  nlohmann::json ch = nlohmann::json::array();
  for (const auto* list : {&s.channels16, &s.channels8})
    for (const LmdChannel& c : *list) ch.push_back(channel_json(c));
  j["channels"] = ch;
  if (s.position)
    j["position"] = {{"xyz", s.position->xyz},
                     {"rotation_xyz", s.position->rotation_xyz},
                     {"rotation_type", s.position->rotation_type}};
  if (s.device_name) j["device_name"] = *s.device_name;
  if (s.comment) j["comment"] = *s.comment;
  if (s.time)
    j["time"] = {{"year", s.time->year},
                 {"month", s.time->month},
                 {"day", s.time->day},
                 {"hour", s.time->hour},
                 {"minute", s.time->minute},
                 {"second", s.time->second},
                 {"microsecond", s.time->microsecond}};
  if (s.event)
    j["event"] = {{"type", s.event->type},
                  {"encoder_position", s.event->encoder_position},
                  {"time_us", s.event->time_us},
                  {"angle_deg", s.event->angle / 10000.0}};
  return j;
}

}  // namespace depal::io::sick
