// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file detail/read_bounded.hpp
/// Reads a whole stream into memory, at most limits::max_file_bytes of it: every file the library
/// and its tools read (path CSV, QPS, scenario JSON) goes through here, so that a device or a pipe
/// that never ends (/dev/zero) stops at the limit with an error instead of filling the memory.

#include <pathmpc/detail/validate.hpp>
#include <pathmpc/limits.hpp>

#include <cstddef>
#include <cstdint>
#include <istream>
#include <stdexcept>
#include <string>

namespace pathmpc {
namespace detail {

/// The text of `in` up to its end. `source` names it in the messages.
/// @throws std::runtime_error "<source>: larger than N bytes (the limit of files read, 64 MiB)"
///   when more than max_bytes can be read (no more than max_bytes + 1 bytes are read), or
///   "<source>: read error".
inline std::string read_bounded(std::istream& in, const std::string& source,
                                std::uint64_t max_bytes = limits::max_file_bytes) {
  std::string text;
  char buffer[1 << 16];
  while (in) {
    const std::uint64_t room = max_bytes - text.size() + 1;  // one byte more detects the excess
    const std::streamsize want =
        static_cast<std::streamsize>(room < sizeof buffer ? room : sizeof buffer);
    in.read(buffer, want);
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes)
      throw std::runtime_error(source + ": larger than " + format_number(double(max_bytes)) +
                               " bytes (the limit of files read, limits::max_file_bytes)");
  }
  if (in.bad()) throw std::runtime_error(source + ": read error");
  return text;
}

}  // namespace detail
}  // namespace pathmpc
