// The worker thread of two plans (online/plan_worker.h): one job at a time, the deadline of its wait,
// the job's exception at the wait, no allocation in Start() and WaitUntil(), and the job off the
// caller's CPU.
#include "online/plan_worker.h"

#include <gtest/gtest.h>

#include <sched.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "tests/common/allocation_counter.h"

namespace cms {
namespace {

using Clock = PlanWorker::Clock;

constexpr auto kLongWait = std::chrono::seconds(10);  // no job of these tests comes near it

TEST(PlanWorker, RunsTheJobOnceForEveryStartOnAnotherThread) {
  std::atomic<int> runs{0};
  std::thread::id job_thread;
  PlanWorker worker([&] {
    job_thread = std::this_thread::get_id();
    ++runs;
  });
  EXPECT_FALSE(worker.busy());
  for (int i = 1; i <= 100; ++i) {
    worker.Start();
    ASSERT_TRUE(worker.WaitUntil(Clock::now() + kLongWait));
    EXPECT_EQ(runs.load(), i);
    EXPECT_FALSE(worker.busy());
  }
  EXPECT_NE(job_thread, std::this_thread::get_id());
}

TEST(PlanWorker, AWaitEndsAtItsDeadlineAndTheJobRunsOn) {
  std::atomic<bool> release{false};
  PlanWorker worker([&] {
    const auto give_up = Clock::now() + kLongWait;
    while (!release.load() && Clock::now() < give_up) std::this_thread::yield();
  });
  worker.Start();
  const auto start = Clock::now();
  EXPECT_FALSE(worker.WaitUntil(start + std::chrono::milliseconds(5)));
  EXPECT_GE(Clock::now() - start, std::chrono::milliseconds(5));
  EXPECT_LT(Clock::now() - start, std::chrono::seconds(1));
  EXPECT_TRUE(worker.busy());
  EXPECT_THROW(worker.Start(), std::logic_error);  // one job at a time
  release = true;
  EXPECT_TRUE(worker.WaitUntil(Clock::now() + kLongWait));
  EXPECT_FALSE(worker.busy());
}

TEST(PlanWorker, TheJobsExceptionIsRethrownAtTheWaitAndTheWorkerGoesOn) {
  bool fail = true;
  int runs = 0;
  PlanWorker worker([&] {
    ++runs;
    if (fail) throw std::runtime_error("job failed");
  });
  worker.Start();
  EXPECT_THROW(worker.Wait(), std::runtime_error);
  fail = false;  // the worker is idle: no race
  worker.Start();
  EXPECT_NO_THROW(worker.Wait());
  EXPECT_EQ(runs, 2);
}

TEST(PlanWorker, StartAndWaitNeverAllocateOnEitherThread) {
  int runs = 0;
  PlanWorker worker([&] { ++runs; });
  worker.set_allocation_counter(&testing::ThreadAllocationCount);
  worker.Start();  // the first start (thread-local state of the worker's first job)
  worker.Wait();
  testing::AllocationGuard guard;
  for (int i = 0; i < 200; ++i) {
    worker.Start();
    ASSERT_TRUE(worker.WaitUntil(Clock::now() + kLongWait));
  }
  EXPECT_EQ(guard.allocations(), 0) << guard.Report();
  EXPECT_EQ(worker.job_allocations(), 0);
  EXPECT_EQ(runs, 201);
}

// The job runs off the CPU the caller was on at Start(), wherever the scheduler would have queued the
// woken worker (starts during which the caller moved are not judged; it rarely moves at all). Without
// the worker's affinity, about 65 of these 100 jobs ran on the caller's CPU on a 2-CPU virtual machine.
TEST(PlanWorker, TheJobRunsOffTheCallersCpu) {
  cpu_set_t all;
  ASSERT_EQ(::sched_getaffinity(0, sizeof(all), &all), 0);
  if (CPU_COUNT(&all) < 2) GTEST_SKIP() << "needs 2 CPUs; this process may run on " << CPU_COUNT(&all);
  // As in cycles of two plans: both threads work on after the start (1 ms each), then sleep.
  const auto work = [] {
    const auto until = Clock::now() + std::chrono::milliseconds(1);
    while (Clock::now() < until) {
    }
  };
  std::atomic<int> job_cpu{-1};
  PlanWorker worker([&] {
    work();
    job_cpu = ::sched_getcpu();
  });
  int judged = 0;
  for (int i = 0; i < 100; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(8));  // the rest of a 12 ms cycle
    const int before = ::sched_getcpu();
    worker.Start();
    work();
    const int after = ::sched_getcpu();
    ASSERT_TRUE(worker.WaitUntil(Clock::now() + kLongWait));
    if (before != after) continue;
    ++judged;
    EXPECT_NE(job_cpu.load(), before) << "start " << i;
  }
  EXPECT_GE(judged, 50);
}

TEST(PlanWorker, TheDestructorWaitsForARunningJob) {
  std::atomic<bool> done{false};
  {
    PlanWorker worker([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      done = true;
    });
    worker.Start();
  }
  EXPECT_TRUE(done.load());
}

}  // namespace
}  // namespace cms
