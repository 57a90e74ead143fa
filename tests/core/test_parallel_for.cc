// core/parallel_for.h's ParallelForAll: every item runs whatever fails, and the error reported is
// the lowest failing item's, as thrown, for any thread count.
#include "bacsim/core/parallel_for.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

namespace bacsim::core {
namespace {

TEST(ParallelForAll, RunsEveryItemOnceAndTheResultDoesNotDependOnTheThreads) {
  for (int threads : {1, 2, 3, 8, 0}) {
    std::vector<int> runs(97, 0);
    std::vector<double> out(97, 0.0);
    ParallelForAll(runs.size(), threads, [&](size_t i) {
      ++runs[i];
      out[i] = 0.5 * static_cast<double>(i * i);
    });
    for (size_t i = 0; i < runs.size(); ++i) {
      ASSERT_EQ(runs[i], 1) << "item " << i << ", threads " << threads;
      ASSERT_EQ(out[i], 0.5 * static_cast<double>(i * i));
    }
  }
  ParallelForAll(0, 4, [](size_t) { FAIL() << "no item to run"; });
}

TEST(ParallelForAll, RethrowsTheLowestFailingItemsExceptionAsThrownAfterRunningAll) {
  for (int threads : {1, 2, 4, 16}) {
    std::atomic<int> ran{0};
    try {
      ParallelForAll(40, threads, [&](size_t i) {
        ++ran;
        if (i == 31) throw std::runtime_error("item 31");
        if (i == 7 || i == 12) throw std::invalid_argument("item " + std::to_string(i));
      });
      FAIL() << "no exception, threads " << threads;
    } catch (const std::invalid_argument& e) {  // the type kept, not wrapped
      EXPECT_EQ(std::string(e.what()), "item 7") << "threads " << threads;
    }
    EXPECT_EQ(ran.load(), 40) << "every item runs, threads " << threads;
  }
}

}  // namespace
}  // namespace bacsim::core
