// The one worker pool of the ablation driver and `run --jobs`: `jobs` threads run the same work
// function, and an exception in one stops the others and reaches the caller.
//
// Threads: `work` runs concurrently on `jobs` threads (worker 0 on the calling thread); what it
// shares it must lock. Errors: the first exception a worker throws is rethrown after every
// worker has returned; an InputError for jobs < 1.
#pragma once

#include <atomic>
#include <functional>

namespace replanbench::ablate {

// Runs work(w) for w = 0 .. jobs-1, each on its own thread, and waits for all. When one throws,
// `failed` is set (the others poll it to stop after their current item) and its exception is
// rethrown once all have returned.
void RunWorkers(int jobs, const std::function<void(int worker)>& work, std::atomic<bool>& failed);

}  // namespace replanbench::ablate
