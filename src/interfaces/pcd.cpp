#include "depal/interfaces/pcd.hpp"

#include <lzf.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::io {

static_assert(std::endian::native == std::endian::little, "PCD binary data is little-endian");

namespace {

// Caps that keep a hostile header from overflowing size arithmetic; real clouds are far smaller.
constexpr long long kMaxCount = 1 << 20;
constexpr long long kMaxDimension = 1LL << 31;
// LZF's densest code is 3 bytes for a 264-byte back reference, so no valid block expands more.
constexpr std::uint64_t kLzfMaxRatio = 88;

/// Blank-separated tokens; like PCL, '\r' separates too (stray CRs in CRLF files).
bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

std::vector<std::string_view> tokens(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    const size_t b = i;
    while (i < line.size() && !is_blank(line[i])) ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
  return out;
}

/// The line starting at pos without its "\n" or "\r\n"; advances pos past it.
std::string_view next_line(std::string_view bytes, size_t& pos) {
  const size_t nl = bytes.find('\n', pos);
  const size_t end = nl == std::string_view::npos ? bytes.size() : nl;
  std::string_view line = bytes.substr(pos, end - pos);
  pos = nl == std::string_view::npos ? bytes.size() : nl + 1;
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

const char* encoding_name(PcdEncoding e) {
  switch (e) {
    case PcdEncoding::ascii:
      return "ascii";
    case PcdEncoding::binary:
      return "binary";
    case PcdEncoding::binary_compressed:
      return "binary_compressed";
  }
  return "?";
}

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <typename T>
void store(std::uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

/// Reads one header; on return `pos` is the first byte of the data section.
class HeaderParser {
 public:
  HeaderParser(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  PcdHeader parse(size_t& pos) {
    while (true) {
      if (pos >= bytes_.size()) fail(0, "truncated header: no DATA line");
      ++line_no_;
      const auto t = tokens(next_line(bytes_, pos));
      if (t.empty() || t[0].front() == '#') continue;
      if (keyword(t)) break;  // DATA ends the header
    }
    validate();
    return h_;
  }

  int line_of(std::string_view key) const {
    for (const auto& [k, l] : seen_)
      if (k == key) return l;
    return 0;
  }

  [[noreturn]] void fail(int line, const std::string& what) const {
    throw InputError(name_, line, what);
  }

 private:
  long long integer(std::string_view tok, std::string_view key, long long lo, long long hi) const {
    const auto v = parse_int(tok);
    if (!v || *v < lo || *v > hi)
      fail(line_no_, std::string(key) + ": bad value '" + std::string(tok) +
                         "' (expected an integer in [" + std::to_string(lo) + ", " +
                         std::to_string(hi) + "])");
    return *v;
  }

  void expect_values(const std::vector<std::string_view>& t, size_t n) const {
    if (t.size() != n + 1)
      fail(line_no_, std::string(t[0]) + ": expected " + std::to_string(n) + " value(s), got " +
                         std::to_string(t.size() - 1));
  }

  /// Handles one header line; returns true for DATA.
  bool keyword(const std::vector<std::string_view>& t) {
    const std::string key(t[0]);
    static constexpr std::array<std::string_view, 10> known{
        "VERSION", "FIELDS", "COLUMNS", "SIZE",      "TYPE",
        "COUNT",   "WIDTH",  "HEIGHT",  "VIEWPOINT", "POINTS"};
    if (key != "DATA" && std::find(known.begin(), known.end(), key) == known.end())
      fail(line_no_, "unknown header keyword '" + key + "'");
    const std::string canonical = key == "COLUMNS" ? "FIELDS" : key;
    if (line_of(canonical) != 0) fail(line_no_, "duplicate " + canonical + " line");
    seen_.emplace_back(canonical, line_no_);
    const size_t n = t.size() - 1;
    if (canonical == "VERSION") {
      expect_values(t, 1);
      const std::string v(t[1]);
      if (v == "0.7" || v == ".7")
        h_.version = "0.7";
      else if (v == "0.6" || v == ".6")
        h_.version = "0.6";
      else
        fail(line_no_, "unsupported VERSION '" + v + "' (supported: 0.6, 0.7)");
    } else if (canonical == "FIELDS") {
      if (n == 0) fail(line_no_, "FIELDS: no field names");
      for (size_t i = 1; i < t.size(); ++i) {
        PcdField f;
        f.name = std::string(t[i]);
        if (f.name != "_" && h_.find(f.name) >= 0)
          fail(line_no_, "FIELDS: duplicate field '" + f.name + "'");
        h_.fields.push_back(f);
      }
    } else if (canonical == "SIZE" || canonical == "TYPE" || canonical == "COUNT") {
      if (h_.fields.empty()) fail(line_no_, canonical + " before FIELDS");
      expect_values(t, h_.fields.size());
      for (size_t i = 0; i < n; ++i) {
        PcdField& f = h_.fields[i];
        if (canonical == "SIZE") {
          f.size = static_cast<int>(integer(t[i + 1], "SIZE", 1, 8));
          if (f.size != 1 && f.size != 2 && f.size != 4 && f.size != 8)
            fail(line_no_,
                 "SIZE: unsupported size " + std::to_string(f.size) + " of field '" + f.name + "'");
        } else if (canonical == "TYPE") {
          if (t[i + 1].size() != 1 ||
              std::string_view("FUI").find(t[i + 1][0]) == std::string_view::npos)
            fail(line_no_, "TYPE: unsupported type '" + std::string(t[i + 1]) + "' of field '" +
                               f.name + "' (expected F, U or I)");
          f.type = t[i + 1][0];
        } else {
          f.count = static_cast<int>(integer(t[i + 1], "COUNT", 1, kMaxCount));
        }
      }
    } else if (canonical == "WIDTH") {
      expect_values(t, 1);
      h_.width = static_cast<int>(integer(t[1], "WIDTH", 0, kMaxDimension - 1));
    } else if (canonical == "HEIGHT") {
      expect_values(t, 1);
      h_.height = static_cast<int>(integer(t[1], "HEIGHT", 0, kMaxDimension - 1));
    } else if (canonical == "VIEWPOINT") {
      expect_values(t, 7);
      for (size_t i = 0; i < 7; ++i) {
        const auto v = parse_double(t[i + 1]);
        if (!v || !std::isfinite(*v))
          fail(line_no_, "VIEWPOINT: bad value '" + std::string(t[i + 1]) + "'");
        h_.viewpoint[i] = *v;
      }
    } else if (canonical == "POINTS") {
      expect_values(t, 1);
      points_ = static_cast<std::size_t>(
          integer(t[1], "POINTS", 0, std::numeric_limits<long long>::max()));
    } else {  // DATA
      expect_values(t, 1);
      if (t[1] == "ascii")
        h_.encoding = PcdEncoding::ascii;
      else if (t[1] == "binary")
        h_.encoding = PcdEncoding::binary;
      else if (t[1] == "binary_compressed")
        h_.encoding = PcdEncoding::binary_compressed;
      else
        fail(line_no_, "unsupported DATA '" + std::string(t[1]) +
                           "' (expected ascii, binary or binary_compressed)");
      return true;
    }
    return false;
  }

  void validate() {
    const int data_line = line_of("DATA");
    if (h_.fields.empty()) fail(data_line, "header has no FIELDS line");
    for (const char* k : {"SIZE", "TYPE"})
      if (line_of(k) == 0) fail(data_line, std::string("header has no ") + k + " line");
    if (line_of("WIDTH") == 0) fail(data_line, "header has no WIDTH line");
    for (const PcdField& f : h_.fields)
      if (f.type == 'F' && f.size != 4 && f.size != 8)
        fail(line_of("TYPE"),
             "field '" + f.name + "': TYPE F needs SIZE 4 or 8, got " + std::to_string(f.size));
    std::size_t offset = 0;
    for (PcdField& f : h_.fields) {
      f.offset = offset;
      offset += f.bytes();
    }
    const auto wh = static_cast<std::uint64_t>(h_.width) * static_cast<std::uint64_t>(h_.height);
    if (line_of("POINTS") == 0) {
      h_.points = wh;
    } else {
      h_.points = points_;
      if (points_ != wh)
        fail(line_of("POINTS"), "POINTS " + std::to_string(points_) + " != WIDTH " +
                                    std::to_string(h_.width) + " x HEIGHT " +
                                    std::to_string(h_.height));
    }
  }

  std::string_view bytes_;
  const std::string& name_;
  PcdHeader h_;
  std::size_t points_ = 0;
  int line_no_ = 0;
  std::vector<std::pair<std::string, int>> seen_;
};

/// PCL stores packed colours in F4 fields named rgb/rgba and writes them in ascii as the uint32
/// bit pattern; this reader accepts that (an integer token) and ordinary floats.
bool is_packed_colour(const PcdField& f) {
  return f.type == 'F' && f.size == 4 && (f.name == "rgb" || f.name == "rgba");
}

/// A float/double token; values too small for T round to a denormal or zero (as printf'ed
/// denormals from other writers can be), values too large are refused.
template <typename T>
bool parse_float(const char* b, const char* e, std::uint8_t* out) {
  T v = 0;
  auto r = std::from_chars(b, e, v);
  if (r.ec == std::errc::result_out_of_range) {
    long double wide = 0;
    r = std::from_chars(b, e, wide);
    if (r.ec != std::errc() || std::abs(wide) > std::numeric_limits<T>::max()) return false;
    v = static_cast<T>(wide);
  } else if (r.ec != std::errc()) {
    return false;
  }
  if (r.ptr != e) return false;
  store(out, v);
  return true;
}

/// Parses one ASCII token into the field's binary representation at `out`.
bool parse_token(std::string_view tok, const PcdField& f, std::uint8_t* out) {
  const char* b = tok.data();
  const char* e = tok.data() + tok.size();
  if (b != e && *b == '+') {
    ++b;
    if (b != e && *b == '-') return false;  // "+-5"
  }
  if (f.type == 'F') {
    if (is_packed_colour(f) && tok.find_first_of(".eEnN") == std::string_view::npos &&
        tok.front() != '-') {
      std::uint32_t bits = 0;
      const auto r = std::from_chars(b, e, bits);
      if (r.ec != std::errc() || r.ptr != e) return false;
      store(out, bits);
      return true;
    }
    return f.size == 4 ? parse_float<float>(b, e, out) : parse_float<double>(b, e, out);
  }
  if (f.type == 'U') {
    std::uint64_t v = 0;
    const auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || r.ptr != e) return false;
    if (f.size < 8 && v >> (8 * f.size) != 0) return false;
    std::memcpy(out, &v, static_cast<size_t>(f.size));  // little-endian: the low bytes
    return true;
  }
  std::int64_t v = 0;
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || r.ptr != e) return false;
  if (f.size < 8) {
    const std::int64_t lim = std::int64_t{1} << (8 * f.size - 1);
    if (v < -lim || v >= lim) return false;
  }
  std::memcpy(out, &v, static_cast<size_t>(f.size));  // two's complement: the low bytes
  return true;
}

void parse_ascii(std::string_view body, int first_line, const HeaderParser& hp, PcdCloud& cloud) {
  const PcdHeader& h = cloud.header;
  const std::size_t step = h.point_step();
  std::size_t values_per_point = 0;
  for (const PcdField& f : h.fields) values_per_point += static_cast<std::size_t>(f.count);
  // Every value takes at least one character plus a separator: reserve no more than can be there.
  cloud.data.reserve(std::min(h.points, (body.size() + 1) / 2 / values_per_point) * step);
  std::size_t point = 0;
  size_t pos = 0;
  int line_no = first_line - 1;
  while (pos < body.size()) {
    ++line_no;
    const auto t = tokens(next_line(body, pos));
    if (t.empty()) continue;
    if (point >= h.points)
      hp.fail(line_no, "more data lines than POINTS " + std::to_string(h.points));
    if (t.size() != values_per_point)
      hp.fail(line_no, "expected " + std::to_string(values_per_point) + " values, got " +
                           std::to_string(t.size()));
    cloud.data.resize((point + 1) * step);
    std::uint8_t* rec = cloud.data.data() + point * step;
    size_t k = 0;
    for (const PcdField& f : h.fields)
      for (int c = 0; c < f.count; ++c, ++k)
        if (!parse_token(t[k], f, rec + f.offset + static_cast<size_t>(c * f.size)))
          hp.fail(line_no, "bad value '" + std::string(t[k]) + "' for field '" + f.name + "' (" +
                               std::string(1, f.type) + std::to_string(f.size) + ")");
    ++point;
  }
  if (point != h.points)
    hp.fail(line_no, "truncated ascii data: POINTS " + std::to_string(h.points) + ", found " +
                         std::to_string(point) + " data lines");
}

void parse_compressed(std::string_view body, const HeaderParser& hp, PcdCloud& cloud) {
  const PcdHeader& h = cloud.header;
  const std::size_t raw_size = h.points * h.point_step();
  if (body.size() < 8)
    hp.fail(0, "truncated binary_compressed data: missing the 8-byte size header");
  const auto comp = load<std::uint32_t>(reinterpret_cast<const std::uint8_t*>(body.data()));
  const auto raw = load<std::uint32_t>(reinterpret_cast<const std::uint8_t*>(body.data()) + 4);
  if (comp > body.size() - 8)
    hp.fail(0, "truncated binary_compressed data: compressed size " + std::to_string(comp) +
                   " but only " + std::to_string(body.size() - 8) + " bytes follow");
  if (raw != raw_size)
    hp.fail(0, "binary_compressed: uncompressed size " + std::to_string(raw) +
                   " != POINTS x point size = " + std::to_string(raw_size));
  if (raw_size == 0) return;
  if (static_cast<std::uint64_t>(comp) * kLzfMaxRatio < raw)
    hp.fail(0, "binary_compressed: " + std::to_string(comp) + " compressed bytes cannot hold " +
                   std::to_string(raw) + " bytes");
  std::vector<std::uint8_t> field_major(raw_size);
  const unsigned got = lzf_decompress(body.data() + 8, comp, field_major.data(), raw);
  if (got != raw)
    hp.fail(0, "binary_compressed: corrupt LZF data (decompressed " + std::to_string(got) + " of " +
                   std::to_string(raw) + " bytes)");
  // Field-major (all of field 0, then all of field 1, ...) to packed point records.
  cloud.data.resize(raw_size);
  const std::size_t step = h.point_step();
  const std::uint8_t* src = field_major.data();
  for (const PcdField& f : h.fields) {
    const std::size_t fb = f.bytes();
    for (std::size_t i = 0; i < h.points; ++i, src += fb)
      std::memcpy(&cloud.data[i * step + f.offset], src, fb);
  }
}

void append_value(std::string& out, const PcdField& f, const std::uint8_t* p) {
  char buf[64];
  std::to_chars_result r{buf, std::errc()};
  if (is_packed_colour(f)) {
    r = std::to_chars(buf, buf + sizeof buf, load<std::uint32_t>(p));
  } else if (f.type == 'F') {
    const double probe = f.size == 4 ? load<float>(p) : load<double>(p);
    if (std::isnan(probe)) {
      out += "nan";
      return;
    }
    r = f.size == 4 ? std::to_chars(buf, buf + sizeof buf, load<float>(p))
                    : std::to_chars(buf, buf + sizeof buf, load<double>(p));
  } else if (f.type == 'U') {
    std::uint64_t v = 0;
    std::memcpy(&v, p, static_cast<size_t>(f.size));
    r = std::to_chars(buf, buf + sizeof buf, v);
  } else {
    std::int64_t v = 0;
    std::memcpy(&v, p, static_cast<size_t>(f.size));
    const int shift = 64 - 8 * f.size;  // sign-extend the low bytes
    v = static_cast<std::int64_t>(static_cast<std::uint64_t>(v) << shift) >> shift;
    r = std::to_chars(buf, buf + sizeof buf, v);
  }
  out.append(buf, r.ptr);
}

std::string header_text(const PcdHeader& h, PcdEncoding encoding) {
  std::string s = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n";
  const auto row = [&](const char* key, const auto& item) {
    s.append(key);
    for (const PcdField& f : h.fields) s.append(" ").append(item(f));
    s.append("\n");
  };
  row("FIELDS", [](const PcdField& f) { return f.name; });
  row("SIZE", [](const PcdField& f) { return std::to_string(f.size); });
  row("TYPE", [](const PcdField& f) { return std::string(1, f.type); });
  row("COUNT", [](const PcdField& f) { return std::to_string(f.count); });
  s.append("WIDTH ")
      .append(std::to_string(h.width))
      .append("\nHEIGHT ")
      .append(std::to_string(h.height));
  s.append("\nVIEWPOINT");
  for (double v : h.viewpoint) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    s.append(" ").append(buf, r.ptr);
  }
  s.append("\nPOINTS ")
      .append(std::to_string(h.points))
      .append("\nDATA ")
      .append(encoding_name(encoding));
  s.append("\n");
  return s;
}

/// One element of field f at p, as double.
double decode(const PcdField& f, const std::uint8_t* p) {
  switch (f.type) {
    case 'F':
      return f.size == 4 ? static_cast<double>(load<float>(p)) : load<double>(p);
    case 'U':
      switch (f.size) {
        case 1:
          return *p;
        case 2:
          return load<std::uint16_t>(p);
        case 4:
          return load<std::uint32_t>(p);
        default:
          return static_cast<double>(load<std::uint64_t>(p));
      }
    default:
      switch (f.size) {
        case 1:
          return load<std::int8_t>(p);
        case 2:
          return load<std::int16_t>(p);
        case 4:
          return load<std::int32_t>(p);
        default:
          return static_cast<double>(load<std::int64_t>(p));
      }
  }
}

}  // namespace

std::size_t PcdHeader::point_step() const {
  std::size_t s = 0;
  for (const PcdField& f : fields) s += f.bytes();
  return s;
}

int PcdHeader::find(std::string_view name) const {
  for (size_t i = 0; i < fields.size(); ++i)
    if (fields[i].name == name) return static_cast<int>(i);
  return -1;
}

double PcdCloud::value(std::size_t point, int field, int element) const {
  const PcdField& f = header.fields.at(static_cast<size_t>(field));
  if (point >= header.points || element < 0 || element >= f.count)
    throw std::out_of_range("PcdCloud::value");
  return decode(f, data.data() + point * header.point_step() + f.offset +
                       static_cast<size_t>(element * f.size));
}

PcdCloud parse_pcd_raw(std::string_view bytes, const std::string& name) {
  HeaderParser hp(bytes, name);
  size_t pos = 0;
  PcdCloud cloud;
  cloud.header = hp.parse(pos);
  const PcdHeader& h = cloud.header;
  const std::string_view body = bytes.substr(pos);
  const std::size_t step = h.point_step();
  switch (h.encoding) {
    case PcdEncoding::ascii:
      parse_ascii(body, hp.line_of("DATA") + 1, hp, cloud);
      break;
    case PcdEncoding::binary:
      if (h.points > body.size() / step)
        hp.fail(0, "truncated binary data: POINTS " + std::to_string(h.points) + " x " +
                       std::to_string(step) + " bytes, but only " + std::to_string(body.size()) +
                       " bytes follow the header");
      cloud.data.assign(body.begin(), body.begin() + static_cast<std::ptrdiff_t>(h.points * step));
      break;
    case PcdEncoding::binary_compressed:
      if (h.points > std::numeric_limits<std::uint32_t>::max() / step)
        hp.fail(hp.line_of("POINTS"), "binary_compressed: POINTS x point size exceeds 4 GiB");
      parse_compressed(body, hp, cloud);
      break;
  }
  return cloud;
}

OrganizedCloud parse_pcd(std::string_view bytes, const std::string& name) {
  const PcdCloud raw = parse_pcd_raw(bytes, name);
  const PcdHeader& h = raw.header;
  std::array<int, 3> xyz{};
  for (int k = 0; k < 3; ++k) {
    const std::string axis(1, static_cast<char>('x' + k));
    xyz[k] = h.find(axis);
    if (xyz[k] < 0)
      throw InputError(name, 0, "no field '" + axis + "' (FIELDS must include x y z)");
  }
  const int label = h.find("label");
  if (label >= 0) {
    const PcdField& f = h.fields[static_cast<size_t>(label)];
    if (f.type == 'F' || f.count != 1 || f.size > 4)
      throw InputError(name, 0,
                       "field 'label' must be an integer of at most 4 bytes with COUNT 1, got " +
                           std::string(1, f.type) + std::to_string(f.size) + " x " +
                           std::to_string(f.count));
  }
  OrganizedCloud cloud;
  cloud.width = h.width;
  cloud.height = h.height;
  cloud.points_mm.resize(h.points);
  if (label >= 0) cloud.label.resize(h.points);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t step = h.point_step();
  const PcdField& fx = h.fields[static_cast<size_t>(xyz[0])];
  const PcdField& fy = h.fields[static_cast<size_t>(xyz[1])];
  const PcdField& fz = h.fields[static_cast<size_t>(xyz[2])];
  const PcdField* fl = label >= 0 ? &h.fields[static_cast<size_t>(label)] : nullptr;
  for (std::size_t i = 0; i < h.points; ++i) {
    const std::uint8_t* rec = raw.data.data() + i * step;
    const Vec3 p(decode(fx, rec + fx.offset), decode(fy, rec + fy.offset),
                 decode(fz, rec + fz.offset));
    cloud.points_mm[i] = p.allFinite() ? Vec3(1000.0 * p) : Vec3(nan, nan, nan);
    if (fl) {
      const double l = decode(*fl, rec + fl->offset);
      if (l < 0)
        throw InputError(name, 0,
                         "negative label " + std::to_string(l) + " at point " + std::to_string(i));
      cloud.label[i] = static_cast<std::uint32_t>(l);
    }
  }
  return cloud;
}

OrganizedCloud read_pcd(const std::string& path) {
  return parse_pcd(read_file(path), path);
}

PcdCloud read_pcd_raw(const std::string& path) {
  return parse_pcd_raw(read_file(path), path);
}

PcdCloud to_pcd(const OrganizedCloud& cloud) {
  const std::size_t n =
      static_cast<std::size_t>(cloud.width) * static_cast<std::size_t>(cloud.height);
  if (cloud.points_mm.size() != n || (!cloud.label.empty() && cloud.label.size() != n))
    throw std::invalid_argument("to_pcd: point/label count does not match width x height");
  PcdCloud out;
  PcdHeader& h = out.header;
  h.width = cloud.width;
  h.height = cloud.height;
  h.points = n;
  for (const char* name : {"x", "y", "z"}) h.fields.push_back(PcdField{name, 4, 'F', 1, 0});
  if (!cloud.label.empty()) h.fields.push_back(PcdField{"label", 4, 'U', 1, 0});
  std::size_t offset = 0;
  for (PcdField& f : h.fields) {
    f.offset = offset;
    offset += f.bytes();
  }
  const std::size_t step = h.point_step();
  out.data.resize(n * step);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t* rec = out.data.data() + i * step;
    for (int k = 0; k < 3; ++k)
      store(rec + 4 * k, static_cast<float>(cloud.points_mm[i][k] / 1000.0));
    if (!cloud.label.empty()) store(rec + 12, cloud.label[i]);
  }
  return out;
}

std::string format_pcd(const PcdCloud& cloud, PcdEncoding encoding) {
  const PcdHeader& h = cloud.header;
  const std::size_t step = h.point_step();
  if (cloud.data.size() != h.points * step)
    throw std::invalid_argument("format_pcd: data size does not match POINTS x point size");
  std::string out = header_text(h, encoding);
  switch (encoding) {
    case PcdEncoding::ascii:
      for (std::size_t i = 0; i < h.points; ++i) {
        const std::uint8_t* rec = cloud.data.data() + i * step;
        bool first = true;
        for (const PcdField& f : h.fields)
          for (int c = 0; c < f.count; ++c) {
            if (!first) out += ' ';
            first = false;
            append_value(out, f, rec + f.offset + static_cast<size_t>(c * f.size));
          }
        out += '\n';
      }
      break;
    case PcdEncoding::binary:
      out.append(reinterpret_cast<const char*>(cloud.data.data()), cloud.data.size());
      break;
    case PcdEncoding::binary_compressed: {
      const std::size_t raw = cloud.data.size();
      if (raw > std::numeric_limits<std::uint32_t>::max())
        throw std::invalid_argument("format_pcd: binary_compressed data exceeds 4 GiB");
      std::vector<std::uint8_t> field_major(raw);
      std::uint8_t* dst = field_major.data();
      for (const PcdField& f : h.fields) {
        const std::size_t fb = f.bytes();
        for (std::size_t i = 0; i < h.points; ++i, dst += fb)
          std::memcpy(dst, &cloud.data[i * step + f.offset], fb);
      }
      // LZF never expands by more than one control byte per 32 literals.
      std::vector<std::uint8_t> comp(raw + raw / 32 + 16);
      const unsigned n = raw == 0 ? 0
                                  : lzf_compress(field_major.data(), static_cast<unsigned>(raw),
                                                 comp.data(), static_cast<unsigned>(comp.size()));
      if (raw != 0 && n == 0) throw std::runtime_error("format_pcd: LZF compression failed");
      std::uint8_t sizes[8];
      store(sizes, static_cast<std::uint32_t>(n));
      store(sizes + 4, static_cast<std::uint32_t>(raw));
      out.append(reinterpret_cast<const char*>(sizes), 8);
      out.append(reinterpret_cast<const char*>(comp.data()), n);
      break;
    }
  }
  return out;
}

void write_pcd(const std::string& path, const OrganizedCloud& cloud, PcdEncoding encoding) {
  write_file_atomic(path, format_pcd(to_pcd(cloud), encoding));
}

void write_pcd_raw(const std::string& path, const PcdCloud& cloud, PcdEncoding encoding) {
  write_file_atomic(path, format_pcd(cloud, encoding));
}

}  // namespace depal::io
