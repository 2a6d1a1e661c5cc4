// TEED in the 2D guides (issue 15): labels from strands on a scene with a known answer, the
// streamed training data, teed-train's step (loss goes down, same bytes twice and after a
// resume), the detector, the PyTorch converter's round trip and the shipped weights.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <geomhair/core/file_io.hpp>
#include <geomhair/recon/teed_train.hpp>

#include "geomhair_test.hpp"

namespace {

// Small, fast data settings (coarse scans of few strands, small views).
geomhair::teed_data_params tiny_data(int size) {
  geomhair::teed_data_params p;
  p.size = size;
  p.strands = 300;
  p.points = 16;
  p.voxel = 0.006;
  return p;
}

geomhair::strand_set line_strand(double y, double z, double x0, double x1, int n) {
  geomhair::strand_set s;
  s.points.resize(n, 3);
  for (int i = 0; i < n; ++i) s.points.row(i) << x0 + (x1 - x0) * i / (n - 1), y, z;
  s.counts = {n};
  return s;
}

}  // namespace

TEST_CASE("teed labels: visible strands under a plane become one-pixel lines along them, hidden ones none") {
  // A square facing the camera (z = 0) and four horizontal strands: three just under the
  // surface (visible), one far behind it (hidden by the tolerance).
  Eigen::MatrixXd V(4, 3);
  V << -1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0;
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 0, 2, 3;
  const geomhair::camera cam =
      geomhair::look_at(Eigen::Vector3d(0, 0, 3), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY(), 40, 64, 64);
  geomhair::headlight_renderer renderer;
  renderer.render(V, F, Eigen::MatrixXd(), cam);
  geomhair::strand_set strands;
  strands.points.resize(0, 3);
  const double ys[4] = {0.4, 0.0, -0.4, -0.7}, zs[4] = {-0.01, -0.01, -0.01, -0.5};
  for (int k = 0; k < 4; ++k) {
    const geomhair::strand_set l = line_strand(ys[k], zs[k], -0.8, 0.8, 17);
    Eigen::MatrixXd P(strands.points.rows() + l.points.rows(), 3);
    P << strands.points, l.points;
    strands.points = P;
    strands.counts.push_back(17);
  }
  const geomhair::float_image label = geomhair::teed_strand_label(strands, cam, renderer.buffers, 0.05);
  REQUIRE(label.width == 64);
  REQUIRE(label.height == 64);
  double rows[4], x_lo = 1e9, x_hi = -1e9;
  for (int k = 0; k < 4; ++k) rows[k] = cam.project(Eigen::Vector3d(0, ys[k], zs[k])).y();
  for (int k = 0; k < 3; ++k) {
    x_lo = std::min(x_lo, cam.project(Eigen::Vector3d(-0.8, ys[k], zs[k])).x());
    x_hi = std::max(x_hi, cam.project(Eigen::Vector3d(0.8, ys[k], zs[k])).x());
  }
  // Every label pixel lies on a visible strand's row (within a pixel and a half of its centre).
  int on = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      if (label(x, y) == 0.0f) continue;
      ++on;
      bool near_visible = false;
      for (int k = 0; k < 3; ++k) near_visible = near_visible || std::abs(y + 0.5 - rows[k]) <= 1.5;
      CAPTURE(x);
      CAPTURE(y);
      CHECK(near_visible);
    }
  CHECK(on > 0);
  // Each visible strand is found along its length (one pixel per column), the hidden one nowhere.
  for (int k = 0; k < 4; ++k) {
    int columns = 0, total = 0;
    for (int x = int(std::ceil(x_lo)) + 3; x < int(x_hi) - 3; ++x) {
      ++total;
      int hits = 0;
      for (int y = 0; y < 64; ++y)
        if (label(x, y) > 0 && std::abs(y + 0.5 - rows[k]) <= 1.5) ++hits;
      columns += hits >= 1;
      if (k < 3) CHECK(hits <= 1);
    }
    CAPTURE(k);
    if (k < 3) CHECK(columns >= 0.9 * total);
    else CHECK(columns == 0);
  }
}

TEST_CASE("teed training views: a render, a thin label inside the silhouette, the same for the same seed") {
  const geomhair::teed_data_params p = tiny_data(64);
  const geomhair::teed_scene scene = geomhair::make_teed_scene(3, 0, p);
  REQUIRE(scene.F.rows() > 0);
  geomhair::rng r1 = geomhair::rng::stream(1, 2), r2 = geomhair::rng::stream(1, 2);
  const geomhair::teed_view a = geomhair::make_teed_view(scene, r1, p), b = geomhair::make_teed_view(scene, r2, p);
  REQUIRE(a.render.width == 64);
  CHECK(a.render.data == b.render.data);
  CHECK(a.label.data == b.label.data);
  double lit = 0, lines = 0, outside = 0;
  for (std::size_t i = 0; i < a.label.data.size(); ++i) {
    lit += a.render.data[i] > 0;
    lines += a.label.data[i] > 0;
    outside += a.label.data[i] > 0 && !(a.render.data[i] > 0);
  }
  MESSAGE("render covers " << lit << " px, label " << lines << " px");
  CHECK(lit > 0.2 * 64 * 64);
  CHECK(lines > 0.005 * lit);
  CHECK(lines < 0.3 * lit);
  CHECK(outside <= 0.02 * lines);
}

TEST_CASE("teed-train's step: the loss goes down, the same bytes after a resume") {
  geomhair::teed_train_params p;
  p.steps = 40;
  p.batch = 2;
  p.views_per_scene = 40;
  p.lr = 1e-2;
  p.warmup = 2;
  p.seed = 5;
  p.data = tiny_data(32);
  geomhair::teed_scene_cache cache;
  const geomhair::teed_batch fixed = geomhair::teed_make_batch(p.seed, 0, 4, p.views_per_scene, p.data, cache);
  const geomhair::teed_loss_inputs in = geomhair::teed_make_loss_inputs(fixed.labels, fixed.n, fixed.size, fixed.size);
  auto fixed_loss = [&](const geomhair::teed_model& m) {
    geomhair::nn::tape t;
    geomhair::nn::no_grad guard(t);
    return double(geomhair::teed_loss(m.net(t.input(fixed.input)), in).item());
  };
  geomhair::teed_train_state a = geomhair::start_teed_training(p);
  const double before = fixed_loss(*a.model);
  std::string half;
  while (a.step < p.steps) {
    geomhair::teed_train_step(a, p, cache);
    if (a.step == 20) half = geomhair::teed_checkpoint_bytes(a, p);
  }
  const double after = fixed_loss(*a.model);
  MESSAGE("loss on a fixed batch " << before << " -> " << after << " after " << p.steps << " steps");
  CHECK(after < 0.99 * before);  // (slow at first: the fused map is smish(.) >= -0.31, so its probability >= 0.42)
  // Resumed from the step-20 checkpoint (a fresh cache: the scene is remade).
  geomhair::teed_train_state b = geomhair::load_teed_checkpoint(half, p, "half");
  CHECK(b.step == 20);
  geomhair::teed_scene_cache other;
  while (b.step < p.steps) geomhair::teed_train_step(b, p, other);
  CHECK(geomhair::teed_checkpoint_bytes(a, p) == geomhair::teed_checkpoint_bytes(b, p));
  // Other settings are refused.
  geomhair::teed_train_params q = p;
  q.lr = 1e-3;
  CHECK_THROWS_WITH_AS(geomhair::load_teed_checkpoint(half, q, "half"), doctest::Contains("train_lr"), geomhair::error);
}

TEST_CASE("the teed detector: a probability map of the image's size, batches give each image's map") {
  const geomhair::teed_model model(7);
  geomhair::float_image a(20, 12, 1, 0.0f), b(20, 12, 1, 0.0f);
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 20; ++x) {
      a(x, y) = (x / 3) % 2 ? 0.8f : 0.2f;
      b(x, y) = float(y) / 11.0f;
    }
  const geomhair::edge_detector d = geomhair::teed_detector(std::make_shared<geomhair::teed_model>(7));
  const geomhair::edge_response r = d(a);
  geomhair::validate_edge_response(r, 20, 12);
  for (float v : r.strength.data) CHECK((v > 0.0f && v < 1.0f));
  const std::vector<geomhair::float_image> both = geomhair::teed_edge_maps(model, {&a, &b});
  REQUIRE(both.size() == 2);
  auto max_diff = [](const geomhair::float_image& u, const geomhair::float_image& v) {
    double d = 0;
    for (std::size_t i = 0; i < u.data.size(); ++i) d = std::max(d, double(std::abs(u.data[i] - v.data[i])));
    return d;
  };
  CHECK(max_diff(both[0], r.strength) < 1e-6);
  CHECK(max_diff(both[1], geomhair::teed_edge_maps(model, {&b})[0]) < 1e-6);
}

TEST_CASE("python/teed_convert.py: a PyTorch TEED's .pth gives geomhair the same outputs (1e-5)") {
  GEOMHAIR_REQUIRE_PYTHON("torch numpy");
  geomhair_test::temp_dir dir("teed_convert");
  const std::string src = geomhair_test::source_dir();
  std::string out;
  const int rc =
      geomhair_test::run("'" + geomhair_test::python() + "' '" + src + "/tests/teed/teed_convert_peer.py' '" + src +
                             "/python/teed_convert.py' '" + dir.str() + "'",
                         &out);
  INFO(out);
  REQUIRE(rc == 0);
  const auto model = geomhair::load_teed_model(geomhair::read_file(dir / "teed.safetensors"), "converted");
  const geomhair::nn::safetensors_content io = geomhair::nn::read_safetensors(dir / "io.safetensors");
  const geomhair::nn::tensor* x = io.find("x");
  const geomhair::nn::tensor* y = io.find("y");
  REQUIRE(x);
  REQUIRE(y);
  geomhair::nn::tape t;
  geomhair::nn::no_grad guard(t);
  const geomhair::nn::var ours = geomhair::nn::concat(model->net(t.input(*x)), -1);
  REQUIRE(ours.shape() == y->shape());
  double diff = 0, scale = 0;
  for (geomhair::nn::index_t i = 0; i < y->numel(); ++i) {
    diff = std::max(diff, double(std::abs(ours.value().data()[i] - y->data()[i])));
    scale = std::max(scale, double(std::abs(y->data()[i])));
  }
  MESSAGE("max |ours - torch| = " << diff << " (outputs up to " << scale << ")");
  CHECK(diff <= 1e-5 * std::max(1.0, scale));
  // A file that is not TEED's: one line naming it.
  geomhair_test::write_text(dir / "bad.pth", "not a checkpoint");
  const int bad = geomhair_test::run("'" + geomhair_test::python() + "' '" + src + "/python/teed_convert.py' '" +
                                         (dir / "bad.pth") + "' '" + (dir / "bad.safetensors") + "'",
                                     &out);
  CHECK(bad == 1);
  CHECK(out.find("bad.pth") != std::string::npos);
}

TEST_CASE("the shipped TEED weights load and reproduce their recorded validation figure") {
  const std::string path = geomhair_test::source_dir() + "/models/teed.safetensors";
  if (!std::filesystem::exists(path)) GEOMHAIR_SKIP("no models/teed.safetensors in this checkout");
  const auto model = geomhair::load_teed_model(geomhair::read_file(path), path);
  // models/README.md: held-out views of small coarse scenes (this test's settings; teed-train's
  // own figure, on full-size scenes, is there too).
  const geomhair::teed_validation_result v = geomhair::teed_validation(*model, 4, 4, tiny_data(64));
  MESSAGE("fused loss " << v.fused_loss << ", best F1 " << v.best_f1 << " at " << v.threshold);
  const geomhair::teed_model untrained(1);
  const geomhair::teed_validation_result u = geomhair::teed_validation(untrained, 4, 4, tiny_data(64));
  MESSAGE("untrained: fused loss " << u.fused_loss << ", best F1 " << u.best_f1);
  CHECK(v.best_f1 == doctest::Approx(0.4771).epsilon(1e-3));
  CHECK(v.fused_loss == doctest::Approx(0.5277).epsilon(1e-3));
  CHECK(v.best_f1 > u.best_f1 + 0.05);
}
