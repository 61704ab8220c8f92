#include "fd_io.hpp"

#include <cerrno>

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

namespace teleop::drive::example {

UniqueFd& UniqueFd::operator=(UniqueFd&& other) noexcept {
  if (this != &other) reset(other.release());
  return *this;
}

int UniqueFd::release() noexcept {
  const int fd = fd_;
  fd_ = -1;
  return fd;
}

void UniqueFd::reset(int fd) noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

bool set_nonblocking(int fd) noexcept {
  const int flags = ::fcntl(fd, F_GETFL);
  return flags >= 0 && ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) == 0;
}

bool is_socket(int fd) noexcept {
  struct stat st {};
  return ::fstat(fd, &st) == 0 && S_ISSOCK(st.st_mode);
}

bool send_all(int fd, bool socket, const std::uint8_t* bytes, std::size_t n) noexcept {
  ssize_t sent;
  do {
    sent = socket ? ::send(fd, bytes, n, MSG_NOSIGNAL) : ::write(fd, bytes, n);
  } while (sent < 0 && errno == EINTR);
  return sent >= 0 && static_cast<std::size_t>(sent) == n;
}

long drain(int fd) noexcept {
  long total = 0;
  std::uint8_t scratch[64];
  for (;;) {
    const ssize_t got = ::read(fd, scratch, sizeof scratch);
    if (got > 0) {
      total += got;
      continue;
    }
    if (got < 0 && errno == EINTR) continue;
    if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return total;
    return -1;  // end of file or a read error
  }
}

}  // namespace teleop::drive::example
