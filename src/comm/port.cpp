// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/comm/port.hpp"

#include <algorithm>

#include <boost/asio/post.hpp>
#include <boost/asio/serial_port.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>

#include "morepucks/comm/codec.hpp"
#include "morepucks/log/logging.hpp"

namespace morepucks::comm {
namespace asio = boost::asio;

// ---- IoThread ---------------------------------------------------------------------------------

IoThread::IoThread() : guard_(asio::make_work_guard(ctx_)) {
  thread_ = std::thread([this] {
    for (;;) {
      try {
        ctx_.run();
        return;
      } catch (const std::exception& e) {
        log::logger()->error("comm io thread: handler threw: {}", e.what());
      } catch (...) {
        log::logger()->error("comm io thread: handler threw a non-standard exception");
      }
    }
  });
}

IoThread::~IoThread() {
  guard_.reset();
  ctx_.stop();
  if (thread_.joinable()) thread_.join();
}

void IoThread::post(std::function<void()> fn) {
  asio::post(ctx_, [fn = std::move(fn)] {
    try {
      fn();
    } catch (const std::exception& e) {
      log::logger()->error("comm io thread: task threw: {}", e.what());
    }
  });
}

// ---- SerialPort -------------------------------------------------------------------------------

struct SerialPort::Impl {
  explicit Impl(asio::io_context& ctx) : port(ctx) {}
  asio::serial_port port;
  std::vector<std::uint8_t> read_buf = std::vector<std::uint8_t>(512);
  std::vector<std::uint8_t> write_buf;
};

SerialPort::SerialPort(asio::io_context& ctx, const std::string& device, unsigned baud)
    : impl_(std::make_shared<Impl>(ctx)), device_(device) {
  boost::system::error_code ec;
  impl_->port.open(device, ec);
  if (ec) throw PortError("cannot open serial port " + device + ": " + ec.message());
  using sp = asio::serial_port_base;
  impl_->port.set_option(sp::baud_rate(baud), ec);
  if (!ec) impl_->port.set_option(sp::character_size(8), ec);
  if (!ec) impl_->port.set_option(sp::parity(sp::parity::none), ec);
  if (!ec) impl_->port.set_option(sp::stop_bits(sp::stop_bits::one), ec);
  if (!ec) impl_->port.set_option(sp::flow_control(sp::flow_control::none), ec);
  if (ec) {
    boost::system::error_code ignore;
    impl_->port.close(ignore);
    throw PortError("cannot configure serial port " + device + " (115200 8N1): " + ec.message());
  }
}

SerialPort::~SerialPort() {
  close();
}

void SerialPort::asyncWrite(std::vector<std::uint8_t> bytes, WriteHandler handler) {
  impl_->write_buf = std::move(bytes);
  std::shared_ptr<Impl> keep = impl_;  // buffers outlive the port object until the handler ran
  asio::async_write(impl_->port, asio::buffer(impl_->write_buf),
                    [keep, handler = std::move(handler)](const boost::system::error_code& ec, std::size_t) {
                      handler(ec ? std::make_error_code(std::errc::io_error) : std::error_code());
                    });
}

void SerialPort::asyncReadSome(ReadHandler handler) {
  std::shared_ptr<Impl> impl = impl_;
  impl->port.async_read_some(asio::buffer(impl->read_buf),
                             [impl, handler = std::move(handler)](const boost::system::error_code& ec, std::size_t n) {
                               std::error_code e;
                               if (ec == asio::error::operation_aborted) {
                                 e = std::make_error_code(std::errc::operation_canceled);
                               } else if (ec) {
                                 e = std::make_error_code(std::errc::io_error);
                               }
                               handler(e, impl->read_buf.data(), ec ? 0 : n);
                             });
}

void SerialPort::close() {
  if (!impl_) return;
  boost::system::error_code ec;
  if (impl_->port.is_open()) {
    impl_->port.cancel(ec);
    impl_->port.close(ec);
  }
}

int SerialPort::nativeHandle() const {
  return impl_ && impl_->port.is_open() ? impl_->port.native_handle() : -1;
}

PortFactory serialPortFactory(const std::string& device, unsigned baud) {
  return [device, baud](asio::io_context& ctx, std::string& error) -> std::unique_ptr<Port> {
    try {
      return std::make_unique<SerialPort>(ctx, device, baud);
    } catch (const std::exception& e) {
      error = e.what();
      return nullptr;
    }
  };
}

// ---- MockPort ---------------------------------------------------------------------------------

MockPort::MockPort(asio::io_context& ctx, Responder responder)
    : ctx_(ctx), responder_(std::move(responder)), alive_(std::make_shared<bool>(true)) {}

MockPort::~MockPort() {
  *alive_ = false;
}

void MockPort::asyncWrite(std::vector<std::uint8_t> bytes, WriteHandler handler) {
  std::weak_ptr<bool> alive = alive_;
  const bool ok = open_ && !failed_;
  if (ok) {
    written_.insert(written_.end(), bytes.begin(), bytes.end());
    if (responder_) responder_(*this, bytes);
  }
  asio::post(ctx_, [alive, ok, handler = std::move(handler)] {
    if (alive.expired()) return;
    handler(ok ? std::error_code() : std::make_error_code(std::errc::io_error));
  });
}

void MockPort::asyncReadSome(ReadHandler handler) {
  pending_read_ = std::move(handler);
  deliver();
}

void MockPort::deliver() {
  if (!pending_read_) return;
  if (!open_ || failed_) {
    auto h = std::move(pending_read_);
    pending_read_ = nullptr;
    const auto ec =
        open_ ? std::make_error_code(std::errc::io_error) : std::make_error_code(std::errc::operation_canceled);
    std::weak_ptr<bool> alive = alive_;
    asio::post(ctx_, [alive, h = std::move(h), ec] {
      if (!alive.expired()) h(ec, nullptr, 0);
    });
    return;
  }
  if (inbox_.empty()) return;
  const std::size_t n = std::min(inbox_.size(), fragment_bytes_);
  auto chunk =
      std::make_shared<std::vector<std::uint8_t>>(inbox_.begin(), inbox_.begin() + static_cast<std::ptrdiff_t>(n));
  inbox_.erase(inbox_.begin(), inbox_.begin() + static_cast<std::ptrdiff_t>(n));
  auto h = std::move(pending_read_);
  pending_read_ = nullptr;
  std::weak_ptr<bool> alive = alive_;
  asio::post(ctx_, [alive, h = std::move(h), chunk] {
    if (!alive.expired()) h(std::error_code(), chunk->data(), chunk->size());
  });
}

void MockPort::reply(const std::vector<std::uint8_t>& bytes, std::chrono::milliseconds delay) {
  if (delay.count() <= 0) {
    inbox_.insert(inbox_.end(), bytes.begin(), bytes.end());
    deliver();
    return;
  }
  auto timer = std::make_shared<asio::steady_timer>(ctx_, delay);
  std::weak_ptr<bool> alive = alive_;
  timer->async_wait([this, alive, timer, bytes](const boost::system::error_code& ec) {
    if (ec || alive.expired() || !open_) return;
    inbox_.insert(inbox_.end(), bytes.begin(), bytes.end());
    deliver();
  });
}

void MockPort::reply(const std::string& text, std::chrono::milliseconds delay) {
  reply(std::vector<std::uint8_t>(text.begin(), text.end()), delay);
}

void MockPort::fail() {
  failed_ = true;
  deliver();
}

void MockPort::close() {
  open_ = false;
  deliver();
}

}  // namespace morepucks::comm
