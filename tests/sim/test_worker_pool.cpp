// SPDX-License-Identifier: GPL-3.0-or-later
// The simulator's helper threads: every item once, in contiguous ordered slices, on several
// threads; exceptions come back to the caller; small loops stay on it.
#include <atomic>
#include <numeric>
#include <set>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "morepucks/sim/worker_pool.hpp"

namespace morepucks::sim {
namespace {

TEST(WorkerPool, EveryItemOnceInContiguousSlicesOnSeveralThreads) {
  WorkerPool pool(3);
  ASSERT_EQ(pool.threads(), 3U);
  for (int round = 0; round < 2000; ++round) {  // loops back to back, as physics steps come
    const std::size_t n = 1 + static_cast<std::size_t>(round % 700);
    std::vector<int> hits(n, 0);
    std::vector<std::pair<std::size_t, std::size_t>> slices(3, {0, 0});
    std::atomic<int> count{0};
    pool.forEach(
        n,
        [&](std::size_t b, std::size_t e) {
          slices[static_cast<std::size_t>(count++)] = {b, e};
          for (std::size_t i = b; i < e; ++i) {
            ++hits[i];
          }
        },
        100);
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(hits[i], 1) << "item " << i << " of " << n;
    }
    EXPECT_EQ(count.load(), static_cast<int>(std::clamp<std::size_t>(n / 100, 1, 3))) << n;
  }
}

// Each call is told its slice's number, in the order of the items, whatever the count (odd ones
// included: a number worked out from `begin` would repeat there).
TEST(WorkerPool, EachSliceKnowsItsNumberInOrder) {
  WorkerPool pool(2);
  for (const std::size_t n : {2U, 3U, 5U, 7U, 691U, 1001U}) {
    std::vector<std::pair<std::size_t, std::size_t>> bounds(2, {0, 0});
    std::vector<int> calls(2, 0);
    pool.forEachSlice(
        n,
        [&](std::size_t k, std::size_t b, std::size_t e) {
          ASSERT_LT(k, 2U);
          ++calls[k];
          bounds[k] = {b, e};
        },
        1);
    EXPECT_EQ(calls, (std::vector<int>{1, 1})) << n;
    EXPECT_EQ(bounds[0].first, 0U);
    EXPECT_EQ(bounds[0].second, bounds[1].first) << n;
    EXPECT_EQ(bounds[1].second, n);
  }
}

TEST(WorkerPool, TheSlicesRunOnOtherThreadsToo) {
  WorkerPool pool(2);
  std::set<std::thread::id> ids;
  std::mutex m;
  pool.forEach(1000, [&](std::size_t, std::size_t) {
    std::lock_guard<std::mutex> lock(m);
    ids.insert(std::this_thread::get_id());
  });
  EXPECT_EQ(ids.size(), 2U);
  EXPECT_EQ(ids.count(std::this_thread::get_id()), 1U) << "the caller takes a slice";
}

TEST(WorkerPool, AnExceptionInAHelpersSliceReachesTheCaller) {
  WorkerPool pool(2);
  EXPECT_THROW(pool.forEach(1000,
                            [&](std::size_t b, std::size_t) {
                              if (b > 0) {
                                throw std::runtime_error("slice failed");
                              }
                            }),
               std::runtime_error);
  std::atomic<std::size_t> sum{0};  // and the pool still works
  pool.forEach(1000, [&](std::size_t b, std::size_t e) { sum += e - b; });
  EXPECT_EQ(sum.load(), 1000U);
}

TEST(WorkerPool, OneThreadAndTinyLoopsStayOnTheCaller) {
  for (const std::size_t threads : {1U, 4U}) {
    WorkerPool pool(threads);
    int calls = 0;
    pool.forEach(10, [&](std::size_t b, std::size_t e) {
      ++calls;
      EXPECT_EQ(b, 0U);
      EXPECT_EQ(e, 10U);
    });
    EXPECT_EQ(calls, 1);
    pool.forEach(0, [&](std::size_t, std::size_t) { ++calls; });
    EXPECT_EQ(calls, 1);
  }
  EXPECT_GE(WorkerPool(0).threads(), 1U);
}

}  // namespace
}  // namespace morepucks::sim
