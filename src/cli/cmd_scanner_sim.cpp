// depal scanner-sim: a simulated SICK scanner speaking CoLa-B on a TCP port (layer scans of a
// simulated pallet layer), until SIGINT/SIGTERM or --duration-s.

#include <pthread.h>
#include <signal.h>

#include <cmath>
#include <ctime>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "depal/interfaces/scanner_sim.hpp"
#include "depal/interfaces/text.hpp"

namespace depal::cli {

namespace {

struct SimOptions {
  std::string host = "127.0.0.1";
  int port = 2112;
  double rate_hz = 25.0;
  std::uint64_t seed = 1;
  double duration_s = 0.0;
  std::string port_file;
};

int run_scanner_sim(const SimOptions& o) {
  io::sick::ScannerSimConfig c = io::sick::default_layer_scene();
  c.host = o.host;
  c.port = static_cast<std::uint16_t>(o.port);
  c.scan_rate_hz = o.rate_hz;
  c.lms.seed = o.seed;
  // Block the stop signals before the server thread starts, so that only sigtimedwait sees them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  io::sick::ScannerSimServer server(c);
  server.start();
  std::cerr << "depal scanner-sim: listening on " << o.host << ":" << server.port() << " ("
            << o.rate_hz << " Hz, " << c.lms.beam_count << " beams from " << c.lms.start_angle_deg
            << " deg in steps of " << c.lms.step_deg << " deg)\n";
  if (!o.port_file.empty())
    io::write_file_atomic(o.port_file, std::to_string(server.port()) + "\n");
  timespec wait{};
  const double d = o.duration_s > 0.0 ? o.duration_s : 1e9;
  wait.tv_sec = static_cast<time_t>(d);
  wait.tv_nsec = static_cast<long>((d - std::floor(d)) * 1e9);
  const int sig = sigtimedwait(&stop_signals, nullptr, &wait);
  server.stop();
  std::cerr << "depal scanner-sim: " << (sig > 0 ? "signal" : "duration over") << ", "
            << server.stats().connections.load() << " connection(s), "
            << server.stats().scans_sent.load() << " scans sent\n";
  return kExitOk;
}

const bool registered = register_command(
    "scanner-sim", "Simulated SICK scanner (CoLa-B over TCP) streaming simulated layer scans",
    [](CLI::App& app) {
      auto o = std::make_shared<SimOptions>();
      app.add_option("--host", o->host, "Address to bind (default 127.0.0.1)");
      app.add_option("--port", o->port, "TCP port (0 = any free port)")
          ->required()
          ->check(CLI::Range(0, 65535));
      app.add_option("--rate-hz", o->rate_hz, "Scans per second while streaming (default 25)")
          ->check(CLI::Range(0.1, 1000.0));
      app.add_option("--seed", o->seed, "Seed of the scanner's noise (default 1)");
      app.add_option("--duration-s", o->duration_s,
                     "Stop after this many seconds (default: until SIGINT/SIGTERM)")
          ->check(CLI::NonNegativeNumber);
      app.add_option("--port-file", o->port_file, "Write the bound port to this file");
      return [o] { return run_scanner_sim(*o); };
    });

}  // namespace

}  // namespace depal::cli
