#pragma once
// TCP client for SICK scanners that speak CoLa-B (LMS1xx, LMS5xx, TiM, MRS, ... on port 2112):
// logs in, starts the measurement, subscribes to LMDscandata and streams scans, with time-outs on
// every step and automatic reconnects (the whole dialogue again) when the link drops or stalls.
//
// Dialogue (client -> scanner, expected reply):
//   sMN SetAccessMode <uint8 level> <uint32 password hash>  -> sAN SetAccessMode <uint8 1 = ok>
//   sMN LMCstartmeas                                          -> sAN LMCstartmeas <uint8 0 = ok>
//   sMN Run                                                   -> sAN Run <uint8 1 = ok>
//   sEN LMDscandata <uint8 1>                                 -> sEA LMDscandata <uint8 1>
//   ... then sSN LMDscandata telegrams; sEN LMDscandata <uint8 0> stops them.
// An `sFA <uint16 code>` reply (SOPAS error) fails the step.

#include <chrono>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "depal/interfaces/cola.hpp"

namespace depal::io::sick {

class ScannerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ScannerClientConfig {
  std::string host = "127.0.0.1";
  std::uint16_t port = 2112;
  std::chrono::milliseconds connect_timeout{2000};
  std::chrono::milliseconds reply_timeout{2000};  ///< per configuration step
  std::chrono::milliseconds scan_timeout{2000};   ///< longest wait for the next scan
  /// Consecutive failed attempts (connect, dialogue or stalled stream) before next_scan() gives
  /// up; a scan received resets the count.
  int max_attempts = 4;
  std::chrono::milliseconds reconnect_delay{200};
  std::uint8_t access_level = 3;             ///< 3 = authorised client
  std::uint32_t password_hash = 0xF4724744;  ///< the documented default of level 3
  bool start_measurement = true;             ///< send LMCstartmeas and Run
};

struct ScannerClientStats {
  int connects = 0;                   ///< successful dialogues
  int failed_attempts = 0;            ///< connects or dialogues that failed, stalls
  int timeouts = 0;                   ///< of those: time-outs
  std::size_t scans = 0;              ///< scans delivered
  std::size_t damaged_frames = 0;     ///< CoLa-B frames with a bad checksum or length
  std::size_t skipped_telegrams = 0;  ///< LMDscandata telegrams that did not parse
  std::size_t other_telegrams = 0;    ///< other telegrams seen while streaming
};

class ScannerClient {
 public:
  explicit ScannerClient(ScannerClientConfig config);
  ~ScannerClient();
  ScannerClient(const ScannerClient&) = delete;
  ScannerClient& operator=(const ScannerClient&) = delete;

  /// Connects and runs the dialogue (retrying up to max_attempts); throws ScannerError.
  void connect();
  /// The next streamed scan; reconnects as needed; throws ScannerError after max_attempts
  /// consecutive failures.
  LmdScanData next_scan();
  /// Unsubscribes (best effort) and closes the connection.
  void close();

  const ScannerClientStats& stats() const;
  const ScannerClientConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace depal::io::sick
