#include "bacsim/core/parallel_for.h"

#include <algorithm>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

namespace bacsim::core {

int WorkerCount(int requested, size_t n_items) {
  int t = requested > 0 ? requested : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  t = std::min(t, kMaxThreads);
  if (n_items < static_cast<size_t>(t)) t = static_cast<int>(std::max<size_t>(n_items, 1));
  return std::max(t, 1);
}

void ParallelFor(size_t n, int threads, const MakeWorkerFn& make_worker, const std::atomic<bool>* stop,
                 const std::string& what) {
  if (n == 0) return;
  const int workers = WorkerCount(threads, n);
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;
  std::string first_error;
  const auto fail = [&](const std::string& e) {
    std::lock_guard<std::mutex> lock(mutex);
    if (first_error.empty()) first_error = e;
    failed.store(true);
  };
  const auto body = [&](int w) {
    try {
      const ItemFn item = make_worker(w);
      for (size_t i; !failed.load() && !(stop && stop->load()) && (i = next.fetch_add(1)) < n;) item(i);
    } catch (const std::exception& e) {
      fail(e.what());
    } catch (...) {
      fail("unknown error");
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(workers);
  std::string spawn_error;
  for (int w = 0; w < workers; ++w) {
    try {
      pool.emplace_back(body, w);
    } catch (const std::exception& e) {  // a system error, or bad_alloc under a memory limit
      spawn_error = "cannot start worker thread " + std::to_string(w + 1) + " of " + std::to_string(workers) + " (" +
                    e.what() + "): lower --threads";
      fail(spawn_error);
      break;
    }
  }
  for (auto& t : pool) t.join();
  if (!spawn_error.empty()) throw std::runtime_error(what + ": " + spawn_error);
  if (failed.load()) throw std::runtime_error(what + ": " + first_error);
}

void ParallelForAll(size_t n, int threads, const ItemFn& item) {
  if (n == 0) return;
  const int workers = WorkerCount(threads, n);
  std::vector<std::exception_ptr> errors(n);
  std::atomic<size_t> next{0};
  const auto body = [&] {
    for (size_t i; (i = next.fetch_add(1)) < n;) {
      try {
        item(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (int w = 1; w < workers; ++w) {
    try {
      pool.emplace_back(body);
    } catch (const std::exception&) {  // no more threads: the ones started and this one do the rest
      break;
    }
  }
  body();
  for (auto& t : pool) t.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace bacsim::core
