#pragma once
/// \file error.hpp
/// The one exception type geomhair throws for bad input and failed operations.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace geomhair {

/// An error that says what went wrong and where.
///
/// `what()` is "where: message" (or just "message" when there is no location), ready to be
/// printed as one line. `where` names the file and, when known, the line or byte offset,
/// the tensor, the element or the parameter that caused it.
class error : public std::runtime_error {
 public:
  explicit error(std::string message, std::string where = {})
      : std::runtime_error(where.empty() ? message : where + ": " + message),
        message_(std::move(message)),
        where_(std::move(where)) {}

  /// The message without its location.
  const std::string& message() const noexcept { return message_; }
  /// The location ("file", "file:line", "file@byte 1234", "tensor x", ...); may be empty.
  const std::string& where() const noexcept { return where_; }

  /// "path:line".
  static std::string at_line(const std::string& path, std::uint64_t line) { return path + ":" + std::to_string(line); }
  /// "path (byte offset N)".
  static std::string at_offset(const std::string& path, std::uint64_t offset) {
    return path + " (byte offset " + std::to_string(offset) + ")";
  }

 private:
  std::string message_;
  std::string where_;
};

}  // namespace geomhair
