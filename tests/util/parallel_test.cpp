// util/parallel.h: parallel_chunks covers every index once; parallel_invoke runs both tasks
// and rethrows a task's exception only after the other has finished.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "texsal/util/parallel.h"

namespace texsal {
namespace {

TEST(Parallel, ChunksCoverEveryIndexOnce) {
  for (int threads : {1, 2, 3}) {
    std::vector<std::atomic<int>> hits(1000);
    parallel_chunks(1000, threads, 7, [&](int64_t b, int64_t e, int t) {
      EXPECT_LT(t, threads);
      for (int64_t i = b; i < e; ++i) ++hits[i];
    });
    for (const auto& h : hits) ASSERT_EQ(h.load(), 1) << threads;
  }
}

TEST(Parallel, InvokeRunsBothTasksAndRethrowsAfterBoth) {
  for (int threads : {1, 2, 8}) {
    int a = 0, b = 0;
    parallel_invoke(
        threads, [&] { a = 1; }, [&] { b = 2; });
    EXPECT_EQ(a + b, 3) << threads;
  }
  // With two threads the slow task still finishes before the other's exception reaches us.
  std::atomic<bool> slow_done{false};
  EXPECT_THROW(parallel_invoke(
                   2,
                   [&] {
                     std::this_thread::sleep_for(std::chrono::milliseconds(50));
                     slow_done = true;
                   },
                   [] { throw std::runtime_error("task b"); }),
               std::runtime_error);
  EXPECT_TRUE(slow_done.load());
}

}  // namespace
}  // namespace texsal
