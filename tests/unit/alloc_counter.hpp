// Counts global operator new calls so tests can assert that a real-time
// path allocates nothing. Include in exactly one translation unit per test
// executable.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace teleop::test {
inline std::atomic<long> g_allocations{0};

// Allocations made while `fn` runs.
template <typename Fn>
long allocations_during(Fn&& fn) {
  const long before = g_allocations.load();
  fn();
  return g_allocations.load() - before;
}
}  // namespace teleop::test

void* operator new(std::size_t size) {
  teleop::test::g_allocations.fetch_add(1);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  teleop::test::g_allocations.fetch_add(1);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
// Out of line: GCC 12 inlining free() into a caller that got its pointer from
// operator new warns of a mismatched pair (-Wmismatched-new-delete).
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
