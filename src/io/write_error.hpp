// src/io/write_error.hpp (internal): how the writers report a failed fwrite/fflush.
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "accelid/io/csv_writer.hpp"

namespace accelid::detail {

/// Throws BrokenPipe for EPIPE (the reader went away: the CLI ends quietly), else WriteError with the
/// system's error. Reads errno first, before anything can change it.
[[noreturn]] inline void raise_write_error(std::FILE* out) {
  const int error = errno;
  std::clearerr(out);
  if (error == EPIPE) throw BrokenPipe();
  throw WriteError(out, error);
}

}  // namespace accelid::detail
