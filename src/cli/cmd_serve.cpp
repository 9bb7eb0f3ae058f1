// depal serve: the robot-controller TCP server (protocol in docs/server.md).

#include <iostream>
#include <memory>

#include "command.hpp"
#include "depal/interfaces/pick_log.hpp"
#include "depal/interfaces/robot_server.hpp"

namespace depal::cli {

namespace {

// Without --scene there is no sensor behind the server: every PICK asks for a human. This is for
// commissioning a robot program (connection, token, error handling) without a cell.
class NoCell : public cell::PickService {
 public:
  cell::NextPick next_pick() override {
    ++counters_.interventions;
    return cell::HumanIntervention{"no cell attached (depal serve was started without --scene)"};
  }
  void report_result(std::uint64_t, bool, std::optional<double>) override {}
  cell::PickCounters status() const override { return counters_; }

 private:
  cell::PickCounters counters_;
};

struct ServeOptions {
  std::string host = "127.0.0.1";
  int port = -1;
  std::string token;
  std::string cell;
  std::string scene;
  std::string mode;
  std::string db;
  int max_clients = 16;
  double idle_timeout_s = 300.0;
};

bool is_loopback(const std::string& host) {
  return host == "::1" || host.rfind("127.", 0) == 0;
}

int run_serve(const ServeOptions& o) {
  if (o.port < 0 || o.port > 65535) throw std::invalid_argument("--port must be 0..65535");
  if (o.max_clients < 1) throw std::invalid_argument("--max-clients must be at least 1");
  if (!(o.idle_timeout_s > 0.0 && o.idle_timeout_s <= 86400.0))
    throw std::invalid_argument("--idle-timeout must be in (0, 86400] s");
  if (!o.scene.empty() || !o.cell.empty() || !o.mode.empty())
    throw std::invalid_argument(
        "--scene/--cell/--mode: the simulated cell flows are not in this build yet");
  std::unique_ptr<io::PickLog> log;
  if (!o.db.empty()) log = std::make_unique<io::PickLog>(o.db);
  NoCell cell;
  io::robot::PickDesk desk(cell, log.get(), DEPAL_VERSION);

  io::robot::ServerConfig config;
  config.host = o.host;
  config.port = static_cast<std::uint16_t>(o.port);
  config.session.token = o.token;
  config.max_clients = o.max_clients;
  config.idle_timeout = std::chrono::milliseconds(static_cast<long long>(o.idle_timeout_s * 1e3));
  config.stop_on_signals = true;
  io::robot::RobotServer server(desk, config);
  if (!is_loopback(o.host) && o.token.empty())
    std::cerr << "depal serve: warning: listening on " << o.host << " without --token\n";
  // The first line tells a supervising program (or a test) the port actually bound.
  std::cout << "depal serve: listening on " << o.host << ":" << server.port()
            << (o.token.empty() ? " (no token)" : " (token required)") << ", pick log "
            << (o.db.empty() ? "off" : o.db) << std::endl;
  server.run();
  std::cout << "depal serve: stopped; " << desk.status() << std::flush;
  return kExitOk;
}

const bool registered = register_command(
    "serve", "TCP server for a robot controller (PICK / RESULT / STATUS line protocol)",
    [](CLI::App& app) -> std::function<int()> {
      auto o = std::make_shared<ServeOptions>();
      app.add_option("--host", o->host, "address to listen on (default loopback 127.0.0.1)");
      app.add_option("--port", o->port, "TCP port (0 = any free port, printed at start)")
          ->required();
      app.add_option("--token", o->token, "shared secret the robot must send with HELLO");
      app.add_option("--cell", o->cell, "CELL.json (robot, gripper, pallet placement)");
      app.add_option("--scene", o->scene, "SCENE.json: simulate the sensor and this pallet");
      app.add_option("--mode", o->mode, "layer2d or sweep3d (with --scene)");
      app.add_option("--db", o->db, "pick log (SQLite); a restart with the same file resumes");
      app.add_option("--max-clients", o->max_clients, "connections at a time (default 16)");
      app.add_option("--idle-timeout", o->idle_timeout_s,
                     "seconds without a complete line before a connection is closed (300)");
      return [o] { return run_serve(*o); };
    });

}  // namespace

}  // namespace depal::cli
