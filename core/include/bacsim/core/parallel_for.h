// One bounded parallel-for for the runner, the sweep and the calibration: items [0, n) pulled in
// order by at most `threads` worker threads, each with its own state made on that thread (a
// simulator, an OSMesa context). Which worker runs an item never changes what the item computes,
// so results do not depend on the thread count. Two ways to fail: ParallelFor stops at the first
// error (a run of many tracks), ParallelForAll runs every item and reports the lowest failing one
// (a library call of a few independent items, whose error must not depend on the threads).
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <string>

namespace bacsim::core {

// The most worker threads any stage starts; more cannot help on a machine's cores and only cost
// memory (each worker holds a simulator and a render context).
inline constexpr int kMaxThreads = 256;

// The worker count for `requested` threads (0 = the machine's cores) and n items: at least 1,
// at most min(n, kMaxThreads).
int WorkerCount(int requested, size_t n_items);

// A worker: made once per thread by make_worker(w), then called with each item it pulls.
using ItemFn = std::function<void(size_t item)>;
using MakeWorkerFn = std::function<ItemFn(int worker)>;

// Runs every item of [0, n) on WorkerCount(threads, n) threads; stops pulling new items once
// *stop is true (the items under way finish). The first exception of a worker (from making it or
// from an item) stops the others and is rethrown as std::runtime_error with `what` in front. A
// thread that cannot be created is an error naming the count, never std::terminate.
void ParallelFor(size_t n, int threads, const MakeWorkerFn& make_worker, const std::atomic<bool>* stop,
                 const std::string& what);

// Runs every item of [0, n) on WorkerCount(threads, n) threads, the calling thread one of them,
// whatever fails; then rethrows the exception of the lowest failing item as it was thrown (its
// type and message), so the error reported is the same for any thread count. A thread that cannot
// be created leaves its share to the others (the calling thread at least).
void ParallelForAll(size_t n, int threads, const ItemFn& item);

}  // namespace bacsim::core
