// SPDX-License-Identifier: GPL-3.0-or-later
// The threaded pipeline (thesis §2.3.2: CaptureThread -> ImageBuffer -> ProcessingThread), rebuilt
// with owned threads, atomic stop flags and a bounded drop-oldest buffer that never blocks capture.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "morepucks/model/rate_meter.hpp"
#include "morepucks/model/snapshot.hpp"
#include "morepucks/vision/frame_source.hpp"
#include "morepucks/vision/tracker.hpp"

namespace morepucks::vision {

/// Bounded FIFO of frames between capture and processing. push() never blocks: when full, the
/// oldest frame is dropped and counted. Thread-safe (any number of producers and consumers).
class FrameBuffer {
 public:
  /// @throws InvalidArgument when capacity is 0.
  explicit FrameBuffer(std::size_t capacity);

  /// Adds a frame, dropping the oldest when full. Ignored after close().
  void push(Frame frame);
  /// Waits up to `timeout` for a frame; nullopt on timeout or when closed and empty.
  std::optional<Frame> pop(std::chrono::milliseconds timeout);
  /// No more frames will come; wakes every waiting pop().
  void close();
  bool closed() const;

  std::size_t size() const;
  std::size_t capacity() const { return capacity_; }
  std::uint64_t pushed() const;
  std::uint64_t dropped() const;

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Frame> frames_;
  std::uint64_t pushed_ = 0;
  std::uint64_t dropped_ = 0;
  bool closed_ = false;
};

/// Owns the capture thread: reads the source as fast as it delivers and pushes into the buffer.
/// The buffer is closed when the source ends or fails. stop() and the destructor join the thread.
class CaptureRunner {
 public:
  CaptureRunner(FrameSource& source, FrameBuffer& buffer);
  ~CaptureRunner();
  CaptureRunner(const CaptureRunner&) = delete;
  CaptureRunner& operator=(const CaptureRunner&) = delete;

  /// Starts the thread. @throws InvalidArgument when already running.
  void start();
  /// Requests the stop and joins. Safe to call repeatedly.
  void stop();
  bool running() const { return running_.load(); }
  std::uint64_t framesCaptured() const { return captured_.load(); }
  /// Frames received per second over the last second (0 once the source stalls for a second).
  double captureRate_hz() const;
  /// Why capture ended early: the exception that ended it, or the source's end problem (a
  /// truncated file); "" if none. Valid after the thread ended.
  std::string error() const;

 private:
  void loop();
  void recordEndProblem();

  FrameSource& source_;
  FrameBuffer& buffer_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> captured_{0};
  RateMeter rate_;  // on the steady clock's seconds
  mutable std::mutex error_mutex_;
  std::string error_;
};

/// Processing statistics (filter + localize + track time per frame).
struct ProcessingStats {
  std::uint64_t frames = 0;
  double processing_ms_mean = 0;
  double processing_ms_max = 0;
};

/// Owns the processing thread: pops frames, runs the Tracker and publishes a WorldSnapshot (stamped
/// with the frame's capture time) through the callback, which runs on the processing thread.
class ProcessingRunner {
 public:
  using Publish = std::function<void(const WorldSnapshot&, const TrackResult&)>;
  ProcessingRunner(FrameBuffer& buffer, Tracker& tracker, Publish publish);
  ~ProcessingRunner();
  ProcessingRunner(const ProcessingRunner&) = delete;
  ProcessingRunner& operator=(const ProcessingRunner&) = delete;

  void start();
  /// Requests the stop and joins (frames still buffered are not processed).
  void stop();
  /// Waits until the buffer is closed and drained (or stop()), then joins.
  void join();
  bool running() const { return running_.load(); }
  ProcessingStats stats() const;
  std::string error() const;

 private:
  void loop();

  FrameBuffer& buffer_;
  Tracker& tracker_;
  Publish publish_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};
  mutable std::mutex stats_mutex_;
  ProcessingStats stats_;
  double sum_ms_ = 0;
  std::string error_;
};

}  // namespace morepucks::vision
