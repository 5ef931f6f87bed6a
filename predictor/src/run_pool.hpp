// Runs of an experiment or evaluation in parallel: run(k) for k = 0..count-1 on `threads` threads
// (0: every core), each result stored by its index so the thread count changes nothing;
// `progress(done, count)` after each run, serialised. The first exception a run throws is
// rethrown once every thread has stopped.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace pss::detail {

template <typename Result>
std::vector<Result> run_in_parallel(int count, int threads, const std::function<Result(int)>& run,
                                    const std::function<void(int, int)>& progress) {
  std::vector<Result> results(static_cast<std::size_t>(std::max(count, 0)));
  const int workers =
      std::clamp(threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency()), 1,
                 std::max(1, count));
  std::atomic<int> next{0};
  std::mutex mutex;
  int done = 0;
  std::exception_ptr failure;
  auto worker = [&]() {
    for (int k; (k = next++) < count;) {
      try {
        Result r = run(k);
        std::lock_guard lock(mutex);
        results[static_cast<std::size_t>(k)] = std::move(r);
        if (progress) progress(++done, count);
      } catch (...) {
        std::lock_guard lock(mutex);
        if (!failure) failure = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < workers; ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return results;
}

}  // namespace pss::detail
