#pragma once
/// \file file_io.hpp
/// Defensive reading and atomic writing of files, shared by every reader and writer.
///
/// Readers load a file into memory once (`read_file`), then parse it with `byte_reader`
/// (binary, little or big endian) or `text_cursor` (whitespace-separated tokens with line
/// numbers). Every read is bounds-checked and a failure raises `geomhair::error` naming the file
/// and the byte offset or line, so no input can make a reader crash, hang or allocate more
/// than the file's size justifies (`byte_reader::require_count`).
///
/// Writers build their bytes and hand them to `write_file_atomically`, or stream into an
/// `atomic_file`: the data goes to a temporary file beside the target that is renamed over it
/// only when complete, so a crash or an exception never leaves a half-written output.

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#if defined(_WIN32)
#include <process.h>
#else
#include <signal.h>
#include <sys/types.h>
#include <unistd.h>
#endif

#include "error.hpp"
#include "limits.hpp"

namespace geomhair {

/// Throws `error` naming `path` unless it names a readable regular file (not a directory)
/// whose size is within `limits::max_file_bytes()`; returns the size. Called by every reader
/// before it allocates for the file.
inline std::uint64_t check_readable_file(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw error("cannot open file for reading (no such file)", path);
  if (std::filesystem::is_directory(status)) throw error("is a directory, not a file", path);
  if (!std::filesystem::is_regular_file(status)) {
    // FIFOs and devices have no size to check: refuse them rather than read without bound.
    throw error("is not a regular file", path);
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw error("cannot determine the file size", path);
  limits::check_file_bytes(std::uint64_t(size), path);
  return std::uint64_t(size);
}

/// The whole file as bytes. Throws `error` naming the file when it cannot be opened or read,
/// is a directory, or is larger than `limits::max_file_bytes()`.
inline std::string read_file(const std::string& path) {
  check_readable_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw error("cannot open file for reading", path);
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw error("cannot determine the file size", path);
  limits::check_file_bytes(std::uint64_t(size), path);
  in.seekg(0, std::ios::beg);
  std::string data(static_cast<std::size_t>(size), '\0');
  if (size > 0 && !in.read(&data[0], size)) throw error("read failed", path);
  return data;
}

/// True on little-endian machines.
inline bool host_is_little_endian() {
  const std::uint16_t probe = 1;
  unsigned char first;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

namespace detail {
/// Little-endian writers for binary formats (the counterpart of byte_reader's reads).
inline void put_u16(std::string& out, std::uint16_t v) {
  out.push_back(static_cast<char>(v & 0xff));
  out.push_back(static_cast<char>(v >> 8));
}
inline void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
inline void put_f32(std::string& out, float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, 4);
  put_u32(out, bits);
}
}  // namespace detail

/// Bounds-checked cursor over binary data.
class byte_reader {
 public:
  byte_reader(std::string_view data, std::string path) : data_(data), path_(std::move(path)) {}

  std::size_t offset() const { return offset_; }
  std::size_t size() const { return data_.size(); }
  std::size_t remaining() const { return data_.size() - offset_; }
  bool at_end() const { return offset_ >= data_.size(); }
  const std::string& path() const { return path_; }
  std::string_view data() const { return data_; }

  void seek(std::size_t offset) {
    if (offset > data_.size()) fail("seek beyond the end of the file");
    offset_ = offset;
  }
  void skip(std::size_t bytes) {
    require(bytes, "skipped data");
    offset_ += bytes;
  }

  /// Throws unless `bytes` more bytes are available.
  void require(std::size_t bytes, std::string_view what) const {
    if (bytes > remaining())
      fail("file is truncated: " + std::string(what) + " needs " + std::to_string(bytes) + " bytes, " +
           std::to_string(remaining()) + " remain");
  }
  /// Throws unless `count` items of `item_bytes` each fit in the rest of the file; call before
  /// allocating for a count read from the file.
  void require_count(std::uint64_t count, std::uint64_t item_bytes, std::string_view what) const {
    if (item_bytes != 0 && count > remaining() / item_bytes)
      fail("count " + std::to_string(count) + " of " + std::string(what) + " needs more bytes than the file holds (" +
           std::to_string(remaining()) + " remain)");
  }

  /// Reads a trivially copyable value stored little-endian (or big-endian when `big_endian`).
  template <class T>
  T read(bool big_endian = false) {
    static_assert(std::is_trivially_copyable<T>::value, "read<T> needs a trivially copyable type");
    require(sizeof(T), "a value");
    T value;
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, data_.data() + offset_, sizeof(T));
    if (big_endian == host_is_little_endian() && sizeof(T) > 1)
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
    std::memcpy(&value, bytes, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }

  /// Reads `count` little-endian values of T into `out`.
  template <class T>
  void read_array(T* out, std::size_t count, bool big_endian = false) {
    static_assert(std::is_trivially_copyable<T>::value, "read_array<T> needs a trivially copyable type");
    require_count(count, sizeof(T), "array items");
    if (big_endian != host_is_little_endian() || sizeof(T) == 1) {
      if (count) std::memcpy(out, data_.data() + offset_, count * sizeof(T));
      offset_ += count * sizeof(T);
    } else {
      for (std::size_t i = 0; i < count; ++i) out[i] = read<T>(big_endian);
    }
  }

  /// Reads `bytes` raw bytes.
  std::string_view read_bytes(std::size_t bytes) {
    require(bytes, "raw bytes");
    std::string_view view = data_.substr(offset_, bytes);
    offset_ += bytes;
    return view;
  }

  /// Reads up to and excluding the next '\n' (a trailing '\r' is dropped); fails at end of file.
  std::string_view read_line() {
    if (at_end()) fail("unexpected end of file");
    const std::size_t end = data_.find('\n', offset_);
    const std::size_t stop = end == std::string_view::npos ? data_.size() : end;
    std::string_view line = data_.substr(offset_, stop - offset_);
    offset_ = end == std::string_view::npos ? data_.size() : end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++line_;
    return line;
  }
  /// Lines read so far with read_line (the number of the last line read).
  std::size_t line() const { return line_; }

  [[noreturn]] void fail(const std::string& message) const { throw error(message, error::at_offset(path_, offset_)); }

 private:
  std::string_view data_;
  std::string path_;
  std::size_t offset_ = 0;
  std::size_t line_ = 0;
};

/// Whitespace-separated tokens over text, with line numbers for errors.
class text_cursor {
 public:
  text_cursor(std::string_view text, std::string path, std::size_t first_line = 1)
      : text_(text), path_(std::move(path)), line_(first_line) {}

  std::size_t line() const { return line_; }
  std::size_t offset() const { return offset_; }
  const std::string& path() const { return path_; }

  /// Skips spaces, tabs, '\r' and newlines (counting lines).
  void skip_space() {
    while (offset_ < text_.size()) {
      const char c = text_[offset_];
      if (c == '\n') {
        ++line_;
      } else if (c != ' ' && c != '\t' && c != '\r' && c != '\f' && c != '\v') {
        break;
      }
      ++offset_;
    }
  }
  bool at_end() {
    skip_space();
    return offset_ >= text_.size();
  }
  /// The next token; fails at end of text, naming `what` was expected.
  std::string_view token(std::string_view what = "a value") {
    skip_space();
    if (offset_ >= text_.size()) fail("unexpected end of file while reading " + std::string(what));
    const std::size_t start = offset_;
    while (offset_ < text_.size()) {
      const char c = text_[offset_];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v') break;
      ++offset_;
    }
    return text_.substr(start, offset_ - start);
  }
  /// The next token as a finite double.
  double number(std::string_view what = "a number") {
    const std::string_view t = token(what);
    double value = 0;
    if (!parse_number(t, value)) fail("expected " + std::string(what) + ", found '" + shorten(t) + "'");
    if (!std::isfinite(value)) fail(std::string(what) + " is not finite ('" + shorten(t) + "')");
    return value;
  }
  /// The next token as an integer in [lo, hi].
  long long integer(std::string_view what = "an integer", long long lo = std::numeric_limits<long long>::min(),
                    long long hi = std::numeric_limits<long long>::max()) {
    const std::string_view t = token(what);
    long long value = 0;
    const auto result = std::from_chars(t.data(), t.data() + t.size(), value);
    if (result.ec != std::errc() || result.ptr != t.data() + t.size())
      fail("expected " + std::string(what) + ", found '" + shorten(t) + "'");
    if (value < lo || value > hi)
      fail(std::string(what) + " " + std::to_string(value) + " is out of range [" + std::to_string(lo) + ", " +
           std::to_string(hi) + "]");
    return value;
  }
  /// The rest of the current line (without the newline), moving to the next line.
  std::string_view rest_of_line() {
    const std::size_t end = text_.find('\n', offset_);
    const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
    std::string_view rest = text_.substr(offset_, stop - offset_);
    offset_ = stop;
    if (!rest.empty() && rest.back() == '\r') rest.remove_suffix(1);
    return rest;
  }

  [[noreturn]] void fail(const std::string& message) const { throw error(message, error::at_line(path_, line_)); }

  /// Parses a whole token as a double (accepts "nan"/"inf" so the caller can reject them by name).
  static bool parse_number(std::string_view t, double& value) {
    if (t.empty()) return false;
    const char* first = t.data();
    const char* last = t.data() + t.size();
    if (*first == '+') ++first;  // from_chars rejects a leading '+', files have them
    const auto result = std::from_chars(first, last, value);
    return result.ec == std::errc() && result.ptr == last;
  }

 private:
  static std::string shorten(std::string_view t) {
    std::string s(t.substr(0, 40));
    for (char& c : s)
      if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
    return t.size() > 40 ? s + "..." : s;
  }
  std::string_view text_;
  std::string path_;
  std::size_t offset_ = 0;
  std::size_t line_;
};

/// Removes leftovers `<path>.tmp-<PID>` of `atomic_file` whose process is no longer running
/// (a run killed while writing `path`); temporaries of live processes are left alone. Returns
/// how many were removed. Called by `atomic_file` and by the driver before it starts work.
inline std::size_t remove_stale_temporaries(const std::string& path) {
#if defined(_WIN32)
  (void)path;
  return 0;
#else
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string prefix = target.filename().string() + ".tmp-";
  if (target.filename().empty() || !fs::is_directory(folder, ec)) return 0;
  std::size_t removed = 0;
  fs::directory_iterator it(folder, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::strtol(digits.c_str(), nullptr, 10);
    if (pid <= 0 || pid == long(getpid())) continue;
    if (::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
    std::error_code rm;
    if (fs::is_regular_file(it->path(), rm) && fs::remove(it->path(), rm)) ++removed;
  }
  return removed;
#endif
}

/// Removes every stale `*.tmp-<PID>` leftover (see `remove_stale_temporaries`) in `folder`:
/// for an output folder whose files are all the caller's own. Returns how many were removed.
inline std::size_t remove_stale_temporaries_in(const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return 0;
  std::vector<std::string> targets;
  fs::directory_iterator it(folder, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const std::size_t at = name.rfind(".tmp-");
    if (at != std::string::npos && at > 0) targets.push_back((fs::path(folder) / name.substr(0, at)).string());
  }
  std::size_t removed = 0;
  for (const auto& t : targets) removed += remove_stale_temporaries(t);
  return removed;
}

/// A file written to a temporary name beside `path` and renamed over it by `commit()`.
/// Destroyed without commit (e.g. by an exception), it removes the temporary file.
class atomic_file {
 public:
  explicit atomic_file(std::string path) : path_(std::move(path)) {
    // The temporary name is unique per target and process, so concurrent writers of different
    // targets never collide and a leftover from a killed run is simply overwritten.
    std::ostringstream name;
    name << path_ << ".tmp-" << process_id();
    temp_path_ = name.str();
    remove_stale_temporaries(path_);
    stream_.open(temp_path_, std::ios::binary | std::ios::trunc);
    if (!stream_) throw error("cannot open file for writing", path_);
  }
  ~atomic_file() {
    if (!committed_) {
      stream_.close();
      std::remove(temp_path_.c_str());
    }
  }
  atomic_file(const atomic_file&) = delete;
  atomic_file& operator=(const atomic_file&) = delete;

  std::ostream& stream() { return stream_; }
  void write(std::string_view bytes) { stream_.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); }

  /// Flushes, closes and renames the temporary file over the target.
  void commit() {
    stream_.flush();
    const bool ok = static_cast<bool>(stream_);
    stream_.close();
    if (!ok || stream_.fail()) {
      std::remove(temp_path_.c_str());
      committed_ = true;
      throw error("write failed (disk full?)", path_);
    }
    if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
      std::remove(temp_path_.c_str());
      committed_ = true;
      throw error("cannot rename the temporary file into place", path_);
    }
    committed_ = true;
  }
  const std::string& path() const { return path_; }

 private:
  static long process_id() {
#if defined(_WIN32)
    return static_cast<long>(_getpid());
#else
    return static_cast<long>(getpid());
#endif
  }
  std::string path_;
  std::string temp_path_;
  std::ofstream stream_;
  bool committed_ = false;
};

/// Writes `bytes` to `path` atomically.
inline void write_file_atomically(const std::string& path, std::string_view bytes) {
  atomic_file file(path);
  file.write(bytes);
  file.commit();
}

/// Appends the shortest decimal text that reads back as exactly `value`.
inline void append_number(std::string& out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}
inline void append_number(std::string& out, float value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}
inline void append_number(std::string& out, long long value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

}  // namespace geomhair
