#pragma once
/// \file vmath.hpp
/// Vectorised exp and sin over arrays (the transcendental parts of activations and softmax).
///
/// Cephes-style range reduction and minimax polynomials, accurate to about 2 ulp for exp and
/// 3e-7 absolute for sin; AVX-512 and AVX2 versions are chosen at run time (see gemm.hpp), the
/// scalar version evaluates the same polynomials. Other elementwise maths is written as plain
/// loops over fixed-size chunks that the compiler vectorises.

#include <cmath>
#include <cstdint>
#include <cstring>

#include "gemm.hpp"

namespace geomhair {
namespace nn {

namespace detail {

constexpr float exp_hi = 88.3762626647949f;
constexpr float exp_lo = -88.3762626647949f;
constexpr float log2e = 1.44269504088896341f;
constexpr float ln2_hi = 0.693359375f;
constexpr float ln2_lo = -2.12194440e-4f;
constexpr float exp_p0 = 1.9875691500E-4f;
constexpr float exp_p1 = 1.3981999507E-3f;
constexpr float exp_p2 = 8.3334519073E-3f;
constexpr float exp_p3 = 4.1665795894E-2f;
constexpr float exp_p4 = 1.6666665459E-1f;
constexpr float exp_p5 = 5.0000001201E-1f;

inline float exp_scalar(float x) {
  x = std::fmin(std::fmax(x, exp_lo), exp_hi);
  const float fx = std::floor(x * log2e + 0.5f);
  float r = x - fx * ln2_hi;
  r = r - fx * ln2_lo;
  float p = exp_p0;
  p = p * r + exp_p1;
  p = p * r + exp_p2;
  p = p * r + exp_p3;
  p = p * r + exp_p4;
  p = p * r + exp_p5;
  p = p * r * r + r + 1.0f;
  const std::int32_t n = static_cast<std::int32_t>(fx) + 127;
  const std::int32_t bits = n << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

// sin: reduce by pi/2 (three-part Cody-Waite), then the Cephes polynomials for sin and cos.
constexpr float two_over_pi = 0.636619772367581343f;
constexpr float pio2_1 = 1.5703125f;
constexpr float pio2_2 = 4.837512969970703125e-4f;
constexpr float pio2_3 = 7.54978995489188216e-8f;
constexpr float sin_c1 = -1.9515295891E-4f;
constexpr float sin_c2 = 8.3321608736E-3f;
constexpr float sin_c3 = -1.6666654611E-1f;
constexpr float cos_c1 = 2.443315711809948E-005f;
constexpr float cos_c2 = -1.388731625493765E-003f;
constexpr float cos_c3 = 4.166664568298827E-002f;
/// Beyond this the three-part reduction loses accuracy; such values go to std::sin.
constexpr float sin_reduce_limit = 8192.0f;

inline float sin_scalar(float x) {
  if (!(std::fabs(x) <= sin_reduce_limit)) return std::sin(x);
  const float q = std::nearbyint(x * two_over_pi);
  float r = x - q * pio2_1;
  r = r - q * pio2_2;
  r = r - q * pio2_3;
  const float z = r * r;
  const float s = ((sin_c1 * z + sin_c2) * z + sin_c3) * z * r + r;
  const float c = ((cos_c1 * z + cos_c2) * z + cos_c3) * z * z - 0.5f * z + 1.0f;
  const int k = static_cast<int>(static_cast<std::int64_t>(q) & 3);
  return k == 0 ? s : k == 1 ? c : k == 2 ? -s : -c;
}

#if GEOMHAIR_NN_X86
// GCC 12 reports its own _mm512_undefined_* placeholders inside the intrinsics as "maybe
// uninitialized" once they are inlined here; the values are never read.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
__attribute__((target("avx2,fma"))) inline __m256 exp_avx2(__m256 x) {
  x = _mm256_min_ps(_mm256_max_ps(x, _mm256_set1_ps(exp_lo)), _mm256_set1_ps(exp_hi));
  const __m256 fx = _mm256_floor_ps(_mm256_fmadd_ps(x, _mm256_set1_ps(log2e), _mm256_set1_ps(0.5f)));
  __m256 r = _mm256_fnmadd_ps(fx, _mm256_set1_ps(ln2_hi), x);
  r = _mm256_fnmadd_ps(fx, _mm256_set1_ps(ln2_lo), r);
  __m256 p = _mm256_set1_ps(exp_p0);
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(exp_p1));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(exp_p2));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(exp_p3));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(exp_p4));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(exp_p5));
  p = _mm256_fmadd_ps(_mm256_mul_ps(p, r), r, _mm256_add_ps(r, _mm256_set1_ps(1.0f)));
  const __m256i n = _mm256_add_epi32(_mm256_cvtps_epi32(fx), _mm256_set1_epi32(127));
  return _mm256_mul_ps(p, _mm256_castsi256_ps(_mm256_slli_epi32(n, 23)));
}
__attribute__((target("avx2,fma"))) inline void exp_array_avx2(const float* x, float* y, index_t n) {
  index_t i = 0;
  for (; i + 8 <= n; i += 8) _mm256_storeu_ps(y + i, exp_avx2(_mm256_loadu_ps(x + i)));
  for (; i < n; ++i) y[i] = exp_scalar(x[i]);
}
__attribute__((target("avx512f"))) inline __m512 exp_avx512(__m512 x) {
  x = _mm512_min_ps(_mm512_max_ps(x, _mm512_set1_ps(exp_lo)), _mm512_set1_ps(exp_hi));
  const __m512 fx = _mm512_roundscale_ps(_mm512_fmadd_ps(x, _mm512_set1_ps(log2e), _mm512_set1_ps(0.5f)),
                                         _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
  __m512 r = _mm512_fnmadd_ps(fx, _mm512_set1_ps(ln2_hi), x);
  r = _mm512_fnmadd_ps(fx, _mm512_set1_ps(ln2_lo), r);
  __m512 p = _mm512_set1_ps(exp_p0);
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(exp_p1));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(exp_p2));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(exp_p3));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(exp_p4));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(exp_p5));
  p = _mm512_fmadd_ps(_mm512_mul_ps(p, r), r, _mm512_add_ps(r, _mm512_set1_ps(1.0f)));
  const __m512i n = _mm512_add_epi32(_mm512_cvtps_epi32(fx), _mm512_set1_epi32(127));
  return _mm512_mul_ps(p, _mm512_castsi512_ps(_mm512_slli_epi32(n, 23)));
}
__attribute__((target("avx512f"))) inline void exp_array_avx512(const float* x, float* y, index_t n) {
  index_t i = 0;
  for (; i + 16 <= n; i += 16) _mm512_storeu_ps(y + i, exp_avx512(_mm512_loadu_ps(x + i)));
  if (i < n) {
    const __mmask16 m = static_cast<__mmask16>((1u << (n - i)) - 1u);
    _mm512_mask_storeu_ps(y + i, m, exp_avx512(_mm512_maskz_loadu_ps(m, x + i)));
  }
}

__attribute__((target("avx2,fma"))) inline void sin_array_avx2(const float* x, float* y, index_t n) {
  index_t i = 0;
  const __m256 limit = _mm256_set1_ps(sin_reduce_limit);
  const __m256 sign_mask = _mm256_set1_ps(-0.0f);
  for (; i + 8 <= n; i += 8) {
    const __m256 v = _mm256_loadu_ps(x + i);
    const __m256 a = _mm256_andnot_ps(sign_mask, v);
    if (_mm256_movemask_ps(_mm256_cmp_ps(a, limit, _CMP_NLE_UQ)) != 0) {
      for (int j = 0; j < 8; ++j) y[i + j] = sin_scalar(x[i + j]);
      continue;
    }
    const __m256 q =
        _mm256_round_ps(_mm256_mul_ps(v, _mm256_set1_ps(two_over_pi)), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    __m256 r = _mm256_fnmadd_ps(q, _mm256_set1_ps(pio2_1), v);
    r = _mm256_fnmadd_ps(q, _mm256_set1_ps(pio2_2), r);
    r = _mm256_fnmadd_ps(q, _mm256_set1_ps(pio2_3), r);
    const __m256 z = _mm256_mul_ps(r, r);
    __m256 s = _mm256_fmadd_ps(_mm256_set1_ps(sin_c1), z, _mm256_set1_ps(sin_c2));
    s = _mm256_fmadd_ps(s, z, _mm256_set1_ps(sin_c3));
    s = _mm256_fmadd_ps(_mm256_mul_ps(s, z), r, r);
    __m256 c = _mm256_fmadd_ps(_mm256_set1_ps(cos_c1), z, _mm256_set1_ps(cos_c2));
    c = _mm256_fmadd_ps(c, z, _mm256_set1_ps(cos_c3));
    c = _mm256_fmadd_ps(_mm256_mul_ps(c, z), z, _mm256_fnmadd_ps(_mm256_set1_ps(0.5f), z, _mm256_set1_ps(1.0f)));
    const __m256i k = _mm256_cvtps_epi32(q);
    const __m256i odd = _mm256_and_si256(k, _mm256_set1_epi32(1));
    const __m256i neg = _mm256_and_si256(k, _mm256_set1_epi32(2));
    const __m256 use_cos = _mm256_castsi256_ps(_mm256_cmpeq_epi32(odd, _mm256_set1_epi32(1)));
    __m256 res = _mm256_blendv_ps(s, c, use_cos);
    const __m256 flip = _mm256_castsi256_ps(_mm256_slli_epi32(neg, 30));
    res = _mm256_xor_ps(res, flip);
    _mm256_storeu_ps(y + i, res);
  }
  for (; i < n; ++i) y[i] = sin_scalar(x[i]);
}
__attribute__((target("avx512f"))) inline void sin_array_avx512(const float* x, float* y, index_t n) {
  index_t i = 0;
  const __m512 limit = _mm512_set1_ps(sin_reduce_limit);
  for (; i + 16 <= n; i += 16) {
    const __m512 v = _mm512_loadu_ps(x + i);
    const __m512 a = _mm512_abs_ps(v);
    // NaN or beyond the reduction's range: the scalar path (which defers to std::sin).
    if (_mm512_cmp_ps_mask(a, limit, _CMP_NLE_UQ) != 0) {
      for (int j = 0; j < 16; ++j) y[i + j] = sin_scalar(x[i + j]);
      continue;
    }
    const __m512 q = _mm512_roundscale_ps(_mm512_mul_ps(v, _mm512_set1_ps(two_over_pi)),
                                          _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    __m512 r = _mm512_fnmadd_ps(q, _mm512_set1_ps(pio2_1), v);
    r = _mm512_fnmadd_ps(q, _mm512_set1_ps(pio2_2), r);
    r = _mm512_fnmadd_ps(q, _mm512_set1_ps(pio2_3), r);
    const __m512 z = _mm512_mul_ps(r, r);
    __m512 s = _mm512_fmadd_ps(_mm512_set1_ps(sin_c1), z, _mm512_set1_ps(sin_c2));
    s = _mm512_fmadd_ps(s, z, _mm512_set1_ps(sin_c3));
    s = _mm512_fmadd_ps(_mm512_mul_ps(s, z), r, r);
    __m512 c = _mm512_fmadd_ps(_mm512_set1_ps(cos_c1), z, _mm512_set1_ps(cos_c2));
    c = _mm512_fmadd_ps(c, z, _mm512_set1_ps(cos_c3));
    c = _mm512_fmadd_ps(_mm512_mul_ps(c, z), z, _mm512_fnmadd_ps(_mm512_set1_ps(0.5f), z, _mm512_set1_ps(1.0f)));
    const __m512i k = _mm512_cvtps_epi32(q);
    const __mmask16 use_cos = _mm512_test_epi32_mask(k, _mm512_set1_epi32(1));
    __m512 res = _mm512_mask_blend_ps(use_cos, s, c);
    const __m512i flip = _mm512_slli_epi32(_mm512_and_si512(k, _mm512_set1_epi32(2)), 30);
    res = _mm512_castsi512_ps(_mm512_xor_si512(_mm512_castps_si512(res), flip));
    _mm512_storeu_ps(y + i, res);
  }
  for (; i < n; ++i) y[i] = sin_scalar(x[i]);
}
__attribute__((target("avx2,fma"))) inline void multiply_add_avx2(float* acc, const float* x, const float* w,
                                                                  index_t n) {
  index_t i = 0;
  for (; i + 8 <= n; i += 8)
    _mm256_storeu_ps(acc + i,
                     _mm256_fmadd_ps(_mm256_loadu_ps(x + i), _mm256_loadu_ps(w + i), _mm256_loadu_ps(acc + i)));
  for (; i < n; ++i) acc[i] = std::fma(x[i], w[i], acc[i]);
}
__attribute__((target("avx512f"))) inline void multiply_add_avx512(float* acc, const float* x, const float* w,
                                                                   index_t n) {
  index_t i = 0;
  for (; i + 16 <= n; i += 16)
    _mm512_storeu_ps(acc + i,
                     _mm512_fmadd_ps(_mm512_loadu_ps(x + i), _mm512_loadu_ps(w + i), _mm512_loadu_ps(acc + i)));
  if (i < n) {
    const __mmask16 m = static_cast<__mmask16>((1u << (n - i)) - 1u);
    _mm512_mask_storeu_ps(acc + i, m,
                          _mm512_fmadd_ps(_mm512_maskz_loadu_ps(m, x + i), _mm512_maskz_loadu_ps(m, w + i),
                                          _mm512_maskz_loadu_ps(m, acc + i)));
  }
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

}  // namespace detail

/// acc[i] += x[i]·w[i] for i < n (fused on SIMD levels; the portable loop rounds twice).
inline void multiply_add(float* acc, const float* x, const float* w, index_t n, simd_level level = cpu_simd_level()) {
#if GEOMHAIR_NN_X86
  if (level == simd_level::avx512) return detail::multiply_add_avx512(acc, x, w, n);
  if (level == simd_level::avx2) return detail::multiply_add_avx2(acc, x, w, n);
#else
  (void)level;
#endif
  for (index_t i = 0; i < n; ++i) acc[i] += x[i] * w[i];
}

/// y[i] = exp(x[i]) for i < n (x and y may be the same array).
inline void exp_array(const float* x, float* y, index_t n, simd_level level = cpu_simd_level()) {
#if GEOMHAIR_NN_X86
  if (level == simd_level::avx512) return detail::exp_array_avx512(x, y, n);
  if (level == simd_level::avx2) return detail::exp_array_avx2(x, y, n);
#else
  (void)level;
#endif
  for (index_t i = 0; i < n; ++i) y[i] = detail::exp_scalar(x[i]);
}

/// y[i] = sin(x[i]) for i < n (x and y may be the same array).
inline void sin_array(const float* x, float* y, index_t n, simd_level level = cpu_simd_level()) {
#if GEOMHAIR_NN_X86
  if (level == simd_level::avx512) return detail::sin_array_avx512(x, y, n);
  if (level == simd_level::avx2) return detail::sin_array_avx2(x, y, n);
#else
  (void)level;
#endif
  for (index_t i = 0; i < n; ++i) y[i] = detail::sin_scalar(x[i]);
}

}  // namespace nn
}  // namespace geomhair
