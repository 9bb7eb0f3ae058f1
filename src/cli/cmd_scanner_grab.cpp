// depal scanner-grab: connects to a SICK scanner (or depal scanner-sim) over CoLa-B, streams N
// scans and writes them as SCAN.csv files plus scans.json.

#include <iostream>
#include <memory>

#include "command.hpp"
#include "depal/interfaces/scanner_client.hpp"
#include "scan_export.hpp"

namespace depal::cli {

namespace {

struct GrabOptions {
  std::string host = "127.0.0.1";
  int port = 2112;
  int count = 1;
  std::string out_dir;
  int timeout_ms = 2000;
  int attempts = 4;
};

int run_scanner_grab(const GrabOptions& o) {
  io::sick::ScannerClientConfig c;
  c.host = o.host;
  c.port = static_cast<std::uint16_t>(o.port);
  c.connect_timeout = c.reply_timeout = c.scan_timeout = std::chrono::milliseconds(o.timeout_ms);
  c.max_attempts = o.attempts;
  io::sick::ScannerClient client(c);
  ScanSet set;
  try {
    client.connect();
    for (int k = 0; k < o.count; ++k) {
      const io::sick::LmdScanData s = client.next_scan();
      set.scans.push_back(io::sick::to_polar_scan(s));
      set.headers.push_back(io::sick::lmd_header_json(s));
    }
    client.close();
  } catch (const io::sick::ScannerError& e) {
    std::cerr << "depal scanner-grab: error: " << e.what() << "\n";
    if (set.scans.empty()) return kExitFailure;
    std::cerr << "depal scanner-grab: writing the " << set.scans.size() << " scans received\n";
  }
  const io::sick::ScannerClientStats& st = client.stats();
  set.summary = {{"connects", st.connects},
                 {"failed_attempts", st.failed_attempts},
                 {"timeouts", st.timeouts},
                 {"damaged_frames", st.damaged_frames},
                 {"skipped_telegrams", st.skipped_telegrams},
                 {"other_telegrams", st.other_telegrams}};
  write_scan_set(o.out_dir, "cola-b-tcp", o.host + ":" + std::to_string(o.port), set);
  std::cerr << "depal scanner-grab: " << set.scans.size() << " scans -> " << o.out_dir << " ("
            << st.connects << " connect(s), " << st.damaged_frames << " damaged frame(s))\n";
  return static_cast<int>(set.scans.size()) == o.count ? kExitOk : kExitFailure;
}

const bool registered = register_command(
    "scanner-grab", "Stream scans from a SICK scanner (CoLa-B over TCP) into SCAN.csv files",
    [](CLI::App& app) {
      auto o = std::make_shared<GrabOptions>();
      app.add_option("--host", o->host, "Scanner address (default 127.0.0.1)");
      app.add_option("--port", o->port, "Scanner TCP port (SICK default 2112)")
          ->check(CLI::Range(1, 65535));
      app.add_option("--count", o->count, "Number of scans to record (default 1)")
          ->check(CLI::Range(1, 1000000));
      app.add_option("--out-dir", o->out_dir, "Output folder for scan_NNNN.csv and scans.json")
          ->required();
      app.add_option("--timeout-ms", o->timeout_ms,
                     "Time-out of each step and between scans (default 2000)")
          ->check(CLI::Range(10, 600000));
      app.add_option("--attempts", o->attempts,
                     "Consecutive failed attempts before giving up (default 4)")
          ->check(CLI::Range(1, 100));
      return [o] { return run_scanner_grab(*o); };
    });

}  // namespace

}  // namespace depal::cli
