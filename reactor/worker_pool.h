#pragma once
// A fixed set of worker threads that run one phase of a time step over all agents and wait for each
// other at its end. Which worker runs which agent varies from run to run; what an agent computes does
// not depend on it (each reads only the previous phase's messages and writes only its own slots), so
// results are the same for any number of threads.

#include <atomic>
#include <barrier>
#include <cstddef>
#include <functional>
#include <thread>
#include <vector>

namespace interrap::reactor {

class WorkerPool {
 public:
  /// `threads` workers in all, counting the calling thread (1: no thread is started).
  explicit WorkerPool(unsigned threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  unsigned threads() const { return threads_; }

  /// Calls task(item, worker) for every item in [0, items), spread over the workers (worker is 0 for the
  /// calling thread), and returns when all are done. Items are handed out in blocks of `grain`.
  void run(std::size_t items, const std::function<void(std::size_t item, unsigned worker)>& task,
           std::size_t grain = 8);

 private:
  void work(unsigned worker);

  unsigned threads_;
  std::vector<std::thread> workers_;
  std::barrier<> start_;
  std::barrier<> done_;
  const std::function<void(std::size_t, unsigned)>* task_ = nullptr;
  std::size_t items_ = 0;
  std::size_t grain_ = 1;
  std::atomic<std::size_t> next_{0};
  bool stop_ = false;
};

}  // namespace interrap::reactor
