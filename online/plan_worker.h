// A persistent worker thread for one job of the real-time cycle: the control cycle's second plan is
// prepared on it while the cycle's own thread prepares the plan (docs/online.md, "Two plans").
//
// The job is fixed at construction (which allocates: the thread, the callable). Start() hands it to
// the worker, WaitUntil() waits for it with a deadline; neither allocates (a mutex and two condition
// variables: futexes). One job at a time: Start() requires the worker to be idle. The destructor waits
// for a running job and joins the thread.
//
// Start() keeps the worker off the CPU the caller runs on (its affinity: the caller's CPUs but that one,
// set again only when the caller has moved), unless EnterRealtime() pinned it. Left to the scheduler, a
// woken worker may be queued on its waker's CPU although another one is idle (wake-affine placement;
// seen on a 2-CPU virtual machine that reports no cache topology to its kernel), and then it either
// shares that CPU with the cycle's preparation or waits for the cycle's spin to end: two plans took the
// time of both plans one after the other, and more (docs/online.md, "Two plans").
#pragma once

#include <chrono>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace cms {

class PlanWorker {
 public:
  using Clock = std::chrono::steady_clock;

  explicit PlanWorker(std::function<void()> job);
  ~PlanWorker();
  PlanWorker(const PlanWorker&) = delete;
  PlanWorker& operator=(const PlanWorker&) = delete;

  // Runs the job once on the worker, off the caller's CPU if the caller may run on another one. Throws
  // std::logic_error if a job is still running (a programming error: check busy() first).
  void Start();
  // Waits until the job has finished or the deadline has passed; true if it has finished (the worker is
  // then idle). An exception the job threw is rethrown here.
  bool WaitUntil(Clock::time_point deadline);
  // Waits without a deadline (outside the cycle: restart, destruction).
  void Wait();
  // A job started and not yet waited for to its end.
  bool busy() const;

  // SCHED_FIFO at `priority` and the CPU `cpu` for the worker's thread; each failure is a warning in
  // the returned report ("SCHED_FIFO 80; CPU 0" or why not), and the worker goes on without it.
  std::string EnterRealtime(int priority, int cpu);

  // Tests: a function returning the calling thread's allocation count (tests/common/allocation_counter.h);
  // job_allocations() is then the allocations the worker's thread made in all jobs started after it was
  // set. Set it while the worker is idle.
  void set_allocation_counter(std::int64_t (*count)()) { allocation_count_ = count; }
  std::int64_t job_allocations() const;

 private:
  void Loop();
  void KeepOffCallersCpu();

  std::function<void()> job_;
  mutable std::mutex mutex_;
  std::condition_variable started_;
  std::condition_variable finished_;
  bool pending_ = false;  // Start() called, job not finished
  std::atomic<bool> running_{false};  // pending_, readable without the mutex (WaitUntil's spin)
  bool stop_ = false;
  bool pinned_ = false;     // EnterRealtime set the worker's CPU
  int excluded_cpu_ = -1;   // the CPU the worker's affinity leaves out (the caller's at the last Start)
  std::exception_ptr error_;
  std::int64_t (*allocation_count_)() = nullptr;
  std::int64_t job_allocations_ = 0;
  std::thread thread_;  // last: started once the members above exist
};

}  // namespace cms
