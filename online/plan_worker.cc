#include "online/plan_worker.h"

#include <pthread.h>
#include <sched.h>

#include <cstring>
#include <stdexcept>
#include <utility>

namespace cms {
namespace {

// The processor's hint for a spin-wait loop (less power, the sibling hardware thread goes first).
inline void CpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__) || defined(__arm__)
  asm volatile("yield");
#endif
}

}  // namespace

PlanWorker::PlanWorker(std::function<void()> job) : job_(std::move(job)), thread_([this] { Loop(); }) {}

PlanWorker::~PlanWorker() {
  {
    std::unique_lock<std::mutex> lock(mutex_);
    finished_.wait(lock, [this] { return !pending_; });
    stop_ = true;
  }
  started_.notify_one();
  thread_.join();
}

void PlanWorker::Start() {
  if (!pinned_) KeepOffCallersCpu();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_) throw std::logic_error("PlanWorker::Start: the previous job is still running");
    pending_ = true;
    running_.store(true, std::memory_order_release);
  }
  started_.notify_one();
}

bool PlanWorker::WaitUntil(Clock::time_point deadline) {
  std::exception_ptr error;
  // The caller has nothing else to do until the deadline: spin (a sleeping thread's wake-up is slow on a
  // virtual machine), then take the mutex to see the job's end.
  while (running_.load(std::memory_order_acquire) && Clock::now() < deadline) {
    CpuRelax();
  }
  {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!finished_.wait_until(lock, deadline, [this] { return !pending_; })) return false;
    std::swap(error, error_);
  }
  if (error) std::rethrow_exception(error);
  return true;
}

void PlanWorker::Wait() {
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    finished_.wait(lock, [this] { return !pending_; });
    std::swap(error, error_);
  }
  if (error) std::rethrow_exception(error);
}

bool PlanWorker::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_;
}

std::int64_t PlanWorker::job_allocations() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return job_allocations_;
}

// No system call while the caller stays on its CPU (sched_getcpu reads it from the vDSO or rseq where
// the kernel provides them), two when it has moved since the last Start(); no allocation.
void PlanWorker::KeepOffCallersCpu() {
  const int cpu = ::sched_getcpu();
  if (cpu < 0 || cpu == excluded_cpu_) return;
  cpu_set_t set;
  if (::sched_getaffinity(0, sizeof(set), &set) != 0) return;
  CPU_CLR(cpu, &set);
  if (CPU_COUNT(&set) == 0) return;  // the caller may only run on one CPU: the worker shares it
  if (::pthread_setaffinity_np(thread_.native_handle(), sizeof(set), &set) == 0) excluded_cpu_ = cpu;
}

std::string PlanWorker::EnterRealtime(int priority, int cpu) {
  sched_param sp{};
  sp.sched_priority = priority;
  const int rc = ::pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &sp);
  std::string report = rc == 0 ? "SCHED_FIFO " + std::to_string(priority)
                               : std::string("SCHED_FIFO not permitted (") + std::strerror(rc) + ")";
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  const int ra = ::pthread_setaffinity_np(thread_.native_handle(), sizeof(set), &set);
  if (ra == 0) pinned_ = true;
  report += ra == 0 ? "; CPU " + std::to_string(cpu)
                    : std::string("; CPU affinity not permitted (") + std::strerror(ra) + ")";
  return report;
}

void PlanWorker::Loop() {
  for (;;) {
    std::int64_t (*count)() = nullptr;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      started_.wait(lock, [this] { return pending_ || stop_; });
      if (stop_) return;
      count = allocation_count_;
    }
    const std::int64_t before = count ? count() : 0;
    std::exception_ptr error;
    try {
      job_();
    } catch (...) {
      error = std::current_exception();
    }
    const std::int64_t made = count ? count() - before : 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = error;
      job_allocations_ += made;
      pending_ = false;
      running_.store(false, std::memory_order_release);
    }
    finished_.notify_all();
  }
}

}  // namespace cms
