#pragma once
/// \file gemm.hpp
/// Single-precision matrix multiplication: C = alpha·op(A)·op(B) + beta·C, row-major.
///
/// A packed, cache-blocked GEMM (the BLIS loop order) with register-blocked micro-kernels for
/// AVX-512, AVX2+FMA and plain C++ (any CPU). The library is compiled for baseline x86-64; the
/// vector kernels are compiled per function with `__attribute__((target(...)))` and chosen at run
/// time with `__builtin_cpu_supports`, so no -march flag is needed for speed or correctness.
/// The environment variable GEOMHAIR_SIMD=portable|avx2|avx512 caps the level (for testing).
///
/// Determinism: the sum over k always runs in the same order (blocks of `gemm_kc` in sequence,
/// each accumulated in registers in order), and threads split only the rows and columns of C,
/// so results are bitwise identical for every thread count on a given SIMD level. Different
/// SIMD levels round differently (fused multiply-add versus separate operations).

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "../core/parallel.hpp"
#include "tensor.hpp"

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#define GEOMHAIR_NN_X86 1
#include <immintrin.h>
#else
#define GEOMHAIR_NN_X86 0
#endif

namespace geomhair {
namespace nn {

/// Instruction-set levels the kernels exist for.
enum class simd_level { portable = 0, avx2 = 1, avx512 = 2 };

inline const char* simd_level_name(simd_level level) {
  switch (level) {
    case simd_level::avx512:
      return "avx512";
    case simd_level::avx2:
      return "avx2";
    default:
      return "portable";
  }
}

namespace detail {
inline simd_level detect_simd_level() {
  simd_level level = simd_level::portable;
#if GEOMHAIR_NN_X86
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) level = simd_level::avx2;
  if (level == simd_level::avx2 && __builtin_cpu_supports("avx512f")) level = simd_level::avx512;
#endif
  if (const char* cap = std::getenv("GEOMHAIR_SIMD")) {
    const std::string c = cap;
    simd_level wanted = level;
    if (c == "portable") wanted = simd_level::portable;
    if (c == "avx2") wanted = simd_level::avx2;
    if (c == "avx512") wanted = simd_level::avx512;
    if (static_cast<int>(wanted) < static_cast<int>(level)) level = wanted;
  }
  return level;
}
}  // namespace detail

/// The best level this CPU supports (detected once).
inline simd_level cpu_simd_level() {
  static const simd_level level = detail::detect_simd_level();
  return level;
}

/// Depth of one k block (the packed panels of A and B hold this many k values).
constexpr index_t gemm_kc = 256;

namespace detail {

/// Computes an MR by NR tile from packed panels: a[k*MR + r], b[k*NR + j], k < kc; stores
/// C = alpha*acc + beta*C (beta == 0: C is not read) for the first m_eff rows and n_eff columns.
using gemm_kernel_fn = void (*)(index_t kc, const float* a, const float* b, float* c, index_t ldc, float alpha,
                                float beta, int m_eff, int n_eff);

template <int MR, int NR>
inline void store_tile(const float* acc, float* c, index_t ldc, float alpha, float beta, int m_eff, int n_eff) {
  for (int r = 0; r < m_eff; ++r) {
    float* row = c + r * ldc;
    const float* t = acc + r * NR;
    if (beta == 0.0f) {
      for (int j = 0; j < n_eff; ++j) row[j] = alpha * t[j];
    } else {
      for (int j = 0; j < n_eff; ++j) row[j] = alpha * t[j] + beta * row[j];
    }
  }
}

template <int MR, int NR>
inline void kernel_portable(index_t kc, const float* a, const float* b, float* c, index_t ldc, float alpha, float beta,
                            int m_eff, int n_eff) {
  float acc[MR * NR];
  for (int i = 0; i < MR * NR; ++i) acc[i] = 0.0f;
  for (index_t k = 0; k < kc; ++k) {
    const float* ak = a + k * MR;
    const float* bk = b + k * NR;
    for (int r = 0; r < MR; ++r) {
      const float av = ak[r];
      for (int j = 0; j < NR; ++j) acc[r * NR + j] += av * bk[j];
    }
  }
  store_tile<MR, NR>(acc, c, ldc, alpha, beta, m_eff, n_eff);
}

#if GEOMHAIR_NN_X86
template <int MR, int NV>
__attribute__((target("avx2,fma"))) inline void kernel_avx2(index_t kc, const float* a, const float* b, float* c,
                                                            index_t ldc, float alpha, float beta, int m_eff,
                                                            int n_eff) {
  constexpr int NR = 8 * NV;
  __m256 acc[MR][NV];
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) acc[r][v] = _mm256_setzero_ps();
  for (index_t k = 0; k < kc; ++k) {
    __m256 bv[NV];
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) bv[v] = _mm256_loadu_ps(b + k * NR + 8 * v);
#pragma GCC unroll 16
    for (int r = 0; r < MR; ++r) {
      const __m256 av = _mm256_broadcast_ss(a + k * MR + r);
#pragma GCC unroll 4
      for (int v = 0; v < NV; ++v) acc[r][v] = _mm256_fmadd_ps(av, bv[v], acc[r][v]);
    }
  }
  const __m256 va = _mm256_set1_ps(alpha);
  if (m_eff == MR && n_eff == NR) {
    if (beta == 0.0f) {
#pragma GCC unroll 16
      for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
        for (int v = 0; v < NV; ++v) _mm256_storeu_ps(c + r * ldc + 8 * v, _mm256_mul_ps(va, acc[r][v]));
    } else {
      const __m256 vb = _mm256_set1_ps(beta);
#pragma GCC unroll 16
      for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
        for (int v = 0; v < NV; ++v) {
          float* p = c + r * ldc + 8 * v;
          // Same rounding as store_tile: alpha*acc + beta*c with a separate multiply and add.
          _mm256_storeu_ps(p, _mm256_add_ps(_mm256_mul_ps(va, acc[r][v]), _mm256_mul_ps(vb, _mm256_loadu_ps(p))));
        }
    }
    return;
  }
  alignas(64) float tile[MR * NR];
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) _mm256_store_ps(tile + r * NR + 8 * v, acc[r][v]);
  store_tile<MR, NR>(tile, c, ldc, alpha, beta, m_eff, n_eff);
}

template <int MR, int NV>
__attribute__((target("avx512f"))) inline void kernel_avx512(index_t kc, const float* a, const float* b, float* c,
                                                             index_t ldc, float alpha, float beta, int m_eff,
                                                             int n_eff) {
  constexpr int NR = 16 * NV;
  __m512 acc[MR][NV];
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_setzero_ps();
  for (index_t k = 0; k < kc; ++k) {
    __m512 bv[NV];
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) bv[v] = _mm512_loadu_ps(b + k * NR + 16 * v);
#pragma GCC unroll 16
    for (int r = 0; r < MR; ++r) {
      const __m512 av = _mm512_set1_ps(a[k * MR + r]);
#pragma GCC unroll 4
      for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_fmadd_ps(av, bv[v], acc[r][v]);
    }
  }
  const __m512 va = _mm512_set1_ps(alpha);
  if (m_eff == MR && n_eff == NR) {
    if (beta == 0.0f) {
#pragma GCC unroll 16
      for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
        for (int v = 0; v < NV; ++v) _mm512_storeu_ps(c + r * ldc + 16 * v, _mm512_mul_ps(va, acc[r][v]));
    } else {
      const __m512 vb = _mm512_set1_ps(beta);
#pragma GCC unroll 16
      for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
        for (int v = 0; v < NV; ++v) {
          float* p = c + r * ldc + 16 * v;
          _mm512_storeu_ps(p, _mm512_add_ps(_mm512_mul_ps(va, acc[r][v]), _mm512_mul_ps(vb, _mm512_loadu_ps(p))));
        }
    }
    return;
  }
  alignas(64) float tile[MR * NR];
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) _mm512_store_ps(tile + r * NR + 16 * v, acc[r][v]);
  store_tile<MR, NR>(tile, c, ldc, alpha, beta, m_eff, n_eff);
}
#endif

}  // namespace detail

/// A micro-kernel and its tile shape.
struct gemm_kernel {
  int mr = 4;
  int nr = 8;
  detail::gemm_kernel_fn fn = &detail::kernel_portable<4, 8>;
  simd_level level = simd_level::portable;
};

/// The kernel for a product with n columns on a SIMD level (narrow kernels for narrow C, so
/// that 16- and 48-channel convolutions do not waste half of a 32-wide tile).
inline gemm_kernel select_gemm_kernel(simd_level level, index_t n) {
  gemm_kernel k;
#if GEOMHAIR_NN_X86
  if (level == simd_level::avx512) {
    const index_t waste32 = (n + 31) / 32 * 32 - n;
    const index_t waste16 = (n + 15) / 16 * 16 - n;
    if (n <= 16 || (waste32 > waste16 && n < 256)) {
      k = {14, 16, &detail::kernel_avx512<14, 1>, level};
    } else {
      k = {12, 32, &detail::kernel_avx512<12, 2>, level};
    }
    return k;
  }
  if (level == simd_level::avx2) {
    if (n <= 8) {
      k = {12, 8, &detail::kernel_avx2<12, 1>, level};
    } else {
      k = {6, 16, &detail::kernel_avx2<6, 2>, level};
    }
    return k;
  }
#else
  (void)level;
#endif
  (void)n;
  return k;
}

/// An aligned scratch buffer of floats, from a memory_pool when one is given (so that repeated
/// products reuse blocks instead of mapping fresh pages) or from the heap.
class float_buffer {
 public:
  float_buffer() = default;
  explicit float_buffer(memory_pool* pool) : pool_(pool) {}
  float_buffer(memory_pool* pool, std::size_t n) : pool_(pool) { resize(n); }
  ~float_buffer() { free(); }
  float_buffer(const float_buffer&) = delete;
  float_buffer& operator=(const float_buffer&) = delete;
  float_buffer(float_buffer&& o) noexcept : pool_(o.pool_), data_(o.data_), capacity_(o.capacity_) {
    o.data_ = nullptr;
    o.capacity_ = 0;
  }
  void resize(std::size_t n) {
    if (n <= capacity_ && data_) return;
    free();
    if (pool_) {
      data_ = pool_->acquire(n, &capacity_);
    } else {
      data_ = detail::aligned_floats(n);
      capacity_ = n;
    }
  }
  float* data() { return data_; }
  const float* data() const { return data_; }

 private:
  void free() {
    if (!data_) return;
    if (pool_) pool_->release(data_, capacity_);
    else detail::free_aligned_floats(data_);
    data_ = nullptr;
    capacity_ = 0;
  }
  memory_pool* pool_ = nullptr;
  float* data_ = nullptr;
  std::size_t capacity_ = 0;
};

/// B (k by n) packed once into the kernel's panels, to be multiplied by many A blocks.
/// Used by the convolutions (weights packed once, im2col blocks streamed through) and by gemm.
class gemm_packed_b {
 public:
  explicit gemm_packed_b(memory_pool* pool = nullptr) : buffer_(pool) {}
  /// op(B)(kk, j) = trans_b ? b[j*ldb + kk] : b[kk*ldb + j]; the packed copy lives in `pool`
  /// (or on the heap).
  gemm_packed_b(bool trans_b, index_t k, index_t n, const float* b, index_t ldb, simd_level level = cpu_simd_level(),
                memory_pool* pool = nullptr)
      : buffer_(pool) {
    pack(trans_b, k, n, b, ldb, level);
  }
  void pack(bool trans_b, index_t k, index_t n, const float* b, index_t ldb, simd_level level = cpu_simd_level()) {
    k_ = k;
    n_ = n;
    kernel_ = select_gemm_kernel(level, n);
    const index_t nr = kernel_.nr;
    panels_ = (n + nr - 1) / nr;
    buffer_.resize(static_cast<std::size_t>(std::max<index_t>(1, k * panels_ * nr)));
    float* out = buffer_.data();
    const index_t npad = panels_ * nr;
    auto pack_panel = [&](std::size_t panel) {
      const index_t j0 = static_cast<index_t>(panel) * nr;
      const index_t jn = std::min(nr, n - j0);
      for (index_t k0 = 0; k0 < k; k0 += gemm_kc) {
        const index_t kl = std::min(gemm_kc, k - k0);
        float* dst = out + k0 * npad + j0 * kl;
        for (index_t kk = 0; kk < kl; ++kk) {
          float* d = dst + kk * nr;
          if (!trans_b) {
            const float* s = b + (k0 + kk) * ldb + j0;
            for (index_t j = 0; j < jn; ++j) d[j] = s[j];
          } else {
            const float* s = b + j0 * ldb + (k0 + kk);
            for (index_t j = 0; j < jn; ++j) d[j] = s[j * ldb];
          }
          for (index_t j = jn; j < nr; ++j) d[j] = 0.0f;
        }
      }
    };
    if (k * n > 65536) {
      parallel_for(0, static_cast<std::size_t>(panels_), pack_panel);
    } else {
      for (index_t p = 0; p < panels_; ++p) pack_panel(static_cast<std::size_t>(p));
    }
  }
  index_t k() const { return k_; }
  index_t n() const { return n_; }
  const gemm_kernel& kernel() const { return kernel_; }

  /// C[m0:m1, n0:n1] = alpha * op(A)[m0:m1, :] * B[:, n0:n1] + beta * C, serially. n0 and n1 must
  /// be multiples of the kernel's nr (or n1 == n). `a_scratch` is resized as needed.
  /// op(A)(i, kk) = trans_a ? a[kk*lda + i] : a[i*lda + kk].
  void multiply(index_t m0, index_t m1, index_t n0, index_t n1, bool trans_a, const float* a, index_t lda, float alpha,
                float beta, float* c, index_t ldc, float_buffer& a_scratch) const {
    const int mr = kernel_.mr;
    const int nr = kernel_.nr;
    const index_t npad = panels_ * nr;
    const index_t m = m1 - m0;
    if (m <= 0 || n1 <= n0) return;
    if (k_ == 0) {
      for (index_t i = m0; i < m1; ++i)
        for (index_t j = n0; j < n1; ++j) c[i * ldc + j] = beta == 0.0f ? 0.0f : beta * c[i * ldc + j];
      return;
    }
    const index_t mpanels = (m + mr - 1) / mr;
    a_scratch.resize(static_cast<std::size_t>(mpanels * mr * std::min(gemm_kc, k_)));
    float* ap = a_scratch.data();
    for (index_t k0 = 0; k0 < k_; k0 += gemm_kc) {
      const index_t kl = std::min(gemm_kc, k_ - k0);
      // Pack A rows [m0, m1) and depths [k0, k0 + kl) into micro-panels of mr rows.
      for (index_t p = 0; p < mpanels; ++p) {
        float* d = ap + p * kl * mr;
        const index_t i0 = m0 + p * mr;
        const int rows = static_cast<int>(std::min<index_t>(mr, m1 - i0));
        if (!trans_a) {
          for (int r = 0; r < rows; ++r) {
            const float* s = a + (i0 + r) * lda + k0;
            for (index_t kk = 0; kk < kl; ++kk) d[kk * mr + r] = s[kk];
          }
          for (int r = rows; r < mr; ++r)
            for (index_t kk = 0; kk < kl; ++kk) d[kk * mr + r] = 0.0f;
        } else {
          for (index_t kk = 0; kk < kl; ++kk) {
            const float* s = a + (k0 + kk) * lda + i0;
            float* dk = d + kk * mr;
            for (int r = 0; r < rows; ++r) dk[r] = s[r];
            for (int r = rows; r < mr; ++r) dk[r] = 0.0f;
          }
        }
      }
      const float block_beta = k0 == 0 ? beta : 1.0f;
      const float* bp = buffer_.data() + k0 * npad;
      for (index_t j0 = n0; j0 < n1; j0 += nr) {
        const int cols = static_cast<int>(std::min<index_t>(nr, n1 - j0));
        const float* bpanel = bp + (j0 / nr) * kl * nr;
        for (index_t p = 0; p < mpanels; ++p) {
          const index_t i0 = m0 + p * mr;
          const int rows = static_cast<int>(std::min<index_t>(mr, m1 - i0));
          kernel_.fn(kl, ap + p * kl * mr, bpanel, c + i0 * ldc + j0, ldc, alpha, block_beta, rows, cols);
        }
      }
    }
  }

 private:
  index_t k_ = 0;
  index_t n_ = 0;
  index_t panels_ = 0;
  gemm_kernel kernel_;
  float_buffer buffer_;
};

/// C (m by n, leading dimension ldc) = alpha * op(A) * op(B) + beta * C, where op(A) is m by k
/// (A itself k by m when trans_a) and op(B) is k by n (B itself n by k when trans_b); row-major.
/// beta == 0 ignores C's old values (even NaN). Runs on `thread_count()` threads when large.
/// Scratch memory comes from `pool` when given.
inline void gemm(bool trans_a, bool trans_b, index_t m, index_t n, index_t k, float alpha, const float* a, index_t lda,
                 const float* b, index_t ldb, float beta, float* c, index_t ldc, simd_level level = cpu_simd_level(),
                 memory_pool* pool = nullptr) {
  if (m <= 0 || n <= 0) return;
  const double flops = 2.0 * double(m) * double(n) * double(k);
  const bool parallel = flops > 2.0e6 && thread_count() > 1 && !in_parallel_region();
  // Pack B in column chunks of at most ~16 MB so huge products do not double their memory.
  const index_t chunk_cols = std::max<index_t>(64, (index_t(1) << 22) / std::max<index_t>(k, 1) / 64 * 64);
  for (index_t c0 = 0; c0 < n; c0 += chunk_cols) {
    const index_t cn = std::min(chunk_cols, n - c0);
    const float* bchunk = trans_b ? b + c0 * ldb : b + c0;
    gemm_packed_b packed(trans_b, k, cn, bchunk, ldb, level, pool);
    const index_t mr = packed.kernel().mr;
    const index_t nr = packed.kernel().nr;
    // Tasks: blocks of rows and columns of C. Their sizes do not change the arithmetic.
    index_t mc = mr * std::max<index_t>(1, 120 / mr);
    index_t nc = nr * std::max<index_t>(1, 512 / nr);
    if (parallel) {
      const index_t want = 4 * thread_count();
      while (((m + mc - 1) / mc) * ((cn + nc - 1) / nc) < want && nc > nr) nc = std::max(nr, nc / 2 / nr * nr);
      while (((m + mc - 1) / mc) * ((cn + nc - 1) / nc) < want && mc > mr) mc = std::max(mr, mc / 2 / mr * mr);
    }
    const index_t mblocks = (m + mc - 1) / mc;
    const index_t nblocks = (cn + nc - 1) / nc;
    float* cchunk = c + c0;
    auto task = [&](std::size_t t, float_buffer& scratch) {
      const index_t bi = static_cast<index_t>(t) % mblocks;
      const index_t bj = static_cast<index_t>(t) / mblocks;
      const index_t i0 = bi * mc;
      const index_t j0 = bj * nc;
      packed.multiply(i0, std::min(m, i0 + mc), j0, std::min(cn, j0 + nc), trans_a, a, lda, alpha, beta, cchunk, ldc,
                      scratch);
    };
    const std::size_t tasks = static_cast<std::size_t>(mblocks * nblocks);
    if (parallel && tasks > 1) {
      parallel_for(0, tasks, [&](std::size_t t) {
        float_buffer scratch(pool);
        task(t, scratch);
      });
    } else {
      float_buffer scratch(pool);
      for (std::size_t t = 0; t < tasks; ++t) task(t, scratch);
    }
  }
}

/// Reference triple loop in double precision (for tests).
inline void gemm_reference(bool trans_a, bool trans_b, index_t m, index_t n, index_t k, float alpha, const float* a,
                           index_t lda, const float* b, index_t ldb, float beta, float* c, index_t ldc) {
  for (index_t i = 0; i < m; ++i)
    for (index_t j = 0; j < n; ++j) {
      double s = 0;
      for (index_t kk = 0; kk < k; ++kk)
        s += double(trans_a ? a[kk * lda + i] : a[i * lda + kk]) * double(trans_b ? b[j * ldb + kk] : b[kk * ldb + j]);
      const double old = beta == 0.0f ? 0.0 : double(beta) * c[i * ldc + j];
      c[i * ldc + j] = static_cast<float>(alpha * s + old);
    }
}

}  // namespace nn
}  // namespace geomhair
