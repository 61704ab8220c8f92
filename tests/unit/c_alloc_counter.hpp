// Counts the C allocator's calls made on the counting thread, for code that
// allocates with malloc or posix_memalign rather than operator new (Cyclone
// DDS, MuJoCo). glibc exports __libc_*, so these definitions interpose the
// allocator for the whole executable; other threads allocate as they please
// and are not counted. Include in exactly one translation unit per test
// executable.
#pragma once

#include <cerrno>
#include <cstddef>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace teleop::test {
inline thread_local bool c_counting = false;
inline thread_local long c_allocations = 0;

// C allocator calls made on this thread while `fn` runs.
template <typename Fn>
long c_allocations_during(Fn&& fn) {
  c_allocations = 0;
  c_counting = true;
  fn();
  c_counting = false;
  return c_allocations;
}
}  // namespace teleop::test

extern "C" void* malloc(std::size_t n) noexcept {
  if (teleop::test::c_counting) ++teleop::test::c_allocations;
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t m) noexcept {
  if (teleop::test::c_counting) ++teleop::test::c_allocations;
  return __libc_calloc(n, m);
}
extern "C" void* realloc(void* p, std::size_t n) noexcept {
  if (teleop::test::c_counting) ++teleop::test::c_allocations;
  return __libc_realloc(p, n);
}
extern "C" int posix_memalign(void** p, std::size_t alignment, std::size_t n) noexcept {
  if (teleop::test::c_counting) ++teleop::test::c_allocations;
  void* q = __libc_memalign(alignment, n);
  if (q == nullptr) return ENOMEM;
  *p = q;
  return 0;
}
extern "C" void* aligned_alloc(std::size_t alignment, std::size_t n) noexcept {
  if (teleop::test::c_counting) ++teleop::test::c_allocations;
  return __libc_memalign(alignment, n);
}
extern "C" void free(void* p) noexcept { __libc_free(p); }
