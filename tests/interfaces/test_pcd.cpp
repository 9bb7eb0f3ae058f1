#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>

#include "depal/interfaces/error.hpp"
#include "depal/interfaces/pcd.hpp"
#include "depal/interfaces/text.hpp"
#include "support/shared_data.hpp"

namespace depal::io {
namespace {

namespace fs = std::filesystem;

std::string error_of(const std::string& bytes) {
  try {
    parse_pcd(bytes, "c.pcd");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::vector<fs::path> real_clouds() {
  std::vector<fs::path> out;
  for (const char* sub : {"mosd", "kinect_frames"}) {
    const fs::path dir = test::shared_data(sub);
    if (dir.empty()) continue;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".pcd") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// NaN-aware bitwise equality of two raw clouds (ascii canonicalises NaN payloads).
void expect_same_values(const PcdCloud& a, const PcdCloud& b) {
  ASSERT_EQ(a.header.points, b.header.points);
  ASSERT_EQ(a.header.fields.size(), b.header.fields.size());
  ASSERT_EQ(a.data.size(), b.data.size());
  if (a.data == b.data) return;
  for (std::size_t i = 0; i < a.header.points; ++i)
    for (int f = 0; f < static_cast<int>(a.header.fields.size()); ++f)
      for (int c = 0; c < a.header.fields[static_cast<size_t>(f)].count; ++c) {
        const double va = a.value(i, f, c), vb = b.value(i, f, c);
        if (std::isnan(va) && std::isnan(vb)) continue;
        ASSERT_EQ(va, vb) << "point " << i << " field " << f << " element " << c;
        ASSERT_EQ(std::signbit(va), std::signbit(vb));
      }
}

void expect_same_cloud(const OrganizedCloud& a, const OrganizedCloud& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  ASSERT_EQ(a.points_mm.size(), b.points_mm.size());
  EXPECT_EQ(a.label, b.label);
  for (size_t i = 0; i < a.points_mm.size(); ++i) {
    ASSERT_EQ(OrganizedCloud::valid(a.points_mm[i]), OrganizedCloud::valid(b.points_mm[i])) << i;
    if (OrganizedCloud::valid(a.points_mm[i])) {
      ASSERT_EQ(a.points_mm[i], b.points_mm[i]) << i;
    }
  }
}

constexpr PcdEncoding kEncodings[] = {PcdEncoding::ascii, PcdEncoding::binary,
                                      PcdEncoding::binary_compressed};

// A cloud with every TYPE/SIZE combination, COUNT > 1, extreme values, NaN and -0.
PcdCloud every_type_cloud() {
  PcdCloud c;
  PcdHeader& h = c.header;
  h.width = 5;
  h.height = 3;
  h.points = 15;
  h.viewpoint = {0.25, -1.5, 3, 0, 1, 0, 0};
  const std::vector<std::tuple<const char*, int, char, int>> spec{
      {"f4", 4, 'F', 1},  {"f8", 8, 'F', 1}, {"u1", 1, 'U', 1},  {"u2", 2, 'U', 1},
      {"u4", 4, 'U', 1},  {"u8", 8, 'U', 1}, {"i1", 1, 'I', 1},  {"i2", 2, 'I', 1},
      {"i4", 4, 'I', 1},  {"i8", 8, 'I', 1}, {"vec", 4, 'F', 3}, {"hist", 2, 'U', 4},
      {"rgba", 4, 'F', 1}};
  std::size_t offset = 0;
  for (const auto& [name, size, type, count] : spec) {
    h.fields.push_back(PcdField{name, size, type, count, offset});
    offset += static_cast<size_t>(size * count);
  }
  c.data.resize(h.points * h.point_step());
  std::mt19937_64 rng(7);
  for (auto& b : c.data) b = static_cast<std::uint8_t>(rng());
  // Make some float values special and the rest finite (random bits could be NaN/inf anyway).
  for (std::size_t i = 0; i < h.points; ++i) {
    std::uint8_t* rec = c.data.data() + i * h.point_step();
    const float f4 =
        i == 0   ? std::numeric_limits<float>::quiet_NaN()
        : i == 1 ? -0.0f
        : i == 2 ? std::numeric_limits<float>::denorm_min()
                 : static_cast<float>(std::ldexp(static_cast<double>(rng() % 100000), -7 - int(i)));
    const double f8 = i == 3 ? std::numeric_limits<double>::infinity()
                             : static_cast<double>(rng()) / 3.0 * (i % 2 ? -1 : 1);
    std::memcpy(rec, &f4, 4);
    std::memcpy(rec + 4, &f8, 8);
    for (int k = 0; k < 3; ++k) {
      const float v = static_cast<float>(i) * 0.1f + static_cast<float>(k);
      std::memcpy(rec + h.fields[10].offset + 4 * k, &v, 4);
    }
  }
  return c;
}

TEST(Pcd, EveryTypeRoundTripsExactlyInAllEncodings) {
  const PcdCloud c = every_type_cloud();
  for (PcdEncoding e : kEncodings) {
    SCOPED_TRACE(static_cast<int>(e));
    const std::string bytes = format_pcd(c, e);
    const PcdCloud back = parse_pcd_raw(bytes, "t.pcd");
    EXPECT_EQ(back.header.encoding, e);
    EXPECT_EQ(back.header.width, 5);
    EXPECT_EQ(back.header.height, 3);
    EXPECT_EQ(back.header.viewpoint, c.header.viewpoint);
    for (size_t f = 0; f < c.header.fields.size(); ++f) {
      EXPECT_EQ(back.header.fields[f].name, c.header.fields[f].name);
      EXPECT_EQ(back.header.fields[f].offset, c.header.fields[f].offset);
    }
    expect_same_values(c, back);
    // Writing what was read gives the same bytes again.
    EXPECT_EQ(format_pcd(back, e), bytes);
  }
}

TEST(Pcd, IntegerExtremesSurviveAscii) {
  const PcdCloud c = every_type_cloud();
  const PcdCloud back = parse_pcd_raw(format_pcd(c, PcdEncoding::ascii), "t.pcd");
  // A packed colour keeps its exact bits (random here: some are NaN or integral float patterns).
  const std::size_t rgba = c.header.fields[12].offset;
  for (std::size_t i = 0; i < c.header.points; ++i) {
    const std::size_t at = i * c.header.point_step() + rgba;
    EXPECT_EQ(std::memcmp(&c.data[at], &back.data[at], 4), 0) << i;
  }
  // Random bytes cover the full range of every integer type; check the decoding is two's
  // complement.
  for (std::size_t i = 0; i < c.header.points; ++i) {
    const std::uint8_t* rec = c.data.data() + i * c.header.point_step();
    std::int8_t i1;
    std::memcpy(&i1, rec + c.header.fields[6].offset, 1);
    EXPECT_EQ(back.value(i, 6), i1);
    std::uint64_t u8;
    std::memcpy(&u8, rec + c.header.fields[5].offset, 8);
    EXPECT_EQ(back.value(i, 5), static_cast<double>(u8));
  }
}

TEST(Pcd, AsciiAnyFieldOrderAndExtraFields) {
  const std::string text =
      "# .PCD v0.7 - Point Cloud Data file format\r\n"
      "VERSION 0.7\r\n"
      "FIELDS rgb normal_x z label x intensity y\r\r\n"
      "SIZE 4 4 8 2 4 1 4\n"
      "TYPE F F F U F U F\n"
      "COUNT 1 1 1 1 1 1 1\n"
      "WIDTH 2\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n"
      "4278190335 0.5 1.5 3 0.25 7 -0.125\n"
      "0 0 nan 0 nan 0 nan\n"
      "\n"
      "1.5e-3 1 2 65535 -1 255 1\n"
      "0 0 1 9 inf 0 0\n";
  const OrganizedCloud c = parse_pcd(text, "c.pcd");
  ASSERT_EQ(c.width, 2);
  ASSERT_EQ(c.height, 2);
  ASSERT_EQ(c.points_mm.size(), 4u);
  EXPECT_EQ(c.at(0, 0), Vec3(250, -125, 1500));
  EXPECT_FALSE(OrganizedCloud::valid(c.at(0, 1)));
  EXPECT_EQ(c.at(1, 0), Vec3(-1000, 1000, 2000));
  EXPECT_FALSE(OrganizedCloud::valid(c.at(1, 1)));  // x = inf: the whole point is invalid
  EXPECT_TRUE(c.at(1, 1).array().isNaN().all());
  EXPECT_EQ(c.label, (std::vector<std::uint32_t>{3, 0, 65535, 9}));
  // The packed colour written as an integer keeps its bits.
  const PcdCloud raw = parse_pcd_raw(text, "c.pcd");
  std::uint32_t bits;
  std::memcpy(&bits, raw.data.data(), 4);
  EXPECT_EQ(bits, 4278190335u);
}

TEST(Pcd, Version06WithoutViewpointAndImplicitPoints) {
  const std::string text =
      "VERSION .6\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nDATA ascii\n1 2 3\n4 5 6\n7 8 "
      "9\n";
  const PcdCloud raw = parse_pcd_raw(text, "c.pcd");
  EXPECT_EQ(raw.header.version, "0.6");
  EXPECT_EQ(raw.header.points, 3u);
  EXPECT_EQ(raw.header.height, 1);
  const OrganizedCloud c = parse_pcd(text, "c.pcd");
  EXPECT_EQ(c.at(0, 2), Vec3(7000, 8000, 9000));
  EXPECT_TRUE(c.label.empty());
}

TEST(Pcd, PaddingFieldsAndDoubleCoordinatesInBinary) {
  std::string text =
      "VERSION 0.7\nFIELDS _ x y z _\nSIZE 1 8 8 8 4\nTYPE U F F F U\nCOUNT 3 1 1 1 1\n"
      "WIDTH 1\nHEIGHT 2\nPOINTS 2\nDATA binary\n";
  for (int i = 0; i < 2; ++i) {
    text += std::string(3, '\x55');
    for (double v : {0.001 * (i + 1), -2.5, 1e3}) text.append(reinterpret_cast<const char*>(&v), 8);
    text += std::string(4, '\x66');
  }
  const OrganizedCloud c = parse_pcd(text, "c.pcd");
  ASSERT_EQ(c.height, 2);
  EXPECT_EQ(c.at(1, 0), Vec3(2, -2500, 1e6));
}

TEST(Pcd, OrganizedCloudRoundTripsExactlyInAllEncodings) {
  OrganizedCloud c;
  c.width = 7;
  c.height = 4;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-3000, 3000);
  for (int i = 0; i < c.width * c.height; ++i) {
    c.points_mm.push_back(i % 5 == 0 ? Vec3::Constant(std::numeric_limits<double>::quiet_NaN())
                                     : Vec3(u(rng), u(rng), u(rng)));
    c.label.push_back(static_cast<std::uint32_t>(i * 1000003));
  }
  // Files hold float metres: the first write rounds to float, from then on everything is exact.
  const OrganizedCloud once = parse_pcd(format_pcd(to_pcd(c), PcdEncoding::binary), "c.pcd");
  for (size_t i = 0; i < c.points_mm.size(); ++i)
    if (OrganizedCloud::valid(c.points_mm[i])) {
      EXPECT_LT((once.points_mm[i] - c.points_mm[i]).norm(), 1e-3);
    }
  for (PcdEncoding e : kEncodings) {
    const std::string bytes = format_pcd(to_pcd(once), e);
    expect_same_cloud(once, parse_pcd(bytes, "c.pcd"));
  }
}

TEST(Pcd, WriteAndReadFile) {
  const fs::path dir = fs::temp_directory_path() / ("depal_pcd_" + std::to_string(::getpid()));
  OrganizedCloud c;
  c.width = 2;
  c.height = 1;
  c.points_mm = {Vec3(1, 2, 3), Vec3(-500, 250, 1000)};
  write_pcd((dir / "sub" / "a.pcd").string(), c);
  const OrganizedCloud back = read_pcd((dir / "sub" / "a.pcd").string());
  expect_same_cloud(parse_pcd(format_pcd(to_pcd(c), PcdEncoding::binary), "x"), back);
  EXPECT_EQ(read_pcd_raw((dir / "sub" / "a.pcd").string()).header.encoding, PcdEncoding::binary);
  try {
    read_pcd((dir / "missing.pcd").string());
    ADD_FAILURE() << "no error for a missing file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.pcd"), std::string::npos);
  }
  fs::remove_all(dir);
}

const std::string kHead = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

TEST(Pcd, BadHeadersNameTheLine) {
  const auto err = [](const std::string& s) { return error_of(s); };
  EXPECT_EQ(err(""), "c.pcd: truncated header: no DATA line");
  EXPECT_EQ(err(kHead + "WIDTH 1\nHEIGHT 1\n"), "c.pcd: truncated header: no DATA line");
  EXPECT_EQ(err("VERSION 0.5\n"), "c.pcd:1: unsupported VERSION '0.5' (supported: 0.6, 0.7)");
  EXPECT_EQ(err(kHead + "WIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA binary\n"),
            "c.pcd:8: POINTS 3 != WIDTH 2 x HEIGHT 1");
  EXPECT_EQ(err("FIELDS x y z\nSIZE 4 4\n"), "c.pcd:2: SIZE: expected 3 value(s), got 2");
  EXPECT_EQ(err("FIELDS x y z\nSIZE 4 4 3\n"), "c.pcd:2: SIZE: unsupported size 3 of field 'z'");
  EXPECT_EQ(err("FIELDS x y z\nTYPE F F D\n"),
            "c.pcd:2: TYPE: unsupported type 'D' of field 'z' (expected F, U or I)");
  EXPECT_EQ(err("FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nWIDTH 1\nDATA ascii\n"),
            "c.pcd:3: field 'z': TYPE F needs SIZE 4 or 8, got 2");
  EXPECT_EQ(err("SIZE 4\n"), "c.pcd:1: SIZE before FIELDS");
  EXPECT_EQ(err("FIELDS x x\n"), "c.pcd:1: FIELDS: duplicate field 'x'");
  EXPECT_EQ(err(kHead + "WIDTH -1\n"),
            "c.pcd:6: WIDTH: bad value '-1' (expected an integer in [0, 2147483647])");
  EXPECT_EQ(err(kHead + "WIDTH 1\nWIDTH 1\n"), "c.pcd:7: duplicate WIDTH line");
  EXPECT_EQ(err(kHead + "COLOUR 1\n"), "c.pcd:6: unknown header keyword 'COLOUR'");
  EXPECT_EQ(err(kHead + "WIDTH 1\nDATA lz4\n"),
            "c.pcd:7: unsupported DATA 'lz4' (expected ascii, binary or binary_compressed)");
  EXPECT_EQ(err("FIELDS x y z\nTYPE F F F\nWIDTH 1\nDATA ascii\n"),
            "c.pcd:4: header has no SIZE line");
  EXPECT_EQ(err(kHead + "DATA ascii\n"), "c.pcd:6: header has no WIDTH line");
  EXPECT_EQ(err(kHead + "WIDTH 1\nVIEWPOINT 0 0 0 1 0 0\n"),
            "c.pcd:7: VIEWPOINT: expected 7 value(s), got 6");
  EXPECT_EQ(err("VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n0 0\n"),
            "c.pcd: no field 'z' (FIELDS must include x y z)");
  EXPECT_EQ(err("VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 1\nDATA "
                "ascii\n0 0 0 1\n"),
            "c.pcd: field 'label' must be an integer of at most 4 bytes with COUNT 1, got F4 x 1");
}

TEST(Pcd, BadAsciiData) {
  const std::string h = kHead + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n";
  EXPECT_EQ(error_of(h + "1 2 3\n"),
            "c.pcd:10: truncated ascii data: POINTS 2, found 1 data lines");
  EXPECT_EQ(error_of(h + "1 2 3\n4 5\n"), "c.pcd:11: expected 3 values, got 2");
  EXPECT_EQ(error_of(h + "1 2 3\n4 5 6\n7 8 9\n"), "c.pcd:12: more data lines than POINTS 2");
  EXPECT_EQ(error_of(h + "1 2 3\n4 5 x\n"), "c.pcd:11: bad value 'x' for field 'z' (F4)");
  EXPECT_EQ(error_of(h + "1 2 3\n4 5 1e99\n"), "c.pcd:11: bad value '1e99' for field 'z' (F4)");
  EXPECT_EQ(error_of(h + "1 2 3\n4 5 +-6\n"), "c.pcd:11: bad value '+-6' for field 'z' (F4)");
  EXPECT_EQ(error_of(h + "1 2 3\n4 5 6x\n"), "c.pcd:11: bad value '6x' for field 'z' (F4)");
  // Underflow rounds to zero (or a denormal) instead of failing.
  const OrganizedCloud tiny = parse_pcd(h + "1e-60 +2 3\n4 5 1e-41\n", "c.pcd");
  EXPECT_EQ(tiny.at(0, 0), Vec3(0, 2000, 3000));
  EXPECT_GT(tiny.at(0, 1).z(), 0.0);
  EXPECT_LT(tiny.at(0, 1).z(), 1e-37);
  const std::string u = "FIELDS x y z label\nSIZE 4 4 4 1\nTYPE F F F U\nWIDTH 1\nDATA ascii\n";
  EXPECT_EQ(error_of(u + "0 0 0 256\n"), "c.pcd:6: bad value '256' for field 'label' (U1)");
  EXPECT_EQ(error_of(u + "0 0 0 -1\n"), "c.pcd:6: bad value '-1' for field 'label' (U1)");
  const std::string i = "FIELDS x y z label\nSIZE 4 4 4 2\nTYPE F F F I\nWIDTH 1\nDATA ascii\n";
  EXPECT_EQ(error_of(i + "0 0 0 -7\n"), "c.pcd: negative label -7.000000 at point 0");
  EXPECT_EQ(error_of(i + "0 0 0 32768\n"), "c.pcd:6: bad value '32768' for field 'label' (I2)");
  EXPECT_EQ(error_of(kHead + "WIDTH 2000000000\nDATA ascii\n1 2 3\n"),
            "c.pcd:8: truncated ascii data: POINTS 2000000000, found 1 data lines");
}

std::string compressed_header(int points) {
  return kHead + "WIDTH " + std::to_string(points) + "\nHEIGHT 1\nDATA binary_compressed\n";
}

TEST(Pcd, BadBinaryAndCompressedData) {
  EXPECT_EQ(
      error_of(kHead + "WIDTH 2\nDATA binary\n" + std::string(23, '\0')),
      "c.pcd: truncated binary data: POINTS 2 x 12 bytes, but only 23 bytes follow the header");
  EXPECT_EQ(error_of(compressed_header(2) + "1234"),
            "c.pcd: truncated binary_compressed data: missing the 8-byte size header");
  OrganizedCloud c;
  c.width = 50;
  c.height = 1;
  for (int i = 0; i < 50; ++i) c.points_mm.emplace_back(i, 2 * i, 1000);
  const std::string good = format_pcd(to_pcd(c), PcdEncoding::binary_compressed);
  const size_t body = good.find("DATA binary_compressed\n") + 23;
  std::uint32_t comp, raw;
  std::memcpy(&comp, good.data() + body, 4);
  std::memcpy(&raw, good.data() + body + 4, 4);
  ASSERT_EQ(raw, 600u);
  ASSERT_EQ(good.size(), body + 8 + comp);
  EXPECT_NO_THROW(parse_pcd(good, "c.pcd"));

  std::string s = good.substr(0, good.size() - 1);
  EXPECT_EQ(error_of(s), "c.pcd: truncated binary_compressed data: compressed size " +
                             std::to_string(comp) + " but only " + std::to_string(comp - 1) +
                             " bytes follow");
  s = good;
  const std::uint32_t wrong = 601;
  std::memcpy(s.data() + body + 4, &wrong, 4);
  EXPECT_EQ(error_of(s),
            "c.pcd: binary_compressed: uncompressed size 601 != POINTS x point size = 600");
  // A header claiming fewer points than the block holds: LZF output would not fit.
  s = compressed_header(40) + good.substr(body);
  const std::uint32_t raw40 = 480;
  std::memcpy(s.data() + s.find("DATA binary_compressed\n") + 27, &raw40, 4);
  EXPECT_NE(error_of(s).find("corrupt LZF data"), std::string::npos) << error_of(s);
  s = good;
  const std::uint32_t tiny = 2;
  std::memcpy(s.data() + body, &tiny, 4);
  EXPECT_EQ(error_of(s), "c.pcd: binary_compressed: 2 compressed bytes cannot hold 600 bytes");
}

// Every prefix and many corruptions of valid files: an InputError or a result, never a crash or an
// out-of-bounds read (the suite runs under ASan).
TEST(Pcd, TruncationsAndCorruptionsNeverCrash) {
  OrganizedCloud c;
  c.width = 6;
  c.height = 2;
  for (int i = 0; i < 12; ++i) c.points_mm.emplace_back(i * 1.5, -i, 800 + i);
  c.label.assign(12, 17);
  std::mt19937 rng(11);
  int errors = 0, parsed = 0;
  for (PcdEncoding e : kEncodings) {
    const std::string good = format_pcd(to_pcd(c), e);
    for (size_t n = 0; n < good.size(); ++n) {
      // Any prefix: the binary encodings always lose data; ascii may end on a line boundary.
      const std::string prefix = good.substr(0, n);
      try {
        parse_pcd(prefix, "c.pcd");
        ++parsed;
        EXPECT_EQ(e, PcdEncoding::ascii) << n;
      } catch (const InputError&) {
        ++errors;
      }
    }
    for (int k = 0; k < 400; ++k) {
      std::string bad = good;
      const int flips = 1 + k % 3;
      for (int f = 0; f < flips; ++f) bad[rng() % bad.size()] = static_cast<char>(rng());
      try {
        const OrganizedCloud r = parse_pcd(bad, "c.pcd");
        EXPECT_EQ(r.points_mm.size(), static_cast<size_t>(r.width) * static_cast<size_t>(r.height));
      } catch (const InputError&) {
        ++errors;
      }
    }
  }
  EXPECT_GT(errors, 1000);
  EXPECT_LT(parsed, 20);
}

TEST(PcdRealData, EveryCloudLoadsWithPlausibleContent) {
  const auto files = real_clouds();
  if (files.empty())
    GTEST_SKIP() << "no shared data (mosd, kinect_frames) under " << test::shared_data_dir();
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.string());
    const OrganizedCloud c = read_pcd(f.string());
    ASSERT_EQ(c.width, 640);
    ASSERT_EQ(c.height, 480);
    ASSERT_EQ(c.points_mm.size(), 640u * 480u);
    size_t valid = 0;
    for (const Vec3& p : c.points_mm) {
      if (!OrganizedCloud::valid(p)) continue;
      ++valid;
      // Kinect-class sensors: 0.4 .. 5 m in front, within the 58 x 45 deg field of view.
      ASSERT_TRUE(p.allFinite());
      ASSERT_GT(p.z(), 400.0);
      ASSERT_LT(p.z(), 5000.0);
      ASSERT_LT(std::abs(p.x()), p.z() * 0.65);
      ASSERT_LT(std::abs(p.y()), p.z() * 0.5);
    }
    EXPECT_GT(valid, c.points_mm.size() / 2);
    const bool mosd = f.parent_path().filename() == "mosd";
    ASSERT_EQ(c.label.empty(), !mosd);
    if (!mosd) continue;
    // mOSD labels: 0 = no point, 1..9 = table, 10k..10k+9 = object k (k >= 1).
    size_t table = 0, object = 0;
    for (size_t i = 0; i < c.label.size(); ++i) {
      ASSERT_EQ(c.label[i] == 0, !OrganizedCloud::valid(c.points_mm[i])) << i;
      table += c.label[i] >= 1 && c.label[i] <= 9;
      object += c.label[i] >= 10;
      ASSERT_LT(c.label[i] / 10, 30u);
    }
    EXPECT_GT(table, 10000u);
    EXPECT_GT(object, 1000u);
  }
}

TEST(PcdRealData, RealCloudRoundTripsInAllEncodings) {
  DEPAL_REQUIRE_SHARED_DATA(dir, "mosd/learn0.pcd");
  const PcdCloud raw = read_pcd_raw(dir.string());
  const OrganizedCloud cloud = read_pcd(dir.string());
  for (PcdEncoding e : kEncodings) {
    SCOPED_TRACE(static_cast<int>(e));
    expect_same_values(raw, parse_pcd_raw(format_pcd(raw, e), "r.pcd"));
    expect_same_cloud(cloud, parse_pcd(format_pcd(to_pcd(cloud), e), "r.pcd"));
  }
}

}  // namespace
}  // namespace depal::io
