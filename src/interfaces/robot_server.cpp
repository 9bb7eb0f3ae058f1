#include "depal/interfaces/robot_server.hpp"

#include <array>
#include <asio.hpp>
#include <stdexcept>

namespace depal::io::robot {

namespace {

using asio::ip::tcp;

// One client. It reads only when no reply is being written (back-pressure), and lives as long as
// an asynchronous operation holds it.
class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(tcp::socket socket, PickDesk& desk, const ServerConfig& config, int& active)
      : socket_(std::move(socket)),
        timer_(socket_.get_executor()),
        session_(desk, config.session),
        idle_(config.idle_timeout),
        active_(active) {
    ++active_;
  }
  ~Connection() { --active_; }

  void start() {
    arm_timer();
    read();
  }

 private:
  void arm_timer() {
    timer_.expires_after(idle_);
    timer_.async_wait([self = shared_from_this()](const asio::error_code& ec) {
      if (ec) return;                            // re-armed or cancelled
      if (self->writing_) return self->close();  // it does not even read its replies
      if (self->session_.closed()) return;
      self->send(self->session_.idle_timeout());
    });
  }

  void read() {
    socket_.async_read_some(asio::buffer(in_),
                            [self = shared_from_this()](const asio::error_code& ec, size_t n) {
                              self->on_read(ec, n);
                            });
  }

  void on_read(const asio::error_code& ec, size_t n) {
    if (session_.closed()) return;  // the idle time-out is being sent; it closes
    if (ec) return close();
    std::string replies = session_.feed(std::string_view(in_.data(), n));
    if (replies.empty()) return read();
    arm_timer();  // a complete line arrived
    send(std::move(replies));
  }

  void send(std::string replies) {
    if (writing_ || replies.empty()) return;
    writing_ = true;
    out_ = std::move(replies);
    asio::async_write(socket_, asio::buffer(out_),
                      [self = shared_from_this()](const asio::error_code& ec, size_t) {
                        self->writing_ = false;
                        if (ec || self->session_.closed()) return self->close();
                        self->read();
                      });
  }

  void close() {
    asio::error_code ignored;
    timer_.cancel();
    socket_.shutdown(tcp::socket::shutdown_both, ignored);
    socket_.close(ignored);
  }

  tcp::socket socket_;
  asio::steady_timer timer_;
  RobotSession session_;
  std::chrono::milliseconds idle_;
  int& active_;
  std::array<char, 4096> in_{};
  std::string out_;
  bool writing_ = false;
};

}  // namespace

struct RobotServer::Impl {
  Impl(PickDesk& d, ServerConfig c) : desk(d), config(std::move(c)), acceptor(io), signals(io) {}

  void accept() {
    acceptor.async_accept([this](const asio::error_code& ec, tcp::socket socket) {
      if (ec == asio::error::operation_aborted) return;
      if (!ec) welcome(std::move(socket));
      accept();
    });
  }

  void welcome(tcp::socket socket) {
    if (active < config.max_clients) {
      std::make_shared<Connection>(std::move(socket), desk, config, active)->start();
      return;
    }
    auto busy = std::make_shared<tcp::socket>(std::move(socket));
    auto reply = std::make_shared<std::string>(desk.refuse(
        0, ErrorCode::kBusy, "too many connections (" + std::to_string(config.max_clients) + ")"));
    asio::async_write(*busy, asio::buffer(*reply), [busy, reply](const asio::error_code&, size_t) {
      asio::error_code ignored;
      busy->shutdown(tcp::socket::shutdown_both, ignored);
      busy->close(ignored);
    });
  }

  PickDesk& desk;
  ServerConfig config;
  int active = 0;  // declared before io: connections destroyed with io still decrement it
  asio::io_context io;
  tcp::acceptor acceptor;
  asio::signal_set signals;
};

RobotServer::RobotServer(PickDesk& desk, ServerConfig config)
    : impl_(std::make_unique<Impl>(desk, std::move(config))) {
  asio::error_code bad_host;
  const auto address = asio::ip::make_address(impl_->config.host, bad_host);
  if (bad_host)
    throw std::invalid_argument("--host '" + impl_->config.host + "' is not an IP address");
  try {
    const tcp::endpoint ep(address, impl_->config.port);
    impl_->acceptor.open(ep.protocol());
    impl_->acceptor.set_option(tcp::acceptor::reuse_address(true));
    impl_->acceptor.bind(ep);
    impl_->acceptor.listen();
  } catch (const std::system_error& e) {
    throw std::runtime_error("cannot listen on " + impl_->config.host + ":" +
                             std::to_string(impl_->config.port) + ": " + e.what());
  }
}

RobotServer::~RobotServer() = default;

std::uint16_t RobotServer::port() const {
  return impl_->acceptor.local_endpoint().port();
}

void RobotServer::run() {
  if (impl_->config.stop_on_signals) {
    impl_->signals.add(SIGINT);
    impl_->signals.add(SIGTERM);
    impl_->signals.async_wait([this](const asio::error_code& ec, int) {
      if (!ec) impl_->io.stop();
    });
  }
  impl_->accept();
  impl_->io.run();
}

void RobotServer::stop() {
  asio::post(impl_->io, [this] { impl_->io.stop(); });
}

}  // namespace depal::io::robot
