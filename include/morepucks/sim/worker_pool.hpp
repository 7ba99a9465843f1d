// SPDX-License-Identifier: GPL-3.0-or-later
// A fixed set of helper threads that run one loop over robots in contiguous slices, the calling
// thread taking the first slice: the simulator's one way of using several cores. The caller gets
// control back when every slice is done, so what each slice writes (one slot per robot) is read
// in robot order afterwards, and a run is bit-identical whatever the number of threads.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace morepucks::sim {

/// Loops come at every physics step, a few hundred microseconds apart: a helper spins (yielding)
/// for a while after a loop before it sleeps, so the next loop reaches it without a wake-up's
/// latency (tens of microseconds on a virtual machine, more than a small slice's work).
class WorkerPool {
 public:
  /// `threads` in all, the caller included (1: no helper, everything on the caller; 0: all cores).
  explicit WorkerPool(std::size_t threads);
  ~WorkerPool();  ///< stops and joins the helpers
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  std::size_t threads() const { return helpers_.size() + 1; }

  /// Calls `slice(begin, end)` over [0, n) cut in at most threads() contiguous slices of at least
  /// `min_slice` items (small loops stay on the caller) and returns once all are done; an
  /// exception thrown in a slice is rethrown here (the first one, by slice).
  void forEach(std::size_t n, const std::function<void(std::size_t, std::size_t)>& slice, std::size_t min_slice = 64);
  /// forEach, telling each call its slice's number k (0, 1, ... in the order of the items, below
  /// threads()): `slice(k, begin, end)`, for outputs kept per slice and joined in order.
  void forEachSlice(std::size_t n, const std::function<void(std::size_t, std::size_t, std::size_t)>& slice,
                    std::size_t min_slice = 64);

  /// The number of cores (at least 1).
  static std::size_t cores();

 private:
  void helperLoop(std::size_t index);
  /// Until `ready()`: spins a while, then sleeps on `cv` (counted in `sleepers`).
  template <typename Ready>
  void await(Ready&& ready, std::condition_variable& cv, std::atomic<int>& sleepers);

  std::vector<std::thread> helpers_;
  std::mutex mutex_;
  std::condition_variable work_;
  std::condition_variable done_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> generation_{0};  ///< a new loop for the helpers
  std::atomic<std::size_t> pending_{0};       ///< helpers not yet done with the loop
  std::atomic<int> sleeping_helpers_{0};
  std::atomic<int> sleeping_caller_{0};
  // The loop's description, written before generation_ moves on (which publishes it).
  std::size_t slices_ = 0;
  std::size_t n_ = 0;
  const std::function<void(std::size_t, std::size_t, std::size_t)>* slice_ = nullptr;
  std::vector<std::exception_ptr> errors_;  ///< by slice
};

}  // namespace morepucks::sim
