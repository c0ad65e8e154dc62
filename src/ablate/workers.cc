#include "replanbench/ablate/workers.h"

#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "replanbench/common/error.h"

namespace replanbench::ablate {

void RunWorkers(int jobs, const std::function<void(int worker)>& work, std::atomic<bool>& failed) {
  if (jobs < 1) throw InputError("--jobs: expected an integer >= 1, found " + std::to_string(jobs));
  std::mutex mu;
  std::exception_ptr failure;
  auto guarded = [&](int w) {
    try {
      work(w);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!failure) failure = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> threads;
  for (int w = 1; w < jobs; ++w) threads.emplace_back(guarded, w);
  guarded(0);
  for (std::thread& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace replanbench::ablate
