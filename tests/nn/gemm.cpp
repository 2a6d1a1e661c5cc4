// The packed GEMM against a double reference, on every SIMD level this CPU has, every
// transpose combination, edge sizes, beta, and thread-count independence.
#include "nn_test_util.hpp"

using namespace nn_test;

TEST_CASE("gemm matches the reference on all kernels and shapes") {
  const nn::index_t sizes[][3] = {{1, 1, 1}, {7, 5, 3}, {13, 17, 19}, {33, 48, 300}, {50, 70, 513}, {3, 200, 9}};
  std::vector<nn::simd_level> levels = {nn::simd_level::portable};
  if (nn::cpu_simd_level() >= nn::simd_level::avx2) levels.push_back(nn::simd_level::avx2);
  if (nn::cpu_simd_level() >= nn::simd_level::avx512) levels.push_back(nn::simd_level::avx512);
  for (auto level : levels)
    for (const auto& s : sizes)
      for (int ta = 0; ta < 2; ++ta)
        for (int tb = 0; tb < 2; ++tb)
          for (float beta : {0.0f, 0.5f}) {
            const nn::index_t m = s[0], n = s[1], k = s[2];
            nn::tensor a = random_tensor({m * k}, 1), b = random_tensor({k * n}, 2),
                       c = random_tensor({m * (n + 3)}, 3);
            nn::tensor r = c.clone();
            const nn::index_t lda = ta ? m : k, ldb = tb ? k : n, ldc = n + 3;
            nn::gemm(ta, tb, m, n, k, 1.5f, a.data(), lda, b.data(), ldb, beta, c.data(), ldc, level);
            nn::gemm_reference(ta, tb, m, n, k, 1.5f, a.data(), lda, b.data(), ldb, beta, r.data(), ldc);
            CAPTURE(nn::simd_level_name(level));
            CAPTURE(m);
            CAPTURE(n);
            CAPTURE(k);
            CHECK(rel_error(to_double(c), to_double(r)) < 1e-6);
          }
}

TEST_CASE("gemm gives the same bytes with 1 and 2 threads") {
  const nn::index_t m = 300, n = 70, k = 600;
  nn::tensor a = random_tensor({m, k}, 4), b = random_tensor({k, n}, 5), c1({m, n}), c2({m, n});
  const int before = geomhair::thread_count();
  geomhair::set_thread_count(1);
  nn::gemm(false, false, m, n, k, 1.0f, a.data(), k, b.data(), n, 0.0f, c1.data(), n);
  geomhair::set_thread_count(2);
  nn::gemm(false, false, m, n, k, 1.0f, a.data(), k, b.data(), n, 0.0f, c2.data(), n);
  geomhair::set_thread_count(before);
  CHECK(std::memcmp(c1.data(), c2.data(), sizeof(float) * m * n) == 0);
}
