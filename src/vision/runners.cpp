// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/runners.hpp"

#include <chrono>
#include <exception>

#include "morepucks/log/logging.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::vision {

namespace {
double steadySeconds(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}
}  // namespace

// ---- FrameBuffer -------------------------------------------------------------------------------

FrameBuffer::FrameBuffer(std::size_t capacity) : capacity_(capacity) {
  MOREPUCKS_THROW_UNLESS(capacity > 0, "a frame buffer needs room for at least one frame");
}

void FrameBuffer::push(Frame frame) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;
    if (frames_.size() == capacity_) {
      frames_.pop_front();
      ++dropped_;
    }
    frames_.push_back(std::move(frame));
    ++pushed_;
  }
  ready_.notify_one();
}

std::optional<Frame> FrameBuffer::pop(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!ready_.wait_for(lock, timeout, [&] { return !frames_.empty() || closed_; })) return std::nullopt;
  if (frames_.empty()) return std::nullopt;
  Frame f = std::move(frames_.front());
  frames_.pop_front();
  return f;
}

void FrameBuffer::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  ready_.notify_all();
}

bool FrameBuffer::closed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return closed_;
}

std::size_t FrameBuffer::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return frames_.size();
}

std::uint64_t FrameBuffer::pushed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pushed_;
}

std::uint64_t FrameBuffer::dropped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

// ---- CaptureRunner -----------------------------------------------------------------------------

CaptureRunner::CaptureRunner(FrameSource& source, FrameBuffer& buffer) : source_(source), buffer_(buffer) {}

CaptureRunner::~CaptureRunner() {
  stop();
}

void CaptureRunner::start() {
  MOREPUCKS_THROW_UNLESS(!thread_.joinable(), "capture runner already started");
  stop_.store(false);
  running_.store(true);
  thread_ = std::thread([this] { loop(); });
}

void CaptureRunner::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

std::string CaptureRunner::error() const {
  std::lock_guard<std::mutex> lock(error_mutex_);
  return error_;
}

void CaptureRunner::recordEndProblem() {
  std::string problem = source_.endProblem();
  if (problem.empty()) {
    return;
  }
  log::logger()->error("capture stopped: {}", problem);
  std::lock_guard<std::mutex> lock(error_mutex_);
  error_ = std::move(problem);
}

double CaptureRunner::captureRate_hz() const {
  return rate_.rate_hz(steadySeconds(std::chrono::steady_clock::now()));
}

void CaptureRunner::loop() {
  try {
    Frame frame;
    while (!stop_.load()) {
      if (!source_.read(frame)) {
        recordEndProblem();
        break;
      }
      frame.received = std::chrono::steady_clock::now();
      rate_.tick(steadySeconds(frame.received));
      buffer_.push(std::move(frame));
      frame = Frame{};
      captured_.fetch_add(1);
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    error_ = e.what();
    log::logger()->error("capture stopped: {}", e.what());
  }
  buffer_.close();
  running_.store(false);
}

// ---- ProcessingRunner --------------------------------------------------------------------------

ProcessingRunner::ProcessingRunner(FrameBuffer& buffer, Tracker& tracker, Publish publish)
    : buffer_(buffer), tracker_(tracker), publish_(std::move(publish)) {}

ProcessingRunner::~ProcessingRunner() {
  stop();
}

void ProcessingRunner::start() {
  MOREPUCKS_THROW_UNLESS(!thread_.joinable(), "processing runner already started");
  stop_.store(false);
  running_.store(true);
  thread_ = std::thread([this] { loop(); });
}

void ProcessingRunner::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void ProcessingRunner::join() {
  if (thread_.joinable()) thread_.join();
}

ProcessingStats ProcessingRunner::stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return stats_;
}

std::string ProcessingRunner::error() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return error_;
}

void ProcessingRunner::loop() {
  using Clock = std::chrono::steady_clock;
  try {
    while (!stop_.load()) {
      auto frame = buffer_.pop(std::chrono::milliseconds(50));
      if (!frame) {
        if (buffer_.closed() && buffer_.size() == 0) break;
        continue;
      }
      const auto t0 = Clock::now();
      TrackResult result = tracker_.process(frame->image, frame->stamp);
      result.received = frame->received;
      const WorldSnapshot snapshot = tracker_.snapshot();
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      if (publish_) publish_(snapshot, result);
      std::lock_guard<std::mutex> lock(stats_mutex_);
      ++stats_.frames;
      sum_ms_ += ms;
      stats_.processing_ms_mean = sum_ms_ / static_cast<double>(stats_.frames);
      stats_.processing_ms_max = std::max(stats_.processing_ms_max, ms);
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    error_ = e.what();
    log::logger()->error("processing stopped: {}", e.what());
  }
  running_.store(false);
}

}  // namespace morepucks::vision
