// Decoding speed of the scanner telegram parsers on LMS111-sized scans (541 beams, the layout of
// the real capture): CoLa-B and CoLa-A LMDscandata, LMS2xx B0 replies.

#include <benchmark/benchmark.h>

#include <random>

#include "depal/interfaces/cola.hpp"
#include "depal/interfaces/lms2xx.hpp"

namespace {

using namespace depal::io::sick;

LmdScanData lms111_like_scan() {
  std::mt19937 rng(1);
  LmdScanData s;
  s.serial_number = 18090362;
  s.scan_frequency = 5000;
  LmdChannel d;
  d.content = "DIST1";
  d.start_angle = -450000;
  d.angular_step = 5000;
  for (int i = 0; i < 541; ++i) d.values.push_back(static_cast<std::uint16_t>(200 + rng() % 20000));
  s.channels16.push_back(d);
  s.time = LmdTime{2024, 1, 2, 3, 4, 5, 6};
  return s;
}

void BM_ColaB_DecodeScan(benchmark::State& state) {
  const auto frame = frame_cola_b(encode_lmd_payload_b(lms111_like_scan()));
  for (auto _ : state) {
    const ColaDecodeResult r = decode_cola_b(frame);
    benchmark::DoNotOptimize(to_polar_scan(r.scans.at(0)));
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * frame.size()));
}
BENCHMARK(BM_ColaB_DecodeScan);

void BM_ColaA_DecodeScan(benchmark::State& state) {
  const std::string frame = frame_cola_a(encode_lmd_payload_a(lms111_like_scan()));
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(frame.data()),
                                            frame.size());
  for (auto _ : state) {
    const ColaDecodeResult r = decode_cola_a(bytes);
    benchmark::DoNotOptimize(to_polar_scan(r.scans.at(0)));
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * frame.size()));
}
BENCHMARK(BM_ColaA_DecodeScan);

// A hostile stream of false frame starts with plausible lengths, fed to the streaming framer in
// socket-sized chunks: the time per byte must not grow with the stream (linear, "BigO" ~ N).
void BM_ColaB_FramerHostile(benchmark::State& state) {
  const std::vector<std::uint8_t> block = {0x02, 0x02, 0x02, 0x02, 0x00, 0x00, 0x10, 0x00};
  std::vector<std::uint8_t> stream;
  while (stream.size() < static_cast<std::size_t>(state.range(0)))
    stream.insert(stream.end(), block.begin(), block.end());
  for (auto _ : state) {
    ColaBFramer framer;
    for (std::size_t at = 0; at < stream.size(); at += 1500) {
      framer.append(std::span(stream).subspan(at, std::min<std::size_t>(1500, stream.size() - at)));
      while (framer.next()) {
      }
    }
    benchmark::DoNotOptimize(framer.damaged());
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_ColaB_FramerHostile)->Range(1 << 14, 1 << 20)->Complexity();

void BM_Lms2xx_DecodeB0(benchmark::State& state) {
  Lms2xxScan s;
  for (int i = 0; i < 401; ++i) s.values.push_back(static_cast<std::uint16_t>(500 + 7 * i));
  const auto frame = lms2xx_frame(0x80, encode_lms2xx_b0(s));
  for (auto _ : state) {
    const Lms2xxDecodeResult r = decode_lms2xx(frame);
    benchmark::DoNotOptimize(to_polar_scan(r.scans.at(0)));
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * frame.size()));
}
BENCHMARK(BM_Lms2xx_DecodeB0);

}  // namespace
