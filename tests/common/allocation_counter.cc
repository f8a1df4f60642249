#include "tests/common/allocation_counter.h"

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define CMS_INTERPOSE_MALLOC 1
#else
#define CMS_INTERPOSE_MALLOC 0
#endif

namespace {

// Plain thread_local integers: static TLS with constant initialisation, so touching them never
// allocates (which would recurse into malloc).
thread_local std::int64_t t_allocations = 0;
thread_local std::int64_t t_deallocations = 0;
thread_local std::int64_t t_bytes = 0;

inline void CountAllocation(std::size_t size) {
  ++t_allocations;
  t_bytes += static_cast<std::int64_t>(size);
}
inline void CountDeallocation(void* p) {
  if (p != nullptr) ++t_deallocations;
}

}  // namespace

#if CMS_INTERPOSE_MALLOC
// glibc's own entry points; defining malloc & co. in the executable interposes them for every
// library (the documented "replacing malloc" mechanism of glibc).
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);

void* malloc(std::size_t size) {
  CountAllocation(size);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  CountAllocation(n * size);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  CountAllocation(size);
  return __libc_realloc(p, size);
}
void free(void* p) {
  CountDeallocation(p);
  __libc_free(p);
}
void* memalign(std::size_t alignment, std::size_t size) {
  CountAllocation(size);
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  CountAllocation(size);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  CountAllocation(size);
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}  // extern "C"
#endif

namespace {

// operator new on top of malloc. With malloc interposed, malloc does the counting.
void* CountedNew(std::size_t size) {
  if (size == 0) size = 1;
#if !CMS_INTERPOSE_MALLOC
  CountAllocation(size);
#endif
  for (;;) {
    if (void* p = std::malloc(size)) return p;
    std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw std::bad_alloc();
    handler();
  }
}
void* CountedAlignedNew(std::size_t size, std::align_val_t alignment) {
  if (size == 0) size = 1;
  std::size_t a = static_cast<std::size_t>(alignment);
  if (a < sizeof(void*)) a = sizeof(void*);
#if !CMS_INTERPOSE_MALLOC
  CountAllocation(size);
#endif
  for (;;) {
    void* p = nullptr;
    if (posix_memalign(&p, a, size) == 0 && p != nullptr) return p;
    std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw std::bad_alloc();
    handler();
  }
}
void CountedDelete(void* p) noexcept {
#if !CMS_INTERPOSE_MALLOC
  CountDeallocation(p);
#endif
  std::free(p);
}

}  // namespace

void* operator new(std::size_t size) { return CountedNew(size); }
void* operator new[](std::size_t size) { return CountedNew(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return CountedNew(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return CountedNew(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t size, std::align_val_t a) { return CountedAlignedNew(size, a); }
void* operator new[](std::size_t size, std::align_val_t a) { return CountedAlignedNew(size, a); }
void* operator new(std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return CountedAlignedNew(size, a);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return CountedAlignedNew(size, a);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { CountedDelete(p); }
void operator delete[](void* p) noexcept { CountedDelete(p); }
void operator delete(void* p, std::size_t) noexcept { CountedDelete(p); }
void operator delete[](void* p, std::size_t) noexcept { CountedDelete(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { CountedDelete(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { CountedDelete(p); }
void operator delete(void* p, std::align_val_t) noexcept { CountedDelete(p); }
void operator delete[](void* p, std::align_val_t) noexcept { CountedDelete(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { CountedDelete(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { CountedDelete(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { CountedDelete(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { CountedDelete(p); }

namespace cms::testing {

std::int64_t ThreadAllocationCount() { return t_allocations; }
std::int64_t ThreadDeallocationCount() { return t_deallocations; }
std::int64_t ThreadAllocatedBytes() { return t_bytes; }
bool MallocIsCounted() { return CMS_INTERPOSE_MALLOC != 0; }

AllocationGuard::AllocationGuard() { Reset(); }

void AllocationGuard::Reset() {
  allocations_at_start_ = t_allocations;
  deallocations_at_start_ = t_deallocations;
  bytes_at_start_ = t_bytes;
}
std::int64_t AllocationGuard::allocations() const { return t_allocations - allocations_at_start_; }
std::int64_t AllocationGuard::deallocations() const {
  return t_deallocations - deallocations_at_start_;
}
std::int64_t AllocationGuard::bytes() const { return t_bytes - bytes_at_start_; }

std::string AllocationGuard::Report() const {
  const std::int64_t a = allocations(), d = deallocations(), b = bytes();
  return std::to_string(a) + " allocations (" + std::to_string(b) + " bytes), " +
         std::to_string(d) + " deallocations";
}

}  // namespace cms::testing
