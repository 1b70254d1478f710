#pragma once
// A fixed set of worker threads that run one phase of a time step over all agents. Which worker runs
// which agent varies from run to run; what an agent computes does not depend on it (each reads only the
// previous phase's messages and writes only its own slots), so results are the same for any number of
// threads.
//
// The caller never waits for a worker to wake: it opens the phase, starts on the items itself, and at
// the end waits only for the workers that took items. On a shared machine a sleeping worker can take
// a millisecond to be scheduled; a pool whose phases begin and end at a barrier of all its threads pays
// that twice a phase, and hundreds of phases a run made two threads slower than one (bench/mapf).

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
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
  /// calling thread), and returns when all are done. Items are handed out in blocks of `grain`; a phase
  /// of one block runs on the calling thread alone. Each worker takes the blocks of its own share first
  /// (worker w of T: the items from w * items / T on), then helps with the others' shares: an item runs
  /// on the same worker phase after phase while the workers keep up, so that what the item's task
  /// touches stays in that core's caches (an agent whose state moved between the cores at every time
  /// step made two threads slower than one, bench/mapf's BM_BbcCycles).
  void run(std::size_t items, const std::function<void(std::size_t item, unsigned worker)>& task,
           std::size_t grain = 8);

  /// Hands `task` to the last worker, which runs it beside the phases the caller runs meanwhile and then
  /// joins them; needs threads() >= 2, and one task at a time. The task must not use this pool.
  void start_beside(std::function<void()> task);
  /// Waits until the task of start_beside has ended (at once when none was started).
  void wait_beside();

 private:
  void work(unsigned worker);
  void take_blocks(unsigned worker);

  unsigned threads_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<std::uint64_t> phase_{0};  ///< phases opened so far (workers wait for a new one)
  std::atomic<bool> open_{false};        ///< items of the current phase may still be taken
  std::atomic<unsigned> busy_{0};        ///< workers inside the current phase
  std::atomic<unsigned> sleepers_{0};    ///< workers waiting on wake_ (or about to)
  std::atomic<bool> stop_{false};
  std::function<void()> beside_;
  std::atomic<bool> beside_pending_{false};  ///< beside_ handed over, not yet begun
  std::atomic<bool> beside_done_{true};
  const std::function<void(std::size_t, unsigned)>* task_ = nullptr;
  std::size_t grain_ = 1;
  /// One share of the items per worker: [next, end), next taken a block at a time. A line each, so that
  /// workers taking from their own shares do not write one line.
  struct alignas(64) Share {
    std::atomic<std::size_t> next{0};
    std::size_t end = 0;
  };
  std::vector<Share> shares_;
};

}  // namespace interrap::reactor
