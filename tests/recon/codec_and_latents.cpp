// The PCA strand codec, the latent pyramid's lookups and adjoint, and Adam.

#include "geomhair_test.hpp"

#include <geomhair/core/random.hpp>
#include <geomhair/recon/flat_adam.hpp>
#include <geomhair/recon/latent_pyramid.hpp>
#include <geomhair/recon/strand_codec.hpp>

namespace {

// Local strands from a 3-parameter family (length, bend, twist) plus noise: PCA must find a
// low-dimensional basis.
Eigen::MatrixXd family(int N, int L, std::uint64_t seed, double noise) {
  geomhair::rng r(seed);
  Eigen::MatrixXd X(N, 3 * L);
  for (int s = 0; s < N; ++s) {
    const double len = r.uniform(0.05, 0.3), bend = r.uniform(-2, 2), twist = r.uniform(-1, 1);
    for (int j = 0; j < L; ++j) {
      const double a = double(j) / (L - 1);
      X(s, 3 * j) = len * a * a * bend * 0.3 + noise * r.normal() * (j > 0);
      X(s, 3 * j + 1) = len * a * a * twist * 0.2 + noise * r.normal() * (j > 0);
      X(s, 3 * j + 2) = len * a + noise * r.normal() * (j > 0);
    }
  }
  return X;
}

}  // namespace

TEST_CASE("PCA codec: fit, encode, decode") {
  const int L = 20;
  const Eigen::MatrixXd X = family(500, L, 3, 0.0);
  geomhair::pca_fit_summary summary;
  const auto codec = geomhair::fit_pca_strand_codec(X, 8, &summary);
  CHECK(codec.latent_size() == 8);
  CHECK(codec.points_per_strand() == L);
  CHECK(summary.strands == 500);
  CHECK(summary.explained_variance > 0.999999);
  CHECK(summary.rms_error < 1e-5);
  // Components are ordered by variance and the latents of the data are unit-variance.
  for (int k = 1; k < 8; ++k) CHECK(codec.stddev()[k] <= codec.stddev()[k - 1]);
  geomhair::strand_rows x = X.cast<float>(), z, y;
  codec.encode(x, z);
  codec.decode(z, y);
  CHECK((y - x).cwiseAbs().maxCoeff() < 1e-4);
  const Eigen::VectorXf var = (z.rowwise() - z.colwise().mean()).colwise().squaredNorm() / float(z.rows() - 1);
  CHECK(var[0] == doctest::Approx(1.0).epsilon(1e-3));
  CHECK(var[1] == doctest::Approx(1.0).epsilon(1e-3));
  // Roots stay at the origin.
  CHECK(y.leftCols(3).cwiseAbs().maxCoeff() == 0.0f);
  // decode_backward is the transpose of the (linear) decoder.
  geomhair::rng r(1);
  geomhair::strand_rows dX(4, 3 * L), dZ;
  for (Eigen::Index i = 0; i < dX.size(); ++i) dX.data()[i] = float(r.normal());
  const geomhair::strand_rows z4 = z.topRows(4);
  codec.decode_backward(z4, dX, dZ);
  geomhair::strand_rows dz(4, 8);
  dz.setZero();
  for (int k = 0; k < 8; ++k) {
    geomhair::strand_rows zp = z4, zm = z4, yp, ym;
    zp.col(k).array() += 1e-2f;
    zm.col(k).array() -= 1e-2f;
    codec.decode(zp, yp);
    codec.decode(zm, ym);
    dz.col(k) = ((yp - ym).cwiseProduct(dX)).rowwise().sum() / 2e-2f;
  }
  CHECK((dz - dZ).cwiseAbs().maxCoeff() < 1e-2 * (1 + dZ.cwiseAbs().maxCoeff()));
  CHECK_THROWS_AS(geomhair::fit_pca_strand_codec(X, 3 * L - 2), geomhair::error);
  CHECK_THROWS_AS(codec.decode(geomhair::strand_rows(2, 5), y), geomhair::error);
}

TEST_CASE("PCA codec: noise beyond the kept components is what remains") {
  const Eigen::MatrixXd X = family(400, 12, 5, 1e-3);
  geomhair::pca_fit_summary summary;
  geomhair::fit_pca_strand_codec(X, 6, &summary);
  CHECK(summary.explained_variance < 1.0);
  CHECK(summary.explained_variance > 0.99);
  CHECK(summary.rms_error > 1e-4);
  CHECK(summary.rms_error < 3e-3);
}

TEST_CASE("latent pyramid: lookups interpolate, the adjoint is the transpose") {
  geomhair::latent_pyramid pyramid(3, {2, 4, 8});
  CHECK(pyramid.parameters() == 3 * (4 + 16 + 64));
  geomhair::rng r(2);
  for (float& v : pyramid.values()) v = float(r.normal());
  // A single finest level at the texel centres reproduces its cells.
  geomhair::latent_pyramid fine(2, {4});
  for (std::size_t i = 0; i < fine.values().size(); ++i) fine.values()[i] = float(i);
  float out[3];
  fine.evaluate((2 + 0.5) / 4, (1 + 0.5) / 4, out);
  CHECK(out[0] == doctest::Approx(2 * (1 * 4 + 2)));
  CHECK(out[1] == doctest::Approx(2 * (1 * 4 + 2) + 1));
  // Halfway between two cells: the mean.
  fine.evaluate(2.0 / 4, (1 + 0.5) / 4, out);
  CHECK(out[0] == doctest::Approx(0.5 * (2 * (4 + 1) + 2 * (4 + 2))));
  // <evaluate(x), g> = <x, adjoint(g)> for random x, g.
  std::vector<float> grad(pyramid.parameters(), 0.0f);
  double lhs = 0;
  for (int s = 0; s < 10; ++s) {
    const double u = r.uniform(), v = r.uniform();
    float z[3], g[3];
    for (float& x : g) x = float(r.normal());
    pyramid.evaluate(u, v, z);
    for (int c = 0; c < 3; ++c) lhs += double(z[c]) * g[c];
    pyramid.accumulate_gradient(u, v, g, grad.data());
  }
  double rhs = 0;
  for (std::size_t i = 0; i < grad.size(); ++i) rhs += double(grad[i]) * pyramid.values()[i];
  CHECK(lhs == doctest::Approx(rhs).epsilon(1e-5));
  CHECK_THROWS_AS(geomhair::latent_pyramid(0, {4}), geomhair::error);
  CHECK_THROWS_AS(geomhair::latent_pyramid(3, {}), geomhair::error);
}

TEST_CASE("latent pyramid: set_finest puts latents at their texels and fills the rest") {
  geomhair::latent_pyramid pyramid(2, {2, 4});
  std::vector<double> uv = {0.125, 0.125, 0.875, 0.625};
  std::vector<float> Z = {1, 2, 3, 4};
  pyramid.set_finest(uv, Z);
  float out[2];
  pyramid.evaluate(0.125, 0.125, out);
  CHECK(out[0] == 1.0f);
  CHECK(out[1] == 2.0f);
  pyramid.evaluate(0.875, 0.625, out);
  CHECK(out[0] == 3.0f);
  // Coarse level zeroed; untouched cells copy a neighbour, so nothing is left at zero.
  for (std::size_t i = 0; i < 8; ++i) CHECK(pyramid.values()[i] == 0.0f);
  for (std::size_t i = 8; i < pyramid.parameters(); ++i) CHECK(pyramid.values()[i] != 0.0f);
}

TEST_CASE("Adam: matches the PyTorch formula step by step") {
  std::vector<float> x = {1.0f, -2.0f, 0.5f};
  geomhair::adam_state s;
  double m[3] = {0, 0, 0}, v[3] = {0, 0, 0}, xr[3] = {1.0, -2.0, 0.5};
  for (int t = 1; t <= 5; ++t) {
    std::vector<float> g = {float(0.3 * t), float(-1.0), float(0.01 * t * t)};
    geomhair::adam_step(x, g, s, 0.1);
    for (int i = 0; i < 3; ++i) {
      m[i] = 0.9 * m[i] + 0.1 * g[std::size_t(i)];
      v[i] = 0.999 * v[i] + 0.001 * double(g[std::size_t(i)]) * g[std::size_t(i)];
      const double mh = m[i] / (1 - std::pow(0.9, t)), vh = v[i] / (1 - std::pow(0.999, t));
      xr[i] -= 0.1 * mh / (std::sqrt(vh) + 1e-8);
    }
  }
  CHECK(s.step == 5);
  for (int i = 0; i < 3; ++i) CHECK(x[std::size_t(i)] == doctest::Approx(xr[i]).epsilon(1e-5));
  std::vector<float> bad = {1.0f};
  CHECK_THROWS_AS(geomhair::adam_step(x, bad, s, 0.1), geomhair::error);
}

#include <geomhair/recon/pca_codec_v0.hpp>

TEST_CASE("PCA codec: safetensors round trip and the embedded codec v0") {
  const Eigen::MatrixXd X = family(300, 10, 8, 1e-3);
  const auto codec = geomhair::fit_pca_strand_codec(X, 5, nullptr, "test-codec");
  const std::string bytes = geomhair::pca_codec_bytes(codec, {{"note", "hello"}});
  const auto back = geomhair::parse_pca_codec(bytes, "memory");
  CHECK(back.name() == "test-codec");
  CHECK(back.mean() == codec.mean());
  CHECK(back.basis() == codec.basis());
  CHECK(back.stddev() == codec.stddev());
  // Broken files: a clear error.
  CHECK_THROWS_AS(geomhair::parse_pca_codec(bytes.substr(0, bytes.size() / 2), "half"), geomhair::error);
  CHECK_THROWS_AS(geomhair::parse_pca_codec("", "empty"), geomhair::error);
  // The embedded codec: 64 components of 100-point strands whose roots stay at the origin.
  const auto v0 = geomhair::default_pca_codec();
  CHECK(v0.latent_size() == 64);
  CHECK(v0.points_per_strand() == 100);
  CHECK(v0.mean().head(3).cwiseAbs().maxCoeff() == 0.0f);
  for (int k = 1; k < 64; ++k) CHECK(v0.stddev()[k] <= v0.stddev()[k - 1]);
  // The mean strand grows away from the scalp (local +z is the normal).
  CHECK(v0.mean()[3 * 10 + 2] > 0.0f);
  // The embedding is base64 of the codec file itself.
  const std::string header = geomhair::pca_codec_header_text(bytes, "test");
  CHECK(header.find("GENERATED by `test`") != std::string::npos);
}

#include <geomhair/recon/unet_latent_map.hpp>

TEST_CASE("U-Net latent map: its lookups follow the network and steps fit targets") {
  geomhair::unet_latent_map_params p;
  p.resolution = 8;
  p.frequencies = 2;
  p.channels = {8, 16};
  p.norm_groups = 4;
  geomhair::unet_latent_map model(3, p);
  CHECK(model.channels() == 3);
  CHECK(model.parameters() > 100);
  const double uv[3][2] = {{0.2, 0.3}, {0.7, 0.4}, {0.5, 0.9}};
  const float target[3][3] = {{0.5f, -0.2f, 0.1f}, {-0.3f, 0.4f, 0.0f}, {0.2f, 0.2f, -0.5f}};
  auto loss = [&]() {
    model.begin_iteration();
    double l = 0;
    model.zero_gradient();
    for (int i = 0; i < 3; ++i) {
      float z[3], g[3];
      model.evaluate(uv[i][0], uv[i][1], z);
      for (int c = 0; c < 3; ++c) {
        l += 0.5 * double(z[c] - target[i][c]) * double(z[c] - target[i][c]);
        g[c] = z[c] - target[i][c];
      }
      model.accumulate_gradient(uv[i][0], uv[i][1], g);
    }
    return l;
  };
  const double first = loss();
  double last = first;
  for (int s = 0; s < 40; ++s) {
    model.step(1e-2);
    last = loss();
  }
  CHECK(last < 0.5 * first);
}

#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/primitives.hpp>
#include <geomhair/recon/cluster_decimate.hpp>

TEST_CASE("cluster decimation: a fine sphere to a target face count") {
  const geomhair::triangle_mesh sphere = geomhair::icosphere(5, 1.0);
  REQUIRE(sphere.F.rows() == 20480);
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  geomhair::cluster_decimate(sphere.V, sphere.F, 2000, V, F);
  CHECK(F.rows() > 1000);
  CHECK(F.rows() < 2700);
  for (Eigen::Index v = 0; v < V.rows(); ++v) CHECK(V.row(v).norm() == doctest::Approx(1.0).epsilon(0.03));
  const geomhair::HalfedgeMesh mesh(V, F);
  CHECK(mesh.num_faces() > 900);
  // Small meshes pass through.
  geomhair::cluster_decimate(sphere.V, sphere.F, 30000, V, F);
  CHECK(F.rows() == sphere.F.rows());
  CHECK_THROWS_AS(geomhair::cluster_decimate(sphere.V, sphere.F, 2, V, F), geomhair::error);
}
