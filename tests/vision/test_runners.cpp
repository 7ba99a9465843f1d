// SPDX-License-Identifier: GPL-3.0-or-later
// Buffer and thread tests (run them under ThreadSanitizer with -DMOREPUCKS_ENABLE_TSAN=ON).
#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "morepucks/model/error.hpp"
#include "morepucks/vision/mock_camera.hpp"
#include "morepucks/vision/runners.hpp"

#include "support/test_support.hpp"
#include "vision_test_util.hpp"

namespace morepucks::vision {
namespace {

using namespace std::chrono_literals;

Frame numbered(std::uint64_t i) {
  Frame f;
  f.index = i;
  f.stamp = Timestamp{static_cast<std::int64_t>(i)};
  f.image = cv::Mat(2, 2, CV_8UC3, cv::Scalar::all(static_cast<double>(i % 256)));
  return f;
}

TEST(FrameBuffer, DropsTheOldestWhenFull) {
  FrameBuffer buffer(3);
  for (std::uint64_t i = 0; i < 10; ++i) buffer.push(numbered(i));
  EXPECT_EQ(buffer.size(), 3u);
  EXPECT_EQ(buffer.pushed(), 10u);
  EXPECT_EQ(buffer.dropped(), 7u);
  for (std::uint64_t want : {7u, 8u, 9u}) {
    auto f = buffer.pop(0ms);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->index, want);
  }
  EXPECT_FALSE(buffer.pop(1ms));
  EXPECT_THROW(FrameBuffer(0), InvalidArgument);
}

TEST(FrameBuffer, PopTimesOutAndCloseWakesWaiters) {
  FrameBuffer buffer(2);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(buffer.pop(30ms));
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 25ms);
  // A waiter whose own timeout is far away: only close() can end its pop().
  std::atomic<bool> waiting{false};
  auto waiter = std::async(std::launch::async, [&] {
    waiting = true;
    return buffer.pop(std::chrono::hours(1));
  });
  ASSERT_TRUE(morepucks::test::waitFor([&] { return waiting.load(); }));
  // (close() may also come just before the waiter blocks: a pop() on a closed buffer returns at
  // once, so both orders end the same way.)
  buffer.close();
  ASSERT_EQ(waiter.wait_for(morepucks::test::kDeadline), std::future_status::ready) << "close() woke no one";
  EXPECT_FALSE(waiter.get());
  buffer.push(numbered(1));  // ignored after close
  EXPECT_EQ(buffer.size(), 0u);
}

TEST(FrameBuffer, ConcurrentProducersAndConsumersLoseNothingButDrops) {
  FrameBuffer buffer(4);
  std::atomic<std::uint64_t> popped{0};
  std::vector<std::thread> threads;
  for (int p = 0; p < 2; ++p) {
    threads.emplace_back([&buffer, p] {
      for (std::uint64_t i = 0; i < 2000; ++i) buffer.push(numbered(i * 2 + static_cast<std::uint64_t>(p)));
    });
  }
  std::vector<std::thread> consumers;
  for (int c = 0; c < 2; ++c) {
    consumers.emplace_back([&] {
      while (true) {
        auto f = buffer.pop(20ms);
        if (!f) {
          if (buffer.closed()) return;
          continue;
        }
        popped.fetch_add(1);
      }
    });
  }
  for (auto& t : threads) t.join();
  buffer.close();
  for (auto& t : consumers) t.join();
  EXPECT_EQ(buffer.pushed(), 4000u);
  EXPECT_EQ(popped.load() + buffer.dropped() + buffer.size(), 4000u);
}

TEST(Runners, ProcessEveryFrameOfAFiniteSourceWithCaptureStamps) {
  const auto cfg = test::makeConfig(640, 480, 2);
  const MockCamera cam(cfg);
  GeneratedSource source(
      [&](Timestamp t, std::uint64_t) {
        const double s = toSeconds(t);
        return cam.render({{RobotId{1}, {0.5 + 0.1 * s, 0.5, 0.0}}, {RobotId{2}, {1.5, 1.0, 1.0}}});
      },
      30.0, 20, Pacing::as_fast_as_possible, SourceInfo{"mock", 640, 480, 30.0, 20});
  FrameBuffer buffer(64);  // large enough that nothing is dropped
  Tracker tracker(cfg);
  std::mutex m;
  std::vector<WorldSnapshot> snaps;
  CaptureRunner capture(source, buffer);
  ProcessingRunner processing(buffer, tracker, [&](const WorldSnapshot& s, const TrackResult&) {
    std::lock_guard<std::mutex> lock(m);
    snaps.push_back(s);
  });
  processing.start();
  capture.start();
  processing.join();  // ends when the source is exhausted and the buffer drained
  capture.stop();
  EXPECT_EQ(capture.framesCaptured(), 20u);
  EXPECT_EQ(buffer.dropped(), 0u);
  EXPECT_TRUE(capture.error().empty());
  EXPECT_TRUE(processing.error().empty());
  ASSERT_EQ(snaps.size(), 20u);
  for (std::size_t i = 0; i < snaps.size(); ++i) {
    EXPECT_EQ(snaps[i].stamp, fromSeconds(static_cast<double>(i) / 30.0));
    ASSERT_EQ(snaps[i].robots.size(), 2u);
    EXPECT_TRUE(snaps[i].robots[0].visible);
  }
  EXPECT_EQ(processing.stats().frames, 20u);
  EXPECT_GT(processing.stats().processing_ms_mean, 0.0);
}

TEST(Runners, SlowProcessingDropsOldFramesWithoutBlockingCapture) {
  GeneratedSource source([](Timestamp, std::uint64_t) { return cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(230)); },
                         1000.0, 300, Pacing::as_fast_as_possible, SourceInfo{"blank", 640, 480, 1000.0, 300});
  FrameBuffer buffer(2);
  CaptureRunner capture(source, buffer);
  capture.start();
  EXPECT_TRUE(morepucks::test::waitFor([&] { return !capture.running(); })) << "capture must finish without a consumer";
  capture.stop();
  EXPECT_EQ(capture.framesCaptured(), 300u);
  EXPECT_EQ(buffer.dropped(), 298u);
  // The two newest frames are the ones kept.
  EXPECT_EQ(buffer.pop(0ms)->index, 298u);
  EXPECT_EQ(buffer.pop(0ms)->index, 299u);
}

TEST(Runners, StopEndsAnEndlessPacedSourcePromptly) {
  const auto cfg = test::makeConfig(640, 480, 1);
  const MockCamera cam(cfg);
  GeneratedSource source(
      [&](Timestamp, std::uint64_t) {
        return cam.render({{RobotId{1}, {1.0, 0.75, 0.0}}});
      },
      60.0, -1, Pacing::real_time, SourceInfo{"endless", 640, 480, 60.0, -1});
  FrameBuffer buffer(4);
  Tracker tracker(cfg);
  std::atomic<int> published{0};
  {
    CaptureRunner capture(source, buffer);
    ProcessingRunner processing(buffer, tracker, [&](const WorldSnapshot&, const TrackResult&) { ++published; });
    capture.start();
    processing.start();
    EXPECT_THROW(capture.start(), InvalidArgument);
    ASSERT_TRUE(morepucks::test::waitFor([&] { return published.load() > 3; }));
    // "Promptly": the source never ends, so a stop() that waited for it would never return. The
    // deadline only catches that hang (how long a stop takes is not a test's business).
    auto stopped = std::async(std::launch::async, [&] {
      capture.stop();
      processing.stop();
    });
    ASSERT_EQ(stopped.wait_for(morepucks::test::kDeadline), std::future_status::ready) << "stop() hangs";
    EXPECT_FALSE(capture.running());
    EXPECT_FALSE(processing.running());
  }  // destructors after stop(): no double join
  EXPECT_GT(published.load(), 3);
}

/// Set when the thread that touched it ends (a thread_local's destructor runs as its thread exits,
/// before a join of that thread returns).
struct ThreadEnd {
  std::atomic<bool>* ended = nullptr;
  ~ThreadEnd() {
    if (ended != nullptr) {
      ended->store(true);
    }
  }
};

TEST(Runners, DestructorsJoinRunningThreads) {
  static std::atomic<bool> capture_thread_ended{false};
  static std::atomic<std::thread::id> capture_thread{};
  GeneratedSource source(
      [](Timestamp, std::uint64_t) {
        thread_local ThreadEnd end{&capture_thread_ended};
        capture_thread.store(std::this_thread::get_id());
        return cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(0));
      },
      500.0, -1, Pacing::real_time, SourceInfo{"endless", 8, 8, 500.0, -1});
  FrameBuffer buffer(2);
  {
    CaptureRunner capture(source, buffer);
    capture.start();
    ASSERT_TRUE(morepucks::test::waitFor([&] { return capture.framesCaptured() > 0; }));
    EXPECT_NE(capture_thread.load(), std::this_thread::get_id()) << "frames come from the runner's own thread";
    EXPECT_FALSE(capture_thread_ended.load());
  }  // must not hang or terminate
  // The destructor returned: the capture thread has ended (it was joined, not left running).
  EXPECT_TRUE(capture_thread_ended.load());
}

TEST(Runners, CaptureErrorsAreReportedAndCloseTheBuffer) {
  GeneratedSource source(
      [](Timestamp, std::uint64_t i) -> cv::Mat {
        if (i == 3) throw IoError("camera unplugged");
        return cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(0));
      },
      1000.0, -1, Pacing::as_fast_as_possible, SourceInfo{"failing", 8, 8, 1000.0, -1});
  FrameBuffer buffer(8);
  CaptureRunner capture(source, buffer);
  capture.start();
  EXPECT_TRUE(morepucks::test::waitFor([&] { return buffer.closed(); }));
  capture.stop();
  EXPECT_TRUE(buffer.closed());
  EXPECT_EQ(capture.error(), "camera unplugged");
  EXPECT_EQ(capture.framesCaptured(), 3u);
}

}  // namespace
}  // namespace morepucks::vision
