// SPDX-License-Identifier: GPL-3.0-or-later
// The simulator's helper threads (see worker_pool.hpp).
#include "morepucks/sim/worker_pool.hpp"

#include <algorithm>

namespace morepucks::sim {

namespace {

/// Slice k of `slices` over [0, n): contiguous, sizes differing by at most one.
std::pair<std::size_t, std::size_t> sliceBounds(std::size_t n, std::size_t slices, std::size_t k) {
  return {n * k / slices, n * (k + 1) / slices};
}

/// How many times a waiting thread yields before it sleeps: about a millisecond.
constexpr int kSpins = 4000;

}  // namespace

std::size_t WorkerPool::cores() {
  return std::max<std::size_t>(1, std::thread::hardware_concurrency());
}

WorkerPool::WorkerPool(std::size_t threads) {
  const std::size_t total = threads == 0 ? cores() : threads;
  for (std::size_t k = 1; k < total; ++k) {
    helpers_.emplace_back([this, k] { helperLoop(k); });
  }
}

WorkerPool::~WorkerPool() {
  stop_.store(true);
  { std::lock_guard<std::mutex> lock(mutex_); }
  work_.notify_all();
  for (auto& t : helpers_) {
    t.join();
  }
}

template <typename Ready>
void WorkerPool::await(Ready&& ready, std::condition_variable& cv, std::atomic<int>& sleepers) {
  for (int k = 0; k < kSpins; ++k) {
    if (ready()) {
      return;
    }
    std::this_thread::yield();
  }
  // The waker changes what ready() reads and then looks at `sleepers` (both sequentially
  // consistent): either it sees this thread counted and notifies under the mutex, or this thread's
  // check under the mutex sees the change.
  std::unique_lock<std::mutex> lock(mutex_);
  sleepers.fetch_add(1);
  cv.wait(lock, ready);
  sleepers.fetch_sub(1);
}

void WorkerPool::forEach(std::size_t n, const std::function<void(std::size_t, std::size_t)>& slice,
                         std::size_t min_slice) {
  forEachSlice(
      n, [&slice](std::size_t, std::size_t begin, std::size_t end) { slice(begin, end); }, min_slice);
}

void WorkerPool::forEachSlice(std::size_t n, const std::function<void(std::size_t, std::size_t, std::size_t)>& slice,
                              std::size_t min_slice) {
  const std::size_t slices = std::min(threads(), std::max<std::size_t>(1, n / std::max<std::size_t>(1, min_slice)));
  if (slices <= 1) {
    if (n > 0) {
      slice(0, 0, n);
    }
    return;
  }
  slices_ = slices;
  n_ = n;
  slice_ = &slice;
  errors_.assign(slices, nullptr);
  pending_.store(helpers_.size());  // every helper acknowledges every loop, with a slice or without
  generation_.fetch_add(1);         // publishes the loop
  if (sleeping_helpers_.load() > 0) {
    std::lock_guard<std::mutex> lock(mutex_);
    work_.notify_all();
  }
  const auto [b, e] = sliceBounds(n, slices, 0);
  try {
    slice(0, b, e);
  } catch (...) {
    errors_[0] = std::current_exception();
  }
  await([this] { return pending_.load() == 0; }, done_, sleeping_caller_);
  slice_ = nullptr;
  for (const auto& error : errors_) {
    if (error) {
      std::rethrow_exception(error);
    }
  }
}

void WorkerPool::helperLoop(std::size_t index) {
  std::uint64_t seen = 0;
  for (;;) {
    await([&] { return stop_.load() || generation_.load() != seen; }, work_, sleeping_helpers_);
    if (stop_.load()) {
      return;
    }
    seen = generation_.load();
    if (index < slices_) {  // (fewer slices than threads: nothing to do but say so)
      const auto [begin, end] = sliceBounds(n_, slices_, index);
      try {
        (*slice_)(index, begin, end);
      } catch (...) {
        errors_[index] = std::current_exception();
      }
    }
    if (pending_.fetch_sub(1) == 1 && sleeping_caller_.load() > 0) {
      std::lock_guard<std::mutex> lock(mutex_);
      done_.notify_one();
    }
  }
}

}  // namespace morepucks::sim
