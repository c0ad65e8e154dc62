// The worker pool: every worker runs once on its own thread, the first exception stops the
// others and reaches the caller after all have returned, and jobs < 1 is refused.
#include "replanbench/ablate/workers.h"

#include <gtest/gtest.h>

#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "replanbench/common/error.h"

namespace replanbench::ablate {
namespace {

TEST(WorkersTest, EveryWorkerRunsOnItsOwnThread) {
  std::mutex mu;
  std::set<int> workers;
  std::set<std::thread::id> threads;
  std::atomic<bool> failed{false};
  RunWorkers(
      4,
      [&](int w) {
        std::lock_guard<std::mutex> lock(mu);
        workers.insert(w);
        threads.insert(std::this_thread::get_id());
      },
      failed);
  EXPECT_EQ(workers, (std::set<int>{0, 1, 2, 3}));
  EXPECT_EQ(threads.size(), 4u);
  EXPECT_EQ(threads.count(std::this_thread::get_id()), 1u);  // worker 0 is the caller
  EXPECT_FALSE(failed.load());
}

TEST(WorkersTest, TheFirstExceptionStopsTheOthersAndIsRethrown) {
  std::atomic<bool> failed{false};
  std::atomic<int> finished{0};
  auto work = [&](int w) {
    if (w == 1) throw InputError("worker 1 failed");
    // the others take items until they see the failure
    while (!failed.load()) std::this_thread::yield();
    ++finished;
  };
  try {
    RunWorkers(3, work, failed);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "worker 1 failed");
  }
  EXPECT_TRUE(failed.load());
  EXPECT_EQ(finished.load(), 2);  // both others stopped and returned before the rethrow
}

TEST(WorkersTest, JobsBelowOneAreRefused) {
  std::atomic<bool> failed{false};
  EXPECT_THROW(RunWorkers(
                   0, [](int) {}, failed),
               InputError);
}

}  // namespace
}  // namespace replanbench::ablate
