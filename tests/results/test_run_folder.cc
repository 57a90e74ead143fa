// The run folder's parts without a simulation: shard parsing, file locks, the bounded
// parallel-for.
#include <gtest/gtest.h>

#include <filesystem>
#include <numeric>
#include <set>
#include <thread>

#include "bacsim/core/parallel_for.h"
#include "bacsim/results/run_folder.h"
#include "common/temp_path.h"

namespace brs = bacsim::results;
namespace bc = bacsim::core;
namespace fs = std::filesystem;

namespace {
std::string ShardError(const std::string& spec) {
  try {
    brs::ParseShard(spec, "--shard");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Shard, ParsesKOfNAndSplitsTheTracks) {
  const brs::Shard s = brs::ParseShard("3/4");
  EXPECT_EQ(s.index, 3);
  EXPECT_EQ(s.count, 4);
  EXPECT_EQ(s.Label(), "3/4");
  // Every track belongs to exactly one of the N shards.
  for (int k = 0; k < 50; ++k) {
    int owners = 0;
    for (int i = 1; i <= 4; ++i) owners += brs::ParseShard(std::to_string(i) + "/4").Owns(k);
    EXPECT_EQ(owners, 1) << k;
  }
  EXPECT_TRUE(s.Owns(2));
  EXPECT_TRUE(s.Owns(6));
  EXPECT_FALSE(s.Owns(3));
}

TEST(Shard, BadSpecsNameTheOptionAndTheRule) {
  EXPECT_EQ(ShardError("0/4"), "--shard '0/4': K must be in 1..4 (shards are numbered from 1)");
  EXPECT_EQ(ShardError("5/4"), "--shard '5/4': K must be in 1..4 (shards are numbered from 1)");
  EXPECT_EQ(ShardError("4"), "--shard '4': expected K/N (shard K of N, 1 <= K <= N), e.g. 1/4");
  EXPECT_EQ(ShardError("a/4"), "--shard 'a/4': K 'a' is not a whole number");
  EXPECT_EQ(ShardError("1/0"), "--shard '1/0': N must be >= 1");
  EXPECT_EQ(ShardError("1/4x"), "--shard '1/4x': N '4x' is not a whole number");
}

TEST(FileLock, IsExclusiveUntilReleased) {
  const fs::path d = bacsim::testutil::TempPath("bacsim_test_file_lock");
  fs::create_directories(d);
  const std::string path = (d / "x.lock").string();
  {
    auto a = brs::FileLock::TryAcquire(path);
    ASSERT_TRUE(a.has_value());
    EXPECT_FALSE(brs::FileLock::TryAcquire(path).has_value());  // a second open file description
    std::thread t([&] { EXPECT_FALSE(brs::FileLock::TryAcquire(path).has_value()); });
    t.join();
  }
  EXPECT_TRUE(brs::FileLock::TryAcquire(path).has_value());
  try {
    brs::FileLock::TryAcquire((d / "no" / "such" / "dir.lock").string());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/dir.lock: cannot open lock file"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(ParallelFor, EveryItemOnceWhateverTheThreadCount) {
  for (int threads : {1, 2, 3, 8}) {
    std::vector<int> hits(1000, 0);
    std::set<int> workers;
    std::mutex m;
    bc::ParallelFor(
        hits.size(), threads,
        [&](int w) -> bc::ItemFn {
          {
            std::lock_guard<std::mutex> lock(m);
            workers.insert(w);
          }
          return [&](size_t i) { hits[i] += static_cast<int>(i); };
        },
        nullptr, "test");
    for (size_t i = 0; i < hits.size(); ++i) ASSERT_EQ(hits[i], static_cast<int>(i)) << threads;
    EXPECT_LE(static_cast<int>(workers.size()), threads);
  }
  EXPECT_EQ(bc::WorkerCount(8, 3), 3);
  EXPECT_EQ(bc::WorkerCount(100000, 1000000), bc::kMaxThreads);
  EXPECT_EQ(bc::WorkerCount(4, 0), 1);
}

TEST(ParallelFor, AFailingItemStopsTheOthersAndIsReported) {
  std::atomic<int> done{0};
  try {
    bc::ParallelFor(
        10000, 2,
        [&](int) -> bc::ItemFn {
          return [&](size_t i) {
            if (i == 5) throw std::runtime_error("item 5 broke");
            ++done;
          };
        },
        nullptr, "stage X");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "stage X: item 5 broke");
  }
  EXPECT_LT(done.load(), 10000);
  std::atomic<bool> stop{true};
  bc::ParallelFor(
      10, 2, [&](int) -> bc::ItemFn { return [&](size_t) { ++done; }; }, &stop, "stopped");
}
