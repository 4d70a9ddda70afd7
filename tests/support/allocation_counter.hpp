// Counts every heap allocation in a test binary that links allocation_counter.cpp (malloc,
// calloc, realloc, the aligned allocators and operator new, from ulna or any library it calls), so
// a test can prove that a real-time call allocates nothing.
#pragma once

namespace ulna::test {

/// Number of allocations since the program started.
long allocations() noexcept;
/// Whether malloc and its kin are counted (false under ASan or TSan, which own malloc: there
/// only operator new is).
bool malloc_hooked() noexcept;
/// ... by this thread only (a real-time call beside a thread that may allocate).
long thread_allocations() noexcept;

/// Counts allocations in a scope: `AllocationScope s; call(); EXPECT_EQ(s.count(), 0);`
class AllocationScope {
 public:
  AllocationScope() noexcept : start_(allocations()) {}
  long count() const noexcept { return allocations() - start_; }

 private:
  long start_;
};

}  // namespace ulna::test
