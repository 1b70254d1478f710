#pragma once
// The warehouse's name for the toolkit's worker pool, which moved to reactor/worker_pool.h so that the
// dock simulation's synchronous step (domains/simulation.h, RunOptions::agent_threads) shares it.

#include "reactor/worker_pool.h"

namespace interrap::warehouse {

using reactor::WorkerPool;

}  // namespace interrap::warehouse
