// Counts heap allocations in tests, to prove that real-time code paths (QP Solve, RTI Prepare /
// Feedback) never allocate (STYLE.md item 3; Drake's LimitMalloc, Pinocchio's EIGEN_RUNTIME_NO_MALLOC).
//
// Linking the static library cms_test_alloc into a test executable replaces the global operator new /
// delete (every form: plain, array, nothrow, aligned, sized) with versions that count. On glibc it also
// interposes malloc / calloc / realloc / posix_memalign / aligned_alloc / memalign, so that allocations
// that bypass operator new (Eigen's aligned_malloc, C libraries) are counted too; operator new then
// calls malloc and is counted once.
//
// Counting is per thread: a guard sees only the allocations of the thread that created it.
//
//   #include "tests/common/allocation_counter.h"
//   cms::testing::AllocationGuard guard;   // starts counting here
//   solver.Solve(qp, &solution);
//   EXPECT_EQ(guard.allocations(), 0) << guard.Report();
//
// Or in one line: EXPECT_EQ(cms::testing::CountAllocations([&] { solver.Solve(qp, &solution); }), 0);
#pragma once

#include <cstdint>
#include <string>

namespace cms::testing {

// Allocations (calls to malloc-family functions or operator new) made by this thread since start.
std::int64_t ThreadAllocationCount();
// Deallocations (free / operator delete of a non-null pointer) made by this thread since start.
std::int64_t ThreadDeallocationCount();
// Bytes requested by this thread's allocations since start.
std::int64_t ThreadAllocatedBytes();
// True if malloc itself is interposed (glibc); false if only operator new is counted.
bool MallocIsCounted();

// Counts this thread's allocations between construction and the call of allocations().
class AllocationGuard {
 public:
  AllocationGuard();
  AllocationGuard(const AllocationGuard&) = delete;
  AllocationGuard& operator=(const AllocationGuard&) = delete;

  std::int64_t allocations() const;
  std::int64_t deallocations() const;
  std::int64_t bytes() const;
  // Restarts counting from now.
  void Reset();
  // "3 allocations (96 bytes), 2 deallocations" (allocates; call it only after counting).
  std::string Report() const;

 private:
  std::int64_t allocations_at_start_;
  std::int64_t deallocations_at_start_;
  std::int64_t bytes_at_start_;
};

// Number of allocations made by this thread while running f().
template <typename F>
std::int64_t CountAllocations(F&& f) {
  AllocationGuard guard;
  f();
  return guard.allocations();
}

}  // namespace cms::testing
