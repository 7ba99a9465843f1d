// SPDX-License-Identifier: GPL-3.0-or-later
// Byte-stream ports the robot links talk through: a real serial port (boost::asio::serial_port:
// /dev/rfcommN, /dev/ttyUSB*, pseudo-terminals) and an in-memory mock with scripted replies, and
// the single io_context thread all links share.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>

namespace morepucks::comm {

/// Owns one io_context and the thread running it. Every link and port handler runs on that thread,
/// so handlers of one link never run concurrently. Thread-safe: post() may be called from anywhere.
class IoThread {
 public:
  IoThread();
  /// Stops the context and joins the thread (pending handlers are abandoned).
  ~IoThread();
  IoThread(const IoThread&) = delete;
  IoThread& operator=(const IoThread&) = delete;

  boost::asio::io_context& context() { return ctx_; }
  /// Runs `fn` on the io thread. Exceptions escaping `fn` are caught and logged.
  void post(std::function<void()> fn);
  /// True when called from the io thread.
  bool onIoThread() const { return std::this_thread::get_id() == thread_.get_id(); }

 private:
  boost::asio::io_context ctx_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> guard_;
  std::thread thread_;
};

/// Asynchronous byte stream. All methods must be called on the owning io thread; callbacks run
/// there. Callbacks never throw. At most one read and one write may be pending at a time.
class Port {
 public:
  using ReadHandler = std::function<void(const std::error_code&, const std::uint8_t*, std::size_t)>;
  using WriteHandler = std::function<void(const std::error_code&)>;
  virtual ~Port() = default;
  virtual void asyncWrite(std::vector<std::uint8_t> bytes, WriteHandler handler) = 0;
  virtual void asyncReadSome(ReadHandler handler) = 0;
  /// Cancels pending operations (their handlers get operation_aborted) and closes the port.
  virtual void close() = 0;
  virtual std::string name() const = 0;
  /// The operating system's descriptor of an open device port (handed to the guardian), -1 for
  /// ports without one.
  virtual int nativeHandle() const { return -1; }
};

/// Opens a port; returns nullptr and sets `error` (a one-line human message) on failure.
/// Called on the io thread.
using PortFactory = std::function<std::unique_ptr<Port>(boost::asio::io_context&, std::string& error)>;

/// A boost::asio::serial_port set to `baud` 8N1, no flow control, raw mode.
class SerialPort final : public Port {
 public:
  /// @throws PortError with the device name and system message if it cannot be opened.
  SerialPort(boost::asio::io_context& ctx, const std::string& device, unsigned baud = 115200);
  ~SerialPort() override;
  void asyncWrite(std::vector<std::uint8_t> bytes, WriteHandler handler) override;
  void asyncReadSome(ReadHandler handler) override;
  void close() override;
  std::string name() const override { return device_; }
  int nativeHandle() const override;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
  std::string device_;
};

/// Factory for SerialPort on `device` (errors become the message, never an exception).
PortFactory serialPortFactory(const std::string& device, unsigned baud = 115200);

/// In-memory port for unit tests. A `responder` sees every written chunk and may queue replies,
/// which are delivered after `delay` and split into fragments of at most `fragment_bytes`.
/// Must be used from the io thread (tests post to it) except where noted.
class MockPort final : public Port {
 public:
  using Responder = std::function<void(MockPort& port, const std::vector<std::uint8_t>& written)>;

  explicit MockPort(boost::asio::io_context& ctx, Responder responder = {});
  ~MockPort() override;
  void asyncWrite(std::vector<std::uint8_t> bytes, WriteHandler handler) override;
  void asyncReadSome(ReadHandler handler) override;
  void close() override;
  std::string name() const override { return "mock"; }

  /// Queues bytes for the reader after `delay` (fragmented by fragment_bytes).
  void reply(const std::vector<std::uint8_t>& bytes, std::chrono::milliseconds delay = std::chrono::milliseconds(0));
  void reply(const std::string& text, std::chrono::milliseconds delay = std::chrono::milliseconds(0));
  /// Makes the port fail: the pending read (and later ones) complete with an I/O error.
  void fail();
  void setFragmentBytes(std::size_t n) { fragment_bytes_ = n == 0 ? 1 : n; }
  /// Every byte written so far.
  const std::vector<std::uint8_t>& written() const { return written_; }

 private:
  void deliver();
  boost::asio::io_context& ctx_;
  Responder responder_;
  bool open_ = true;
  bool failed_ = false;
  std::size_t fragment_bytes_ = 1 << 20;
  std::vector<std::uint8_t> inbox_;
  ReadHandler pending_read_;
  std::vector<std::uint8_t> written_;
  std::shared_ptr<bool> alive_;
};

}  // namespace morepucks::comm
