#pragma once
/// \file strand_optimizer.hpp
/// The optimisation of the latent hair map: each iteration draws strands from the hair region,
/// decodes them, evaluates the volume, coverage, orientation and prior losses, and takes one
/// Adam step on the latent pyramid, with MultiStepLR decay.
///
/// Chain of one iteration (K strands of L points, C latent channels):
///   Z_k = pyramid(uv_k)            (bilinear lookups, latent_pyramid.hpp)
///   X_k = codec.decode(Z_k)        (root-local strand, strand_codec.hpp)
///   P_k = root_k + [t b n]_k · X_k (world points)
///   loss = w_v·volume(P) + w_c·chamfer(samples, P) + w_o·orientation(P) + w_p·prior(Z_LR)
/// and back: dX = [t b n]ᵀ·dP, dZ = codec.decode_backward(dX), d(pyramid) = lookupsᵀ·dZ — the
/// exact gradient of the loss (the nearest-neighbour choices are held fixed, as in any
/// Chamfer or nearest-guide loss).
///
/// Determinism and resuming: all randomness of iteration i comes from rng::stream(seed, i), the
/// strands of an iteration are a slice of a per-epoch permutation of the hair texels, and the
/// state is exactly (pyramid values, Adam moments, step count, iteration). `save_state` /
/// `load_state` give a run that continues bit-identically after an interruption.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../core/random.hpp"
#include "../core/stopwatch.hpp"
#include "chamfer_loss.hpp"
#include "distance_field.hpp"
#include "flat_adam.hpp"
#include "latent_map_model.hpp"
#include "latent_prior.hpp"
#include "latent_pyramid.hpp"
#include "orientation_loss.hpp"
#include "strand_codec.hpp"
#include "volume_loss.hpp"

namespace geomhair {

/// Roots and frames of the strands the optimiser may draw: one per hair texel.
struct strand_roots {
  point_rows positions;    ///< #N by 3
  point_rows t, b, n;      ///< #N by 3 frame axes (t = UV +u, n = normal, b = n × t)
  std::vector<double> uv;  ///< #N (u, v) pairs in [0, 1]^2
  std::size_t size() const { return std::size_t(positions.rows()); }
};

/// Settings of the optimisation (defaults: see the README's measurements).
struct strand_optimizer_params {
  long long iterations = 1500;
  int strands_per_iteration = 512;
  /// Adam's rate, the research code's 1e-3. On the free-latent pyramid 1e-2 was tried first;
  /// measured with `geomhair demo --style S --lr X` (400 iterations of 256 strands), 1e-3 gives
  /// F1 (3 mm, 30°) 0.689 vs 0.679 on straight and 0.630 vs 0.610 on wavy.
  double learning_rate = 1e-3;
  std::vector<long long> milestones = {900, 1200};  ///< MultiStepLR: lr·γ^(milestones passed)
  double gamma = 0.5;
  std::vector<int> latent_sizes = {8, 16, 32, 64, 128};
  double volume_weight = 1.0;
  double chamfer_weight = 1.0;
  double orientation_weight = 0.05;
  double prior_weight = 0.003;
  double alpha = 0.5;                       ///< 3D vs 2D orientation
  double orientation_max_distance = 0.025;  ///< × length scale: segments farther from the scan are not oriented
  std::size_t chamfer_samples = 8192;       ///< scan samples per iteration (drawn from the pool)
  std::uint64_t seed = 1;
};

/// The loss terms of one iteration (weighted; the `orientation_3d/2d` terms unweighted).
struct iteration_losses {
  long long iteration = 0;
  double learning_rate = 0;
  double total = 0, volume = 0, chamfer = 0, orientation = 0, prior = 0;
  double orientation_3d = 0, orientation_2d = 0;  ///< mean 1 − |cos| of each field (unweighted)
  double supervised_share = 0;                    ///< share of segments near enough to be oriented
};

/// Wall time of the parts of the iterations so far (seconds).
struct optimizer_timing {
  double decode = 0, volume = 0, chamfer = 0, orientation = 0, backward = 0, prior = 0, adam = 0;
};

/// What the losses see of the scan (non-owning; everything must outlive the optimiser).
struct strand_optimizer_inputs {
  const strand_codec* codec = nullptr;
  const distance_field* scan_distance = nullptr;
  const point_rows* scan_samples = nullptr;     ///< the Chamfer pool
  const orientation_field* field_3d = nullptr;  ///< may be null or empty
  const orientation_field* field_2d = nullptr;  ///< may be null or empty
  latent_prior* prior = nullptr;                ///< may be null
  const strand_roots* roots = nullptr;          ///< the hair texels
  int map_resolution = 256;                     ///< side of the hair map (for the prior's sampling)
  const std::vector<unsigned char>* hair_mask =
      nullptr;                               ///< map_resolution² texels, 1 in the hair region (for the prior)
  double length_scale = 1;                   ///< h: distances are measured in units of h
  latent_map_model* latent_model = nullptr;  ///< null: a pyramid of params.latent_sizes (the default)
};

/// The optimiser (see the file comment).
class strand_optimizer {
 public:
  strand_optimizer(const strand_optimizer_inputs& inputs, const strand_optimizer_params& params)
      : in_(inputs), params_(params) {
    if (!in_.codec || !in_.scan_distance || !in_.scan_samples || !in_.roots)
      throw error("the optimiser needs a codec, a distance field, scan samples and roots", "strand_optimizer");
    if (in_.roots->size() == 0) throw error("the hair region is empty", "strand_optimizer");
    if (params_.strands_per_iteration < 1 || params_.iterations < 0 || !(params_.learning_rate > 0) ||
        !(in_.length_scale > 0))
      throw error("invalid optimiser settings", "strand_optimizer");
    if (in_.latent_model) {
      if (in_.latent_model->channels() != in_.codec->latent_size())
        throw error("the latent model and the codec disagree on the latent size", "strand_optimizer");
      model_ = in_.latent_model;
    } else {
      own_ = std::make_unique<pyramid_latent_map>(in_.codec->latent_size(), params_.latent_sizes);
      model_ = own_.get();
    }
  }

  const strand_optimizer_params& params() const { return params_; }
  /// The latent map's model (the pyramid unless the inputs named another).
  latent_map_model& model() { return *model_; }
  /// The pyramid of the default model (throws for another model).
  latent_pyramid& latents() { return pyramid_model().pyramid(); }
  const latent_pyramid& latents() const { return pyramid_model().pyramid(); }
  long long iteration() const { return iteration_; }
  bool done() const { return iteration_ >= params_.iterations; }
  const std::vector<iteration_losses>& history() const { return history_; }
  const adam_state& optimizer_state() const { return pyramid_model().adam(); }
  const optimizer_timing& timing() const { return timing_; }

  /// The learning rate of iteration i (MultiStepLR).
  double learning_rate_at(long long i) const {
    int passed = 0;
    for (long long m : params_.milestones) passed += i >= m ? 1 : 0;
    return params_.learning_rate * std::pow(params_.gamma, passed);
  }

  /// The texels (indices into roots) iteration i draws: a slice of a per-epoch permutation.
  std::vector<std::size_t> strands_of_iteration(long long i) const {
    const std::size_t N = in_.roots->size();
    const std::size_t K = std::min<std::size_t>(std::size_t(params_.strands_per_iteration), N);
    std::vector<std::size_t> out;
    out.reserve(K);
    std::size_t start = std::size_t(i) * K;
    while (out.size() < K) {
      const std::size_t epoch = start / N, offset = start % N;
      const std::vector<std::size_t>& perm = permutation(epoch);
      const std::size_t take = std::min(K - out.size(), N - offset);
      out.insert(out.end(), perm.begin() + std::ptrdiff_t(offset), perm.begin() + std::ptrdiff_t(offset + take));
      start += take;
    }
    return out;
  }

  /// Decodes the strands at the given roots with the current latents: #K·L by 3 world points.
  point_rows decode(const strand_roots& roots, const std::vector<std::size_t>& which) {
    if (!evaluated_) model_->begin_iteration(), evaluated_ = true;
    strand_rows Z, X;
    latents_at(roots, which, Z);
    in_.codec->decode(Z, X);
    return to_world(roots, which, X);
  }

  /// One iteration; returns its losses (also appended to history()).
  iteration_losses step() {
    const long long i = iteration_;
    const strand_roots& roots = *in_.roots;
    const std::vector<std::size_t> which = strands_of_iteration(i);
    const int L = in_.codec->points_per_strand();
    const double h = in_.length_scale;

    stopwatch clock;
    model_->begin_iteration();
    evaluated_ = true;
    strand_rows Z, X;
    latents_at(roots, which, Z);
    in_.codec->decode(Z, X);
    const point_rows P = to_world(roots, which, X);
    point_rows dP = point_rows::Zero(P.rows(), 3);
    timing_.decode += clock.lap();

    iteration_losses out;
    out.iteration = i;
    out.learning_rate = learning_rate_at(i);
    // Volume (and the distances the orientation mask reuses).
    Eigen::VectorXd D;
    point_rows G;
    in_.scan_distance->distances(P, D, &G);
    if (params_.volume_weight != 0) out.volume = volume_loss(D, G, h, params_.volume_weight, dP).value;
    timing_.volume += clock.lap();
    // Coverage: a fresh subset of the sample pool.
    if (params_.chamfer_weight != 0 && in_.scan_samples->rows() > 0) {
      const point_rows S = draw_samples(i);
      out.chamfer = chamfer_loss(S, P, h, params_.chamfer_weight, dP).value;
    }
    timing_.chamfer += clock.lap();
    // Orientation.
    if (params_.orientation_weight != 0) {
      const orientation_field& f3 = in_.field_3d ? *in_.field_3d : no_field_;
      const orientation_field& f2 = in_.field_2d ? *in_.field_2d : no_field_;
      orientation_loss_params op;
      op.alpha = params_.alpha;
      op.max_distance = params_.orientation_max_distance * h;
      loss_term t3, t2;
      const loss_term t = orientation_loss(P, L, f3, f2, D, op, params_.orientation_weight, dP, &t3, &t2);
      out.orientation = t.value;
      out.orientation_3d = t3.value;
      out.orientation_2d = t2.value;
      out.supervised_share = double(t.terms) / double(std::max<std::size_t>(1, which.size() * std::size_t(L - 1)));
    }
    timing_.orientation += clock.lap();
    // Back to the latents.
    strand_rows dX(X.rows(), X.cols()), dZ;
    to_local_gradient(roots, which, dP, dX);
    in_.codec->decode_backward(Z, dX, dZ);
    model_->zero_gradient();
    for (std::size_t k = 0; k < which.size(); ++k) {
      const std::size_t r = which[k];
      model_->accumulate_gradient(roots.uv[2 * r], roots.uv[2 * r + 1], dZ.row(Eigen::Index(k)).data());
    }
    timing_.backward += clock.lap();
    // Prior on the strided low-resolution map.
    if (in_.prior && in_.prior->enabled() && params_.prior_weight != 0) out.prior = prior_step(i);
    timing_.prior += clock.lap();
    out.total = out.volume + out.chamfer + out.orientation + out.prior;
    model_->step(out.learning_rate);
    evaluated_ = false;
    timing_.adam += clock.lap();
    history_.push_back(out);
    ++iteration_;
    return out;
  }

  /// Restores a saved state (see the file comment); `history` may be shorter than iteration.
  void load_state(long long iteration, std::vector<float> values, adam_state adam,
                  std::vector<iteration_losses> history) {
    pyramid_latent_map& m = pyramid_model();
    if (values.size() != m.parameters() ||
        (adam.step > 0 && (adam.m.size() != values.size() || adam.v.size() != values.size())))
      throw error("the saved state does not match this optimiser's latent layout", "strand_optimizer::load_state");
    if (iteration < 0 || adam.step != iteration)
      throw error("inconsistent saved iteration count", "strand_optimizer::load_state");
    m.pyramid().values() = std::move(values);
    m.adam() = std::move(adam);
    evaluated_ = false;
    iteration_ = iteration;
    history_ = std::move(history);
  }

 private:
  pyramid_latent_map& pyramid_model() const {
    if (!own_) throw error("the optimiser's latent model is not the pyramid", "strand_optimizer");
    return *own_;
  }

  const std::vector<std::size_t>& permutation(std::size_t epoch) const {
    if (perm_epoch_ != epoch || perm_.empty()) {
      perm_.resize(in_.roots->size());
      std::iota(perm_.begin(), perm_.end(), std::size_t(0));
      rng r = rng::stream(params_.seed ^ 0x7065726dULL, epoch);
      r.shuffle(perm_.begin(), perm_.end());
      perm_epoch_ = epoch;
    }
    return perm_;
  }

  void latents_at(const strand_roots& roots, const std::vector<std::size_t>& which, strand_rows& Z) const {
    Z.resize(Eigen::Index(which.size()), model_->channels());
    parallel_for(
        0, which.size(),
        [&](std::size_t k) {
          const std::size_t r = which[k];
          model_->evaluate(roots.uv[2 * r], roots.uv[2 * r + 1], Z.row(Eigen::Index(k)).data());
        },
        64);
  }

  static point_rows to_world(const strand_roots& roots, const std::vector<std::size_t>& which, const strand_rows& X) {
    const Eigen::Index L = X.cols() / 3;
    point_rows P(Eigen::Index(which.size()) * L, 3);
    parallel_for(
        0, which.size(),
        [&](std::size_t k) {
          const Eigen::Index r = Eigen::Index(which[k]);
          const Eigen::RowVector3d o = roots.positions.row(r), t = roots.t.row(r), b = roots.b.row(r),
                                   n = roots.n.row(r);
          const float* x = X.row(Eigen::Index(k)).data();
          for (Eigen::Index j = 0; j < L; ++j)
            P.row(Eigen::Index(k) * L + j) =
                o + double(x[3 * j]) * t + double(x[3 * j + 1]) * b + double(x[3 * j + 2]) * n;
        },
        64);
    return P;
  }

  static void to_local_gradient(const strand_roots& roots, const std::vector<std::size_t>& which, const point_rows& dP,
                                strand_rows& dX) {
    const Eigen::Index L = dX.cols() / 3;
    parallel_for(
        0, which.size(),
        [&](std::size_t k) {
          const Eigen::Index r = Eigen::Index(which[k]);
          float* g = dX.row(Eigen::Index(k)).data();
          for (Eigen::Index j = 0; j < L; ++j) {
            const Eigen::RowVector3d d = dP.row(Eigen::Index(k) * L + j);
            g[3 * j] = float(d.dot(roots.t.row(r)));
            g[3 * j + 1] = float(d.dot(roots.b.row(r)));
            g[3 * j + 2] = float(d.dot(roots.n.row(r)));
          }
        },
        64);
  }

  point_rows draw_samples(long long i) const {
    const point_rows& pool = *in_.scan_samples;
    const std::size_t Q = std::min<std::size_t>(params_.chamfer_samples, std::size_t(pool.rows()));
    if (Q == std::size_t(pool.rows())) return pool;
    rng r = rng::stream(params_.seed ^ 0x63686d66ULL, std::uint64_t(i));
    point_rows S(Eigen::Index(Q), 3);
    for (std::size_t q = 0; q < Q; ++q)
      S.row(Eigen::Index(q)) = pool.row(Eigen::Index(r.below(std::uint64_t(pool.rows()))));
    return S;
  }

  double prior_step(long long i) {
    latent_prior& prior = *in_.prior;
    const int R = in_.map_resolution, lr = std::max(1, std::min(prior.resolution(), R));
    const int stride = std::max(1, R / lr);
    rng r = rng::stream(params_.seed ^ 0x7072696fULL, std::uint64_t(i));
    const int px = int(r.below(std::uint64_t(stride))), py = int(r.below(std::uint64_t(stride)));
    latent_grid grid;
    grid.width = grid.height = lr;
    grid.channels = model_->channels();
    grid.values.assign(std::size_t(lr) * std::size_t(lr) * std::size_t(grid.channels), 0.0f);
    std::vector<double> uv(std::size_t(lr) * std::size_t(lr) * 2);
    for (int y = 0; y < lr; ++y)
      for (int x = 0; x < lr; ++x) {
        const std::size_t c = std::size_t(y) * std::size_t(lr) + std::size_t(x);
        uv[2 * c] = (double(x * stride + px) + 0.5) / R;
        uv[2 * c + 1] = (double(y * stride + py) + 0.5) / R;
        model_->evaluate(uv[2 * c], uv[2 * c + 1], grid.values.data() + c * std::size_t(grid.channels));
      }
    if (in_.hair_mask && in_.hair_mask->size() == std::size_t(R) * std::size_t(R)) {
      grid.mask.resize(std::size_t(lr) * std::size_t(lr));
      for (int y = 0; y < lr; ++y)
        for (int x = 0; x < lr; ++x)
          grid.mask[std::size_t(y) * std::size_t(lr) + std::size_t(x)] =
              (*in_.hair_mask)[std::size_t(std::min(R - 1, y * stride + py)) * std::size_t(R) +
                               std::size_t(std::min(R - 1, x * stride + px))];
    }
    std::vector<float> g;
    const double value =
        prior.loss_and_gradient(grid, i, rng::stream(params_.seed ^ 0x6e6f6973ULL, std::uint64_t(i))(), g);
    if (g.size() != grid.values.size())
      throw error("the prior returned a gradient of the wrong size", "strand_optimizer");
    const float w = float(params_.prior_weight);
    for (std::size_t c = 0; c < std::size_t(lr) * std::size_t(lr); ++c) {
      float* gc = g.data() + c * std::size_t(grid.channels);
      for (int k = 0; k < grid.channels; ++k) gc[k] *= w;
      model_->accumulate_gradient(uv[2 * c], uv[2 * c + 1], gc);
    }
    return params_.prior_weight * value;
  }

  strand_optimizer_inputs in_;
  strand_optimizer_params params_;
  std::unique_ptr<pyramid_latent_map> own_;
  latent_map_model* model_ = nullptr;
  bool evaluated_ = false;
  long long iteration_ = 0;
  std::vector<iteration_losses> history_;
  orientation_field no_field_;
  optimizer_timing timing_;
  mutable std::vector<std::size_t> perm_;
  mutable std::size_t perm_epoch_ = ~std::size_t(0);
};

}  // namespace geomhair
