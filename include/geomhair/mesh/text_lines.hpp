#pragma once
/// \file text_lines.hpp
/// Line-by-line reading of text mesh formats (OBJ, OFF) with line numbers for errors and a
/// guard against binary data fed to a text reader.

#include <charconv>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>

#include "../core/error.hpp"
#include "../core/file_io.hpp"

namespace geomhair {
namespace detail {

/// Lines of a text file: '\n' or "\r\n" endings, '#' comments removed, blank lines skipped.
class text_lines {
 public:
  text_lines(std::string_view text, std::string path) : text_(text), path_(std::move(path)) {}

  /// The next non-blank line (comment stripped, surrounding space trimmed); false at the end.
  bool next(std::string_view& line) {
    while (offset_ < text_.size()) {
      const std::size_t end = text_.find('\n', offset_);
      const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
      line = text_.substr(offset_, stop - offset_);
      offset_ = end == std::string_view::npos ? text_.size() : end + 1;
      ++line_;
      for (const char ch : line) {
        const auto c = static_cast<unsigned char>(ch);
        if ((c < 0x20 && c != '\t' && c != '\r' && c != '\f' && c != '\v') || c == 0x7f)
          fail("binary data in a text file (byte " + std::to_string(int(c)) + ")");
      }
      const std::size_t hash = line.find('#');
      if (hash != std::string_view::npos) line = line.substr(0, hash);
      line = trim(line);
      if (!line.empty()) return true;
    }
    return false;
  }
  std::size_t line() const { return line_; }
  std::size_t remaining_bytes() const { return text_.size() - offset_; }
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& message) const { throw error(message, error::at_line(path_, line_)); }

  static std::string_view trim(std::string_view s) {
    std::size_t a = 0, b = s.size();
    while (a < b && is_space(s[a])) ++a;
    while (b > a && is_space(s[b - 1])) --b;
    return s.substr(a, b - a);
  }
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

 private:
  std::string_view text_;
  std::string path_;
  std::size_t offset_ = 0;
  std::size_t line_ = 0;
};

/// Splits off the next whitespace-separated token of `s` (empty when none is left).
inline std::string_view next_token(std::string_view& s) {
  std::size_t a = 0;
  while (a < s.size() && text_lines::is_space(s[a])) ++a;
  std::size_t b = a;
  while (b < s.size() && !text_lines::is_space(s[b])) ++b;
  const std::string_view token = s.substr(a, b - a);
  s = s.substr(b);
  return token;
}

/// Parses a finite double from a whole token.
inline bool parse_finite(std::string_view token, double& value) {
  return text_cursor::parse_number(token, value) && std::isfinite(value);
}

/// Parses a whole token as a long long.
inline bool parse_integer(std::string_view token, long long& value) {
  if (token.empty()) return false;
  const char* first = token.data();
  if (*first == '+') ++first;
  const auto result = std::from_chars(first, token.data() + token.size(), value);
  return result.ec == std::errc() && result.ptr == token.data() + token.size();
}

inline std::string quote_token(std::string_view token) {
  std::string s(token.substr(0, 40));
  return "'" + s + (token.size() > 40 ? "...'" : "'");
}

}  // namespace detail
}  // namespace geomhair
