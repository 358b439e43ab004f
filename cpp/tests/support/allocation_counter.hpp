#pragma once
// Counts every heap allocation of the process. Linking this library replaces the C allocation
// functions (malloc, calloc, realloc, posix_memalign, aligned_alloc, memalign; glibc lets a program
// define them, forwarding to its __libc_* entry points) and the global operator new, so a window
// counts Eigen's aligned allocations, std::vector growth and std::string building alike, in the
// engine as the library compiled it. Eigen's own check (EIGEN_RUNTIME_NO_MALLOC) would need the
// engine compiled again with the check in; this sees the library's real code.
//
// Under AddressSanitizer (which owns malloc) only operator new is counted: see malloc_is_counted().

namespace finger_lq::test {

//! Heap allocations since the start of the process.
long allocation_count();

//! Whether allocation_count() includes the C allocation functions (false under AddressSanitizer).
bool malloc_is_counted();

//! Counts the allocations made while it lives: `AllocationWindow w; ...; CHECK(w.made() == 0);`.
class AllocationWindow {
 public:
  AllocationWindow() : start_(allocation_count()) {}
  long made() const { return allocation_count() - start_; }

 private:
  long start_;
};

}  // namespace finger_lq::test
