// Counts both allocators, operator new (alloc_counter.hpp) and the C one
// (c_alloc_counter.hpp, which MuJoCo allocates with), for the MuJoCo
// plants' real-time tests. Include in exactly one translation unit per test
// executable, instead of the two.
#pragma once

#include "alloc_counter.hpp"
#include "c_alloc_counter.hpp"

namespace teleop::test {

// C-allocator and operator new calls made while `fn` runs on this thread.
template <typename Fn>
long all_allocations_during(Fn&& fn) {
  long news = 0;
  const long c = c_allocations_during([&] { news = allocations_during(fn); });
  return news + c;
}

}  // namespace teleop::test
