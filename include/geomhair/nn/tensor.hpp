#pragma once
/// \file tensor.hpp
/// Dense float32 tensors and the memory pool that backs them.
///
/// Layout: every tensor is contiguous and row-major (the last index varies fastest). Images and
/// feature maps are **channel-last**: [N, H, W, C] (batch, rows, columns, channels), so a pixel's
/// channels are adjacent and a convolution is an im2col + GEMM over rows of C values. Sequences
/// are [N, L, C]. Parameters keep PyTorch's `state_dict` shapes (a Conv2d weight is
/// [Cout, Cin/groups, kH, kW], a Linear weight [out, in]) so that converted weights load as they
/// are; the kernels repack them.
///
/// A `tensor` is a handle: copies share the same storage (like a PyTorch tensor); `clone()`
/// copies the data. `reshape` and `slice` (along the first dimension) are views.
/// Storage is reference counted, so a view keeps its data alive.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <map>
#include <memory>
#include <mutex>
#include <new>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"

namespace geomhair {
namespace nn {

using index_t = std::int64_t;

/// Row-major float matrix types used for Eigen views of tensors.
using matrix_f = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using matrix_map = Eigen::Map<matrix_f, Eigen::Unaligned>;
using const_matrix_map = Eigen::Map<const matrix_f, Eigen::Unaligned>;
using vector_map = Eigen::Map<Eigen::VectorXf, Eigen::Unaligned>;
using const_vector_map = Eigen::Map<const Eigen::VectorXf, Eigen::Unaligned>;

/// A tensor's dimensions (at most `max_rank`); rank 0 is a scalar with one element.
class tensor_shape {
 public:
  static constexpr int max_rank = 6;

  tensor_shape() = default;
  tensor_shape(std::initializer_list<index_t> dims) { assign(dims.begin(), dims.end()); }
  explicit tensor_shape(const std::vector<index_t>& dims) { assign(dims.begin(), dims.end()); }

  int rank() const { return rank_; }
  /// Dimension i; negative i counts from the end (-1 is the last).
  index_t operator[](int i) const { return dims_[normalize(i)]; }
  index_t& operator[](int i) { return dims_[normalize(i)]; }
  /// Number of elements (1 for rank 0).
  index_t numel() const {
    index_t n = 1;
    for (int i = 0; i < rank_; ++i) n *= dims_[i];
    return n;
  }
  /// Product of dimensions [from, to).
  index_t product(int from, int to) const {
    index_t n = 1;
    for (int i = from; i < to; ++i) n *= dims_[i];
    return n;
  }
  std::vector<index_t> to_vector() const { return std::vector<index_t>(dims_, dims_ + rank_); }
  void push_back(index_t d) {
    if (rank_ >= max_rank) throw error("tensor rank above " + std::to_string(max_rank), "tensor_shape");
    if (d < 0) throw error("negative dimension " + std::to_string(d), "tensor_shape");
    dims_[rank_++] = d;
  }
  /// "[2, 3, 4]".
  std::string str() const {
    std::string s = "[";
    for (int i = 0; i < rank_; ++i) {
      if (i) s += ", ";
      s += std::to_string(dims_[i]);
    }
    return s + "]";
  }
  friend bool operator==(const tensor_shape& a, const tensor_shape& b) {
    if (a.rank_ != b.rank_) return false;
    for (int i = 0; i < a.rank_; ++i)
      if (a.dims_[i] != b.dims_[i]) return false;
    return true;
  }
  friend bool operator!=(const tensor_shape& a, const tensor_shape& b) { return !(a == b); }

 private:
  template <class It>
  void assign(It first, It last) {
    rank_ = 0;
    for (; first != last; ++first) push_back(static_cast<index_t>(*first));
  }
  int normalize(int i) const {
    const int j = i < 0 ? i + rank_ : i;
    if (j < 0 || j >= rank_)
      throw error("dimension " + std::to_string(i) + " out of range for shape " + str(), "tensor_shape");
    return j;
  }
  index_t dims_[max_rank] = {0, 0, 0, 0, 0, 0};
  int rank_ = 0;
};

namespace detail {
inline float* aligned_floats(std::size_t count) {
  const std::size_t bytes = std::max<std::size_t>(count, 1) * sizeof(float);
  return static_cast<float*>(::operator new(bytes, std::align_val_t(64)));
}
inline void free_aligned_floats(float* p) { ::operator delete(p, std::align_val_t(64)); }
}  // namespace detail

/// A cache of float blocks: released blocks are kept and handed out again for requests of the
/// same size class (sizes are rounded up by at most 1/8), so a training loop with fixed shapes
/// allocates from the system only in its first step and never touches fresh pages afterwards.
/// This is the per-step "arena" of a tape: resetting the tape returns every block of the step
/// here. Thread-safe. Held by shared_ptr: tensors from the pool keep it alive.
class memory_pool : public std::enable_shared_from_this<memory_pool> {
 public:
  static std::shared_ptr<memory_pool> create() { return std::shared_ptr<memory_pool>(new memory_pool()); }
  ~memory_pool() { trim(); }
  memory_pool(const memory_pool&) = delete;
  memory_pool& operator=(const memory_pool&) = delete;

  /// A block of at least `count` floats (uninitialised).
  float* acquire(std::size_t count, std::size_t* granted) {
    const std::size_t size = size_class(count);
    *granted = size;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      // The same size class first (steady-state loops), else the smallest cached block of at
      // most twice the size, so that varying shapes do not pile up distinct blocks.
      auto it = free_.find(size);
      if (it == free_.end() || it->second.empty()) {
        it = free_.upper_bound(size);
        while (it != free_.end() && it->second.empty()) ++it;
        if (it != free_.end() && it->first > 2 * size) it = free_.end();
      }
      if (it != free_.end() && !it->second.empty()) {
        float* p = it->second.back();
        it->second.pop_back();
        *granted = it->first;
        cached_bytes_ -= it->first * sizeof(float);
        in_use_bytes_ += it->first * sizeof(float);
        peak_in_use_bytes_ = std::max(peak_in_use_bytes_, in_use_bytes_);
        return p;
      }
      in_use_bytes_ += size * sizeof(float);
      peak_in_use_bytes_ = std::max(peak_in_use_bytes_, in_use_bytes_);
    }
    return detail::aligned_floats(size);
  }
  /// Returns a block obtained from acquire (with the granted size).
  void release(float* p, std::size_t granted) {
    std::lock_guard<std::mutex> lock(mutex_);
    in_use_bytes_ -= granted * sizeof(float);
    free_[granted].push_back(p);
    cached_bytes_ += granted * sizeof(float);
  }
  /// Frees every cached (unused) block.
  void trim() {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& entry : free_)
      for (float* p : entry.second) detail::free_aligned_floats(p);
    free_.clear();
    cached_bytes_ = 0;
  }
  /// Bytes handed out and not yet returned.
  std::size_t in_use_bytes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return in_use_bytes_;
  }
  /// The largest in_use_bytes seen.
  std::size_t peak_in_use_bytes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return peak_in_use_bytes_;
  }
  /// Bytes held in the cache for reuse.
  std::size_t cached_bytes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return cached_bytes_;
  }

  /// Rounds a request up to its size class (at most 12.5% larger, multiples of 16 floats).
  static std::size_t size_class(std::size_t count) {
    std::size_t n = std::max<std::size_t>(count, 16);
    n = (n + 15) & ~std::size_t(15);
    std::size_t top = 1;
    while ((top << 1) <= n) top <<= 1;
    const std::size_t step = std::max<std::size_t>(top >> 3, 16);
    return (n + step - 1) / step * step;
  }

 private:
  memory_pool() = default;
  mutable std::mutex mutex_;
  std::map<std::size_t, std::vector<float*>> free_;
  std::size_t cached_bytes_ = 0;
  std::size_t in_use_bytes_ = 0;
  std::size_t peak_in_use_bytes_ = 0;
};

/// A contiguous row-major float32 tensor (see the file comment for layout and sharing).
class tensor {
 public:
  tensor() = default;
  /// A zero-filled tensor on the heap.
  explicit tensor(const tensor_shape& shape) : shape_(shape) {
    check_size(shape);
    const std::size_t n = static_cast<std::size_t>(shape.numel());
    float* p = detail::aligned_floats(n);
    std::memset(p, 0, std::max<std::size_t>(n, 1) * sizeof(float));
    storage_ = std::shared_ptr<float>(p, [](float* q) { detail::free_aligned_floats(q); });
    data_ = p;
  }
  /// A tensor holding a copy of `values` (values.size() must equal the shape's element count).
  tensor(const tensor_shape& shape, const std::vector<float>& values) : tensor(shape) {
    if (static_cast<index_t>(values.size()) != shape.numel())
      throw error("shape " + shape.str() + " needs " + std::to_string(shape.numel()) + " values, got " +
                      std::to_string(values.size()),
                  "tensor");
    if (!values.empty()) std::memcpy(data_, values.data(), values.size() * sizeof(float));
  }
  /// An uninitialised tensor from `pool` (its storage returns to the pool when the last handle goes).
  static tensor from_pool(const std::shared_ptr<memory_pool>& pool, const tensor_shape& shape, bool zero) {
    check_size(shape);
    tensor t;
    t.shape_ = shape;
    std::size_t granted = 0;
    float* p = pool->acquire(static_cast<std::size_t>(shape.numel()), &granted);
    if (zero) std::memset(p, 0, static_cast<std::size_t>(shape.numel()) * sizeof(float));
    std::shared_ptr<memory_pool> keep = pool;
    t.storage_ = std::shared_ptr<float>(p, [keep, granted](float* q) { keep->release(q, granted); });
    t.data_ = p;
    return t;
  }
  static tensor zeros(const tensor_shape& shape) { return tensor(shape); }
  static tensor full(const tensor_shape& shape, float value) {
    tensor t(shape);
    std::fill(t.data_, t.data_ + shape.numel(), value);
    return t;
  }
  /// A rank-0 tensor.
  static tensor scalar(float value) { return full(tensor_shape{}, value); }

  bool defined() const { return data_ != nullptr; }
  const tensor_shape& shape() const { return shape_; }
  int rank() const { return shape_.rank(); }
  index_t dim(int i) const { return shape_[i]; }
  index_t numel() const { return shape_.numel(); }
  float* data() { return data_; }
  const float* data() const { return data_; }
  float* begin() { return data_; }
  float* end() { return data_ + numel(); }
  const float* begin() const { return data_; }
  const float* end() const { return data_ + numel(); }
  float& operator[](index_t i) { return data_[i]; }
  float operator[](index_t i) const { return data_[i]; }
  /// The single value of a one-element tensor.
  float item() const {
    if (numel() != 1) throw error("item() of a tensor of shape " + shape_.str(), "tensor");
    return data_[0];
  }
  /// Element at a multi-index (bounds-checked; for tests and small tools).
  float& at(std::initializer_list<index_t> idx) { return data_[offset(idx)]; }
  float at(std::initializer_list<index_t> idx) const { return data_[offset(idx)]; }

  /// The same data with another shape of the same element count (-1 once: inferred).
  tensor reshape(tensor_shape s) const {
    index_t known = 1;
    int infer = -1;
    for (int i = 0; i < s.rank(); ++i) {
      if (s[i] == -1 && infer < 0) {
        infer = i;
      } else {
        known *= s[i];
      }
    }
    if (infer >= 0 && known > 0) s[infer] = numel() / known;
    if (s.numel() != numel()) throw error("cannot reshape " + shape_.str() + " to " + s.str(), "tensor::reshape");
    tensor t = *this;
    t.shape_ = s;
    return t;
  }
  /// Rows [begin, end) of the first dimension, as a view.
  tensor slice(index_t begin, index_t end) const {
    if (rank() == 0 || begin < 0 || end < begin || end > dim(0))
      throw error("slice [" + std::to_string(begin) + ", " + std::to_string(end) + ") of " + shape_.str(),
                  "tensor::slice");
    tensor t = *this;
    t.shape_[0] = end - begin;
    t.data_ = data_ + begin * shape_.product(1, rank());
    return t;
  }
  /// A deep copy on the heap.
  tensor clone() const {
    if (!defined()) return tensor();
    tensor t(shape_);
    std::memcpy(t.data_, data_, static_cast<std::size_t>(numel()) * sizeof(float));
    return t;
  }
  /// Copies the values of `other` (same element count) into this tensor's storage.
  void copy_from(const tensor& other) {
    if (other.numel() != numel())
      throw error("copy of " + other.shape().str() + " into " + shape_.str(), "tensor::copy_from");
    if (numel()) std::memmove(data_, other.data_, static_cast<std::size_t>(numel()) * sizeof(float));
  }
  void fill(float value) { std::fill(data_, data_ + numel(), value); }
  void set_zero() {
    if (numel()) std::memset(data_, 0, static_cast<std::size_t>(numel()) * sizeof(float));
  }
  std::vector<float> to_vector() const { return std::vector<float>(data_, data_ + numel()); }

  /// Eigen view: the first dimension by the product of the others (rank 1 gives 1 by n,
  /// rank 0 gives 1 by 1).
  matrix_map matrix() { return matrix_map(data_, rows(), cols()); }
  const_matrix_map matrix() const { return const_matrix_map(data_, rows(), cols()); }
  /// Eigen view of all elements as a column vector.
  vector_map vector() { return vector_map(data_, numel()); }
  const_vector_map vector() const { return const_vector_map(data_, numel()); }

  /// True when both handles view the same storage block.
  bool shares_storage_with(const tensor& other) const { return storage_ && storage_ == other.storage_; }

 private:
  index_t rows() const { return rank() <= 1 ? 1 : dim(0); }
  index_t cols() const { return rank() == 0 ? 1 : (rank() == 1 ? dim(0) : shape_.product(1, rank())); }
  index_t offset(std::initializer_list<index_t> idx) const {
    if (static_cast<int>(idx.size()) != rank())
      throw error("index of rank " + std::to_string(idx.size()) + " into shape " + shape_.str(), "tensor::at");
    index_t off = 0;
    int i = 0;
    for (index_t v : idx) {
      if (v < 0 || v >= shape_[i]) throw error("index out of range for shape " + shape_.str(), "tensor::at");
      off = off * shape_[i] + v;
      ++i;
    }
    return off;
  }
  static void check_size(const tensor_shape& shape) {
    // 2^40 floats: far beyond any model here, and small enough that byte counts cannot overflow.
    if (shape.numel() > (index_t(1) << 40)) throw error("tensor of shape " + shape.str() + " is too large", "tensor");
  }

  std::shared_ptr<float> storage_;
  float* data_ = nullptr;
  tensor_shape shape_;
};

/// A [rows, cols] tensor holding the values of an Eigen matrix (converted to float).
template <class Derived>
tensor tensor_from(const Eigen::MatrixBase<Derived>& m) {
  tensor t({static_cast<index_t>(m.rows()), static_cast<index_t>(m.cols())});
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) t[i * m.cols() + j] = static_cast<float>(m(i, j));
  return t;
}

/// The tensor as a double matrix: the first dimension by the product of the others.
inline Eigen::MatrixXd to_matrixd(const tensor& t) { return t.matrix().cast<double>(); }

}  // namespace nn
}  // namespace geomhair
