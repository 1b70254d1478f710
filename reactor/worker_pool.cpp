#include "reactor/worker_pool.h"

#include <algorithm>

namespace interrap::reactor {

WorkerPool::WorkerPool(unsigned threads)
    : threads_(std::max(1u, threads)),
      start_(static_cast<std::ptrdiff_t>(threads_)),
      done_(static_cast<std::ptrdiff_t>(threads_)) {
  for (unsigned w = 1; w < threads_; ++w)
    workers_.emplace_back([this, w] { work(w); });
}

WorkerPool::~WorkerPool() {
  stop_ = true;
  if (!workers_.empty()) start_.arrive_and_wait();
  for (std::thread& t : workers_)
    t.join();
}

void WorkerPool::run(std::size_t items, const std::function<void(std::size_t, unsigned)>& task,
                     std::size_t grain) {
  if (threads_ == 1 || items <= 1) {
    for (std::size_t i = 0; i < items; ++i)
      task(i, 0);
    return;
  }
  task_ = &task;
  items_ = items;
  grain_ = std::max<std::size_t>(1, grain);
  next_.store(0, std::memory_order_relaxed);
  start_.arrive_and_wait();
  work(0);
}

void WorkerPool::work(unsigned worker) {
  while (true) {
    if (worker != 0) {
      start_.arrive_and_wait();
      if (stop_) return;
    }
    while (true) {
      const std::size_t begin = next_.fetch_add(grain_, std::memory_order_relaxed);
      if (begin >= items_) break;
      const std::size_t end = std::min(items_, begin + grain_);
      for (std::size_t i = begin; i < end; ++i)
        (*task_)(i, worker);
    }
    done_.arrive_and_wait();
    if (worker == 0) return;
  }
}

}  // namespace interrap::reactor
