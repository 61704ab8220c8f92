// File-descriptor helpers the example drive and its simulated device share:
// an owning handle, and non-blocking byte transfers that never raise SIGPIPE
// and never allocate.
#pragma once

#include <cstddef>
#include <cstdint>

namespace teleop::drive::example {

// Owns a file descriptor (−1: none) and closes it once.
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) noexcept : fd_(fd) {}
  UniqueFd(UniqueFd&& other) noexcept : fd_(other.release()) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept;
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  ~UniqueFd() { reset(); }

  int get() const noexcept { return fd_; }
  explicit operator bool() const noexcept { return fd_ >= 0; }
  int release() noexcept;
  void reset(int fd = -1) noexcept;

 private:
  int fd_ = -1;
};

// Makes `fd` non-blocking; false (errno set) when fcntl fails.
bool set_nonblocking(int fd) noexcept;

// Whether `fd` is a socket (a socketpair end) rather than a tty or pipe.
bool is_socket(int fd) noexcept;

// Writes all `n` bytes or reports false: a partial write, EAGAIN, or the peer
// gone (EPIPE, without a signal on a socket). Does not wait.
bool send_all(int fd, bool socket, const std::uint8_t* bytes, std::size_t n) noexcept;

// Discards every byte already waiting on the non-blocking `fd`; returns how
// many (−1 on a read error or end of file).
long drain(int fd) noexcept;

}  // namespace teleop::drive::example
