#pragma once
// The TCP front end of `depal serve`: accepts robot-controller connections and runs one
// RobotSession per connection over a shared PickDesk (robot_session.hpp), on one thread.
//
// Limits: at most max_clients connections at a time (one more is answered `ERR 503` and closed);
// a connection without a complete line for idle_timeout gets `ERR 408` and is closed; a client is
// read from only after its replies were sent, so one that does not read cannot make the server
// buffer without bound. Whatever one client sends changes only its own session (and, through the
// desk, the cell state the protocol defines).

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "depal/interfaces/robot_session.hpp"

namespace depal::io::robot {

struct ServerConfig {
  std::string host = "127.0.0.1";  ///< address to bind (loopback by default)
  std::uint16_t port = 0;          ///< 0 = a free port chosen by the system (see port())
  SessionConfig session;           ///< token and bad-token limit
  int max_clients = 16;
  std::chrono::milliseconds idle_timeout{std::chrono::minutes(5)};
  bool stop_on_signals = false;  ///< SIGINT / SIGTERM end run()
};

class RobotServer {
 public:
  /// Binds and listens; throws std::runtime_error when it cannot (address in use, bad host).
  RobotServer(PickDesk& desk, ServerConfig config);
  ~RobotServer();
  RobotServer(const RobotServer&) = delete;
  RobotServer& operator=(const RobotServer&) = delete;

  /// The port actually bound.
  std::uint16_t port() const;

  /// Serves until stop() (or a signal, with stop_on_signals); then closes every connection.
  void run();
  /// Safe from any thread.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace depal::io::robot
