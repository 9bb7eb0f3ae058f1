#pragma once
// A simulated SICK scanner on a TCP port: it speaks the CoLa-B dialogue of ScannerClient
// (SetAccessMode, LMCstartmeas, Run, sEN/sRN LMDscandata) and streams LMDscandata telegrams of
// sim::LmsScanner scans of a sim::Scene, so that clients are tested over a real socket.
// Runs its own thread; several clients may connect at once.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "depal/sim/lms_scanner.hpp"
#include "depal/sim/scene.hpp"

namespace depal::io::sick {

struct ScannerSimConfig {
  std::string host = "127.0.0.1";  ///< bind address (loopback by default)
  std::uint16_t port = 2112;       ///< 0 = any free port (see ScannerSimServer::port())
  double scan_rate_hz = 25.0;      ///< streamed scans per second
  sim::LmsConfig lms;              ///< the scanner model (angles, noise, ...)
  sim::Scene scene;                ///< what it sees
  Iso3 T_world_sensor = Iso3::Identity();
  std::uint32_t serial_number = 0x00D3BA10;
  std::uint32_t password_hash = 0xF4724744;  ///< SetAccessMode succeeds with this hash only

  // Fault injection for tests of clients (0 = off):
  int close_after_scans = 0;  ///< close each connection after this many streamed scans
  int stall_after_scans = 0;  ///< stop streaming on each connection after this many scans
  int corrupt_every = 0;      ///< every k-th streamed frame gets a wrong checksum
};

/// A layer of boxes on the pallet seen by a horizontal scan line from the front at mid-layer
/// height (paper 001's layer mode): the default scene of `depal scanner-sim`.
ScannerSimConfig default_layer_scene();

struct ScannerSimStats {
  std::atomic<int> connections{0};
  std::atomic<int> commands{0};
  std::atomic<int> scans_sent{0};
  std::atomic<int> corrupted{0};
};

class ScannerSimServer {
 public:
  explicit ScannerSimServer(ScannerSimConfig config);
  ~ScannerSimServer();
  ScannerSimServer(const ScannerSimServer&) = delete;
  ScannerSimServer& operator=(const ScannerSimServer&) = delete;

  /// Binds and starts serving on a background thread; throws std::runtime_error when the port
  /// cannot be bound.
  void start();
  /// The bound port (valid after start()).
  std::uint16_t port() const;
  /// Stops serving and closes every connection; idempotent.
  void stop();

  const ScannerSimStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace depal::io::sick
