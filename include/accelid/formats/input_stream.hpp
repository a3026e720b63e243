// accelid/formats/input_stream.hpp: an input file or stdin, read with ::read() on the descriptor.
//
// Why not std::cin / std::ifstream: (1) libstdc++ retries a read() that a signal interrupted (EINTR), so a
// SIGINT while the program waits on a live stream would only take effect once more input arrives; here an
// interrupted read ends the stream when `stop()` says so, and `stop()` is also checked before every read, so
// a large file stops within one buffer. (2) Each underflow is one read() returning what is available, so a
// row from a pipe or a serial port reaches the parser as soon as it arrives (csv_reader.hpp takes what the
// stream holds instead of waiting for a full buffer).
#pragma once

#include <functional>
#include <istream>
#include <streambuf>
#include <string>
#include <vector>

namespace accelid {

class FdInputBuffer : public std::streambuf {
 public:
  /// Reads `fd`, closed at destruction if `owned`. `name` is used in I/O error messages (FileAccessError, output_file.hpp).
  FdInputBuffer(int fd, bool owned, std::string name, std::function<bool()> stop);
  ~FdInputBuffer() override;
  FdInputBuffer(const FdInputBuffer&) = delete;
  FdInputBuffer& operator=(const FdInputBuffer&) = delete;

 protected:
  int_type underflow() override;

 private:
  int fd_;
  bool owned_;
  std::string name_;
  std::function<bool()> stop_;
  std::vector<char> buffer_;
};

/// A file ('-' = stdin) opened for reading as a std::istream over FdInputBuffer, ending early once `stop()`
/// says so (the command line: SIGINT). Throws FileAccessError naming the path if it cannot be opened.
class InputFile {
 public:
  explicit InputFile(const std::string& path, std::function<bool()> stop = {});
  std::istream& stream() noexcept { return stream_; }
  /// "<stdin>" or the path, as error messages name the source.
  const std::string& name() const noexcept { return name_; }

 private:
  std::string name_;
  FdInputBuffer buffer_;
  std::istream stream_;
};

}  // namespace accelid
