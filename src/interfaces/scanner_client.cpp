#include "depal/interfaces/scanner_client.hpp"

#include <array>
#include <asio.hpp>
#include <optional>
#include <thread>

namespace depal::io::sick {

namespace {

using Clock = std::chrono::steady_clock;

std::vector<std::uint8_t> command(const std::string& words,
                                  std::initializer_list<std::uint8_t> args) {
  std::vector<std::uint8_t> p(words.begin(), words.end());
  if (args.size() > 0) {
    p.push_back(' ');
    p.insert(p.end(), args.begin(), args.end());
  }
  return frame_cola_b(p);
}

struct Timeout : ScannerError {
  using ScannerError::ScannerError;
};

}  // namespace

struct ScannerClient::Impl {
  explicit Impl(ScannerClientConfig c) : config(std::move(c)) {}

  ScannerClientConfig config;
  ScannerClientStats stats;
  asio::io_context io;
  std::optional<asio::ip::tcp::socket> socket;
  ColaBFramer framer;
  bool streaming = false;

  // Runs the io_context until `done` or the deadline; on time-out the pending operation is
  // cancelled (and its handler run) before throwing.
  void run_until(const bool& done, Clock::time_point deadline, const char* what) {
    io.restart();
    while (!done && io.run_one_until(deadline) > 0) {
    }
    if (done) return;
    if (socket) {
      std::error_code ignored;
      socket->cancel(ignored);
    }
    io.restart();
    io.run();
    ++stats.timeouts;
    throw Timeout(std::string("time-out ") + what);
  }

  void open() {
    framer = ColaBFramer();
    streaming = false;
    socket.emplace(io);
    std::error_code ec;
    asio::ip::tcp::resolver resolver(io);
    const auto endpoints = resolver.resolve(config.host, std::to_string(config.port), ec);
    if (ec) throw ScannerError("cannot resolve " + config.host + ": " + ec.message());
    bool done = false;
    std::error_code result;
    asio::async_connect(*socket, endpoints, [&](std::error_code e, const asio::ip::tcp::endpoint&) {
      result = e;
      done = true;
    });
    run_until(done, Clock::now() + config.connect_timeout, "connecting");
    if (result)
      throw ScannerError("cannot connect to " + config.host + ":" + std::to_string(config.port) +
                         ": " + result.message());
    socket->set_option(asio::ip::tcp::no_delay(true), ec);
  }

  void send(const std::vector<std::uint8_t>& frame) {
    bool done = false;
    std::error_code result;
    asio::async_write(*socket, asio::buffer(frame), [&](std::error_code e, std::size_t) {
      result = e;
      done = true;
    });
    run_until(done, Clock::now() + config.reply_timeout, "sending");
    if (result) throw ScannerError("send failed: " + result.message());
  }

  // The next complete CoLa-B payload before the deadline.
  std::vector<std::uint8_t> receive(Clock::time_point deadline, const char* what) {
    std::array<std::uint8_t, 4096> buf{};
    while (true) {
      const std::size_t damaged_before = framer.damaged();
      auto p = framer.next();
      stats.damaged_frames += framer.damaged() - damaged_before;
      if (p) return std::move(*p);
      bool done = false;
      std::error_code result;
      std::size_t got = 0;
      socket->async_read_some(asio::buffer(buf), [&](std::error_code e, std::size_t n) {
        result = e;
        got = n;
        done = true;
      });
      run_until(done, deadline, what);
      if (result)
        throw ScannerError(std::string("connection lost ") + what + ": " + result.message());
      framer.append(std::span(buf).first(got));
    }
  }

  // Sends a command and waits for the reply of that name; returns the reply's fields. Scans
  // that arrive meanwhile (a device already streaming) are dropped.
  std::vector<std::uint8_t> request(const std::vector<std::uint8_t>& frame, const std::string& type,
                                    const std::string& name) {
    send(frame);
    const auto deadline = Clock::now() + config.reply_timeout;
    const std::string what = "waiting for " + type + " " + name;
    while (true) {
      const std::vector<std::uint8_t> p = receive(deadline, what.c_str());
      if (p.size() >= 3 && p[0] == 's' && p[1] == 'F' && p[2] == 'A') {
        // sFA <uint16 error code>: the device refused the command.
        const unsigned code = p.size() >= 6 ? (unsigned{p[4]} << 8) | p[5] : 0u;
        throw ScannerError("scanner refused " + name + " (sFA error " + std::to_string(code) + ")");
      }
      const auto head = split_telegram(p);
      if (head && head->type == type && head->name == name)
        return {head->fields.begin(), head->fields.end()};
    }
  }

  static void expect_byte(const std::vector<std::uint8_t>& fields, std::uint8_t want,
                          const std::string& what) {
    if (fields.empty() || fields[0] != want)
      throw ScannerError(what + " failed (reply " +
                         (fields.empty() ? std::string("empty") : std::to_string(fields[0])) + ")");
  }

  void dialogue() {
    const std::uint32_t h = config.password_hash;
    expect_byte(request(command("sMN SetAccessMode",
                                {config.access_level, std::uint8_t(h >> 24), std::uint8_t(h >> 16),
                                 std::uint8_t(h >> 8), std::uint8_t(h)}),
                        "sAN", "SetAccessMode"),
                1, "SetAccessMode");
    if (config.start_measurement) {
      expect_byte(request(command("sMN LMCstartmeas", {}), "sAN", "LMCstartmeas"), 0,
                  "LMCstartmeas");
      expect_byte(request(command("sMN Run", {}), "sAN", "Run"), 1, "Run");
    }
    expect_byte(request(command("sEN LMDscandata", {1}), "sEA", "LMDscandata"), 1,
                "subscribing to LMDscandata");
    streaming = true;
  }

  void drop() {
    streaming = false;
    if (socket) {
      std::error_code ignored;
      socket->shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
      socket->close(ignored);
      socket.reset();
    }
  }

  // One attempt after a failure: pause, then connect and configure.
  void attempt(int& failures, std::string& last_error) {
    try {
      open();
      dialogue();
      ++stats.connects;
    } catch (const ScannerError& e) {
      drop();
      ++stats.failed_attempts;
      last_error = e.what();
      if (++failures >= config.max_attempts)
        throw ScannerError("scanner " + config.host + ":" + std::to_string(config.port) +
                           " unavailable after " + std::to_string(failures) +
                           " attempts: " + last_error);
      std::this_thread::sleep_for(config.reconnect_delay);
    }
  }
};

ScannerClient::ScannerClient(ScannerClientConfig config)
    : impl_(std::make_unique<Impl>(std::move(config))) {}

ScannerClient::~ScannerClient() {
  close();
}

void ScannerClient::connect() {
  int failures = 0;
  std::string last_error;
  while (!impl_->streaming) impl_->attempt(failures, last_error);
}

LmdScanData ScannerClient::next_scan() {
  Impl& m = *impl_;
  int failures = 0;
  std::string last_error;
  while (true) {
    if (!m.streaming) {
      m.attempt(failures, last_error);
      continue;
    }
    try {
      const auto deadline = Clock::now() + m.config.scan_timeout;
      while (true) {
        const std::vector<std::uint8_t> p = m.receive(deadline, "waiting for a scan");
        const auto head = split_telegram(p);
        if (!head || !head->is_scan_data()) {
          ++m.stats.other_telegrams;
          continue;
        }
        if (auto s = parse_lmd_fields_b(head->fields)) {
          s->command_type = head->type;
          ++m.stats.scans;
          return std::move(*s);
        }
        ++m.stats.skipped_telegrams;
      }
    } catch (const ScannerError& e) {
      // A stalled or dropped stream: reconnect (counts as a failed attempt).
      m.drop();
      ++m.stats.failed_attempts;
      last_error = e.what();
      if (++failures >= m.config.max_attempts)
        throw ScannerError("scanner stream lost after " + std::to_string(failures) +
                           " attempts: " + last_error);
      std::this_thread::sleep_for(m.config.reconnect_delay);
    }
  }
}

void ScannerClient::close() {
  Impl& m = *impl_;
  if (m.streaming && m.socket) {
    try {
      m.send(command("sEN LMDscandata", {0}));
    } catch (const ScannerError&) {
      // closing anyway
    }
  }
  m.drop();
}

const ScannerClientStats& ScannerClient::stats() const {
  return impl_->stats;
}
const ScannerClientConfig& ScannerClient::config() const {
  return impl_->config;
}

}  // namespace depal::io::sick
