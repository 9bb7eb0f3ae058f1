#include "depal/interfaces/scanner_sim.hpp"

#include <algorithm>
#include <array>
#include <asio.hpp>
#include <cmath>
#include <deque>
#include <stdexcept>
#include <thread>

#include "depal/interfaces/cola.hpp"

namespace depal::io::sick {

namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes reply(const std::string& words, std::initializer_list<std::uint8_t> args) {
  Bytes p(words.begin(), words.end());
  p.push_back(' ');
  p.insert(p.end(), args.begin(), args.end());
  return frame_cola_b(p);
}

std::uint32_t be32(std::span<const std::uint8_t> b) {
  return (std::uint32_t{b[0]} << 24) | (std::uint32_t{b[1]} << 16) | (std::uint32_t{b[2]} << 8) |
         b[3];
}

}  // namespace

ScannerSimConfig default_layer_scene() {
  ScannerSimConfig c;
  // 2 x 2 boxes of 500 x 280 x 250 mm on the 1100 x 600 pallet; the front right one pushed back
  // and turned by 5 deg so that the scan line sees jump edges and corners.
  const Vec3 size(500, 280, 250);
  for (int ix = 0; ix < 2; ++ix) {
    for (int iy = 0; iy < 2; ++iy) {
      sim::SceneBox b;
      b.box.size_mm = size;
      b.box.T_world_box.translation() = Vec3(ix ? 260.0 : -260.0, iy ? 145.0 : -145.0, 125.0);
      if (ix == 0 && iy == 1) {
        b.box.T_world_box.translate(Vec3(40, 0, 0));
        b.box.T_world_box.rotate(Eigen::AngleAxisd(deg2rad(5.0), Vec3::UnitZ()));
      }
      b.model = "box_500x280x250";
      c.scene.boxes.push_back(b);
    }
  }
  // The scan plane is horizontal at mid-layer height, 1.5 m in front of the pallet's -x side.
  c.T_world_sensor = Iso3::Identity();
  c.T_world_sensor.translation() = Vec3(-1500.0, 0.0, 125.0);
  return c;
}

struct ScannerSimServer::Impl {
  struct Session;

  explicit Impl(ScannerSimConfig c) : config(std::move(c)), scanner(config.lms) {
    if (!(config.scan_rate_hz > 0.0 && config.scan_rate_hz <= 1000.0))
      throw std::invalid_argument("scanner-sim: scan rate must be in (0, 1000] Hz");
  }

  ScannerSimConfig config;
  sim::LmsScanner scanner;
  ScannerSimStats stats;
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor{io};
  std::thread thread;
  std::vector<std::weak_ptr<Session>> sessions;
  std::uint16_t telegram_counter = 0;
  std::uint16_t scan_counter = 0;
  std::uint16_t bound_port = 0;
  const std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  bool running = false;

  LmdScanData make_scan() {
    const PolarScan ps = scanner.scan(config.scene, config.T_world_sensor);
    const auto now_us =
        static_cast<std::uint32_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                       std::chrono::steady_clock::now() - started)
                                       .count());
    LmdScanData s;
    s.device_number = 1;
    s.serial_number = config.serial_number;
    s.telegram_counter = ++telegram_counter;
    s.scan_counter = ++scan_counter;
    s.time_since_startup_us = now_us;
    s.time_of_transmission_us = now_us + 500;
    s.scan_frequency = static_cast<std::uint32_t>(std::lround(config.scan_rate_hz * 100.0));
    s.measurement_frequency = static_cast<std::uint32_t>(
        std::lround(config.scan_rate_hz * config.lms.beam_count / 100.0));
    LmdChannel d;
    d.content = "DIST1";
    d.start_angle = static_cast<std::int32_t>(std::lround(config.lms.start_angle_deg * 10000.0));
    d.angular_step = static_cast<std::uint16_t>(std::lround(config.lms.step_deg * 10000.0));
    d.values.reserve(ps.beams.size());
    for (const Beam& b : ps.beams)
      d.values.push_back(
          b.valid() ? static_cast<std::uint16_t>(std::clamp(std::lround(b.range_mm), 1l, 65535l))
                    : std::uint16_t{0});
    s.channels16.push_back(std::move(d));
    return s;
  }

  struct Session : std::enable_shared_from_this<Session> {
    Session(Impl& s, asio::ip::tcp::socket sock)
        : server(s), socket(std::move(sock)), timer(s.io) {}

    Impl& server;
    asio::ip::tcp::socket socket;
    asio::steady_timer timer;
    ColaBFramer framer;
    std::array<std::uint8_t, 4096> buf{};
    std::deque<Bytes> out;
    bool writing = false;
    bool streaming = false;
    bool closed = false;
    bool close_when_flushed = false;
    int streamed = 0;

    void start() {
      read();
      tick();
    }

    void read() {
      socket.async_read_some(asio::buffer(buf),
                             [self = shared_from_this()](std::error_code ec, std::size_t n) {
                               if (ec || self->closed) return self->close();
                               self->framer.append(std::span(self->buf).first(n));
                               while (auto p = self->framer.next()) self->handle(*p);
                               self->read();
                             });
    }

    void handle(const Bytes& payload) {
      ++server.stats.commands;
      const auto head = split_telegram(payload);
      const std::string cmd = head ? head->type + " " + head->name : std::string();
      if (cmd == "sMN SetAccessMode") {
        const bool ok = head->fields.size() == 5 &&
                        be32(head->fields.subspan(1)) == server.config.password_hash;
        queue(reply("sAN SetAccessMode", {std::uint8_t(ok ? 1 : 0)}));
      } else if (cmd == "sMN LMCstartmeas") {
        queue(reply("sAN LMCstartmeas", {0}));
      } else if (cmd == "sMN Run") {
        queue(reply("sAN Run", {1}));
      } else if (cmd == "sEN LMDscandata" && head->fields.size() == 1 && head->fields[0] <= 1) {
        streaming = head->fields[0] == 1;
        queue(reply("sEA LMDscandata", {head->fields[0]}));
      } else if (cmd == "sRN LMDscandata") {
        LmdScanData s = server.make_scan();
        s.command_type = "sRA";
        queue(frame_cola_b(encode_lmd_payload_b(s)));
      } else {
        queue(reply("sFA", {0x00, 0x05}));  // SOPAS error: unknown command
      }
    }

    void tick() {
      timer.expires_after(std::chrono::microseconds(
          static_cast<long long>(std::llround(1e6 / server.config.scan_rate_hz))));
      timer.async_wait([self = shared_from_this()](std::error_code ec) {
        if (ec || self->closed) return;
        if (self->streaming) self->stream_one();
        self->tick();
      });
    }

    void stream_one() {
      const ScannerSimConfig& c = server.config;
      if (c.stall_after_scans > 0 && streamed >= c.stall_after_scans) return;
      if (!out.empty()) return;  // a slow reader: skip this scan rather than queue without bound
      Bytes f = frame_cola_b(encode_lmd_payload_b(server.make_scan()));
      ++streamed;
      const int total = ++server.stats.scans_sent;
      if (c.corrupt_every > 0 && total % c.corrupt_every == 0) {
        f.back() ^= 0xFF;
        ++server.stats.corrupted;
      }
      if (c.close_after_scans > 0 && streamed >= c.close_after_scans) close_when_flushed = true;
      queue(std::move(f));
    }

    void queue(Bytes frame) {
      out.push_back(std::move(frame));
      if (!writing) write_next();
    }

    void write_next() {
      writing = true;
      asio::async_write(socket, asio::buffer(out.front()),
                        [self = shared_from_this()](std::error_code ec, std::size_t) {
                          self->out.pop_front();
                          if (ec || self->closed) return self->close();
                          if (!self->out.empty()) return self->write_next();
                          self->writing = false;
                          if (self->close_when_flushed) self->close();
                        });
    }

    void close() {
      if (closed) return;
      closed = true;
      std::error_code ignored;
      socket.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
      socket.close(ignored);
      timer.cancel();
    }
  };

  void accept() {
    acceptor.async_accept([this](std::error_code ec, asio::ip::tcp::socket sock) {
      if (ec) return;  // closed by stop()
      ++stats.connections;
      auto s = std::make_shared<Session>(*this, std::move(sock));
      std::erase_if(sessions, [](const std::weak_ptr<Session>& w) { return w.expired(); });
      sessions.push_back(s);
      s->start();
      accept();
    });
  }
};

ScannerSimServer::ScannerSimServer(ScannerSimConfig config)
    : impl_(std::make_unique<Impl>(std::move(config))) {}

ScannerSimServer::~ScannerSimServer() {
  stop();
}

void ScannerSimServer::start() {
  Impl& m = *impl_;
  if (m.running) return;
  std::error_code ec;
  const auto address = asio::ip::make_address(m.config.host, ec);
  if (ec) throw std::runtime_error("scanner-sim: bad host address '" + m.config.host + "'");
  const asio::ip::tcp::endpoint ep(address, m.config.port);
  m.acceptor.open(ep.protocol(), ec);
  if (!ec) m.acceptor.set_option(asio::ip::tcp::acceptor::reuse_address(true), ec);
  if (!ec) m.acceptor.bind(ep, ec);
  if (!ec) m.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec)
    throw std::runtime_error("scanner-sim: cannot listen on " + m.config.host + ":" +
                             std::to_string(m.config.port) + ": " + ec.message());
  m.bound_port = m.acceptor.local_endpoint().port();
  m.accept();
  m.running = true;
  m.thread = std::thread([&m] { m.io.run(); });
}

std::uint16_t ScannerSimServer::port() const {
  return impl_->bound_port;
}

void ScannerSimServer::stop() {
  Impl& m = *impl_;
  if (!m.running) return;
  asio::post(m.io, [&m] {
    std::error_code ignored;
    m.acceptor.close(ignored);
    for (auto& w : m.sessions)
      if (auto s = w.lock()) s->close();
  });
  m.thread.join();  // returns once every operation has finished
  m.running = false;
}

const ScannerSimStats& ScannerSimServer::stats() const {
  return impl_->stats;
}

}  // namespace depal::io::sick
