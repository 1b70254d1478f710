#include "reactor/worker_pool.h"

#include <algorithm>
#include <chrono>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace interrap::reactor {

namespace {

void relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

// kWorkerSpin: how long a worker waits awake for the next phase before it sleeps; kCallerSpin: how
// long the caller waits awake for the workers on their last blocks (a block is some microseconds).
// The phases of a time step come some microseconds apart (the caller's own serial work between them),
// and a worker asleep joins a phase some tens of microseconds late (the wake-up on a VM), by when the
// caller has taken most blocks itself: with a 5 us spin the workers of a 100-agent warehouse run slept
// before nearly every step, and a second thread made its execution 15 - 40 % slower. 50 us covers the
// gaps of the fleets measured (bench/mapf/README.md). On a loaded machine spinning costs more: a worker
// that spun away its share is preempted sooner, and one preempted on a block holds the caller up for a
// scheduling period (at 200 agents a spin of 20 us made two threads 16 - 45 % slower than one there).
constexpr auto kWorkerSpin = std::chrono::microseconds(50);
constexpr auto kCallerSpin = std::chrono::microseconds(20);

// Spins until `done()` or `spin` has passed; true when done.
template <typename Done>
bool spin_until(std::chrono::microseconds spin, Done done) {
  const auto deadline = std::chrono::steady_clock::now() + spin;
  while (true) {
    for (int k = 0; k < 16; ++k) {
      if (done()) return true;
      relax();
    }
    if (std::chrono::steady_clock::now() >= deadline) return done();
  }
}

}  // namespace

WorkerPool::WorkerPool(unsigned threads) : threads_(std::max(1u, threads)), shares_(threads_) {
  for (unsigned w = 1; w < threads_; ++w)
    workers_.emplace_back([this, w] { work(w); });
}

WorkerPool::~WorkerPool() {
  wait_beside();
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
  }
  wake_.notify_all();
  for (std::thread& t : workers_)
    t.join();
}

void WorkerPool::run(std::size_t items, const std::function<void(std::size_t, unsigned)>& task,
                     std::size_t grain) {
  grain = std::max<std::size_t>(1, grain);
  if (threads_ == 1 || items <= grain) {
    for (std::size_t i = 0; i < items; ++i)
      task(i, 0);
    return;
  }
  // No worker reads the fields now: the last phase closed with busy_ at 0, and a worker that enters
  // later reads them only once it sees open_.
  task_ = &task;
  grain_ = grain;
  for (unsigned w = 0; w < threads_; ++w) {
    shares_[w].next.store(items * w / threads_, std::memory_order_relaxed);
    shares_[w].end = items * (w + 1) / threads_;
  }
  open_.store(true);
  phase_.fetch_add(1);
  // Only a sleeping worker needs the lock and the system call; a spinning one sees the phase. A worker
  // counts itself a sleeper before it checks the phase under the lock, so one of the two sees the other.
  if (sleepers_.load() != 0) {
    { const std::lock_guard<std::mutex> lock(mutex_); }
    wake_.notify_all();
  }
  take_blocks(0);
  // Every item is taken: close the phase, then wait for the workers still on their blocks. A worker
  // that enters after the close sees it and leaves (busy_ before open_, both sequentially consistent).
  open_.store(false);
  // A short spin, then sleep: a worker that was preempted on its block needs a core, and the caller's
  // may be the only one free.
  spin_until(kCallerSpin, [&] { return busy_.load() == 0; });
  for (unsigned busy = busy_.load(); busy != 0; busy = busy_.load())
    busy_.wait(busy);
}

void WorkerPool::start_beside(std::function<void()> task) {
  wait_beside();
  beside_ = std::move(task);
  beside_done_.store(false);
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    beside_pending_.store(true);
  }
  wake_.notify_all();
}

void WorkerPool::wait_beside() {
  while (!beside_done_.load())
    beside_done_.wait(false);
}

void WorkerPool::take_blocks(unsigned worker) {
  for (unsigned k = 0; k < threads_; ++k) {
    Share& share = shares_[(worker + k) % threads_];
    while (true) {
      const std::size_t begin = share.next.fetch_add(grain_, std::memory_order_relaxed);
      if (begin >= share.end) break;
      const std::size_t end = std::min(share.end, begin + grain_);
      for (std::size_t i = begin; i < end; ++i)
        (*task_)(i, worker);
    }
  }
}

void WorkerPool::work(unsigned worker) {
  std::uint64_t seen = 0;
  const bool runs_beside = worker + 1 == threads_;
  auto beside = [&] { return runs_beside && beside_pending_.load(); };
  while (true) {
    if (beside()) {
      beside_pending_.store(false);
      beside_();
      beside_ = nullptr;
      beside_done_.store(true);
      beside_done_.notify_all();
      continue;
    }
    spin_until(kWorkerSpin,
               [&] { return phase_.load() != seen || stop_.load(std::memory_order_relaxed) || beside(); });
    std::uint64_t phase = phase_.load();
    if (phase == seen && !stop_.load() && !beside()) {
      sleepers_.fetch_add(1);
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_.load() || phase_.load() != seen || beside(); });
      }
      sleepers_.fetch_sub(1);
      phase = phase_.load();
    }
    if (stop_.load()) return;
    if (phase == seen) continue;  // woken for the task beside
    seen = phase;
    busy_.fetch_add(1);
    if (open_.load()) take_blocks(worker);
    if (busy_.fetch_sub(1) == 1) busy_.notify_all();
  }
}

}  // namespace interrap::reactor
