#pragma once
/// \file huge_pages.hpp
/// Large buffers backed by transparent huge pages where the system offers them (Linux
/// `madvise(MADV_HUGEPAGE)`); elsewhere these helpers only allocate.
///
/// A mesh of a million faces needs tens of megabytes of fresh arrays per operation, and on
/// virtual machines each 4 KiB page fault can cost tens of microseconds: asking for 2 MiB pages
/// before the memory is first touched makes that cost 512 times smaller (and TLB misses rarer).
/// The advice is a hint: when huge pages are unavailable nothing changes but speed.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <Eigen/Core>

#include "../../core/error.hpp"
#include "../../core/file_io.hpp"

namespace geomhair {
namespace detail {

/// Buffers at least this large get the advice (smaller ones gain nothing).
constexpr std::size_t huge_page_threshold = std::size_t(4) << 20;

/// Advises the kernel to back [data, data + bytes) with huge pages; call before first touch.
inline void advise_huge_pages(const void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (!data || bytes < huge_page_threshold) return;
  const std::uintptr_t page = std::uintptr_t(2) << 20;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + page - 1) & ~(page - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(page - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

/// v.resize(n), with fresh large storage advised to use huge pages before it is touched.
template <class T, class A>
void resize_huge(std::vector<T, A>& v, std::size_t n) {
  if (n > v.capacity() && n * sizeof(T) >= huge_page_threshold) {
    std::vector<T, A> fresh;
    fresh.reserve(n);
    advise_huge_pages(fresh.data(), n * sizeof(T));
    fresh.assign(v.begin(), v.end());
    v.swap(fresh);
  }
  v.resize(n);
}

/// v.assign(n, value), the same way.
template <class T, class A>
void assign_huge(std::vector<T, A>& v, std::size_t n, const T& value) {
  if (n > v.capacity() && n * sizeof(T) >= huge_page_threshold) {
    std::vector<T, A> fresh;
    fresh.reserve(n);
    advise_huge_pages(fresh.data(), n * sizeof(T));
    v.swap(fresh);
  }
  v.assign(n, value);
}

/// M.resize(rows, cols) for a dynamic Eigen matrix, advised before first touch (Eigen does not
/// initialize on resize).
template <class Derived>
void resize_huge(Eigen::PlainObjectBase<Derived>& M, Eigen::Index rows, Eigen::Index cols) {
  const bool fresh = M.rows() * M.cols() != rows * cols;
  M.resize(rows, cols);
  if (fresh) advise_huge_pages(M.data(), std::size_t(rows * cols) * sizeof(typename Derived::Scalar));
}

/// The whole file as bytes in a huge-page buffer (like geomhair::read_file, for big meshes).
/// Throws `error` naming the file when it cannot be opened or read.
inline std::vector<char> read_file_buffer(const std::string& path) {
  struct closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  check_readable_file(path);
  std::unique_ptr<std::FILE, closer> file(std::fopen(path.c_str(), "rb"));
  if (!file) throw error("cannot open file for reading", path);
  if (std::fseek(file.get(), 0, SEEK_END) != 0) throw error("cannot determine the file size", path);
  const long size = std::ftell(file.get());
  if (size < 0 || std::fseek(file.get(), 0, SEEK_SET) != 0) throw error("cannot determine the file size", path);
  limits::check_file_bytes(std::uint64_t(size), path);
  std::vector<char> bytes;
  resize_huge(bytes, std::size_t(size));
  if (size > 0 && std::fread(bytes.data(), 1, std::size_t(size), file.get()) != std::size_t(size))
    throw error("read failed", path);
  return bytes;
}

}  // namespace detail
}  // namespace geomhair
