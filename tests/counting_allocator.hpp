// tests/counting_allocator.hpp: allocation counters for the tests that check a real-time call allocates nothing
// (the compensator's tick, the ProMP conditioning, the link's per-packet calls, the controller's step). A test
// executable gets them by linking prescient_test_alloc (tests/support/counting_allocator.cpp), which replaces every
// global operator new/delete of the executable by a counting one and, on glibc outside the sanitizer builds,
// interposes malloc, calloc, realloc and the aligned allocators too (Eigen's heap goes through std::malloc; under
// AddressSanitizer, which owns malloc, only operator new is counted). To find an allocation, run one test under
// gdb with PRESCIENT_TRAP_ALLOCATION=1: the first counted allocation inside an AllocationCount traps.
#pragma once

namespace prescient::tests {

long new_calls();     // global operator new calls so far, every variant
long malloc_calls();  // malloc and friends so far (0 when !counts_malloc())
bool counts_malloc();

// keeps the compiler from eliding the allocations of a counter's self-check
void sink(const void* p);

// the allocations while alive (or until stop); traps at the first one when PRESCIENT_TRAP_ALLOCATION is set
class AllocationCount {
 public:
  AllocationCount();
  ~AllocationCount();
  AllocationCount(const AllocationCount&) = delete;
  AllocationCount& operator=(const AllocationCount&) = delete;
  long news() const { return new_calls() - new0_; }
  long mallocs() const { return malloc_calls() - malloc0_; }
  void stop();  // no more trapping (the counts go on)

 private:
  long new0_ = 0, malloc0_ = 0;
};

}  // namespace prescient::tests
