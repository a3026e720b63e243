#include "accelid/formats/input_stream.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <csignal>

#include <cerrno>
#include <cstring>
#include <utility>

#include "accelid/formats/output_file.hpp"

namespace accelid {
namespace {

constexpr std::size_t kReadSize = 1 << 16;

int open_for_reading(const std::string& path) {
  if (path == "-") return STDIN_FILENO;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw FileAccessError("cannot read '" + path + "': " + std::strerror(errno));
  return fd;
}

}  // namespace

FdInputBuffer::FdInputBuffer(int fd, bool owned, std::string name, std::function<bool()> stop)
    : fd_(fd), owned_(owned), name_(std::move(name)), stop_(std::move(stop)), buffer_(kReadSize) {
  setg(buffer_.data(), buffer_.data(), buffer_.data());
}

FdInputBuffer::~FdInputBuffer() {
  if (owned_) ::close(fd_);
}

FdInputBuffer::int_type FdInputBuffer::underflow() {
  if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
  while (true) {
    if (stop_ && stop_()) return traits_type::eof();
    // Wait for data with SIGINT unblocked (a command line that stops on SIGINT blocks it everywhere else), atomically, so a
    // SIGINT that arrived before the wait is not missed: ppoll returns EINTR and the loop asks stop().
    sigset_t wait_mask;
    sigprocmask(SIG_BLOCK, nullptr, &wait_mask);
    sigdelset(&wait_mask, SIGINT);
    pollfd ready{.fd = fd_, .events = POLLIN, .revents = 0};
    if (::ppoll(&ready, 1, nullptr, &wait_mask) < 0) {
      if (errno == EINTR) continue;
      throw FileAccessError("cannot read '" + name_ + "': " + std::strerror(errno));
    }
    const ssize_t n = ::read(fd_, buffer_.data(), buffer_.size());
    if (n > 0) {
      setg(buffer_.data(), buffer_.data(), buffer_.data() + n);
      return traits_type::to_int_type(*gptr());
    }
    if (n == 0) return traits_type::eof();
    if (errno != EINTR) throw FileAccessError("cannot read '" + name_ + "': " + std::strerror(errno));
    // EINTR (another signal): read again.
  }
}

InputFile::InputFile(const std::string& path, std::function<bool()> stop)
    : name_(path == "-" ? "<stdin>" : path),
      buffer_(open_for_reading(path), path != "-", path, std::move(stop)),
      stream_(&buffer_) {}

}  // namespace accelid
