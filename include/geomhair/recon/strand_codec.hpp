#pragma once
/// \file strand_codec.hpp
/// Strand codecs: a latent vector per texel decoded into a root-local strand of L points.
///
/// A codec is what the optimiser sees of the strand model. It maps a batch of latents Z
/// (#K by C) to local strands X (#K by 3L: point j of strand k is X(k, 3j..3j+2), in the root
/// frame (t, b, n) of strand_frames.hpp, point 0 at the root), and back-propagates dLoss/dX to
/// dLoss/dZ. The reconstruction never looks inside, so a learned decoder replaces the PCA codec
/// without touching the optimiser.
///
/// `pca_strand_codec` (v0) is linear: X = 1·meanᵀ + Z·basisᵀ, with the basis columns scaled by
/// the standard deviation of their component on the training strands, so that the latents of
/// typical strands are about unit-variance (one Adam step size fits every component).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "../core/error.hpp"
#include "../core/parallel.hpp"

namespace geomhair {

/// Row-major float matrix: one strand (or one latent) per row.
using strand_rows = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The interface between latents and strands (see the file comment).
class strand_codec {
 public:
  virtual ~strand_codec() = default;
  /// C, the size of a latent vector.
  virtual int latent_size() const = 0;
  /// L, points per decoded strand (root included).
  virtual int points_per_strand() const = 0;
  /// Z  #K by C latents; X  #K by 3L local strands (resized).
  virtual void decode(const strand_rows& Z, strand_rows& X) const = 0;
  /// dZ (#K by C, resized) = dLoss/dZ given dX = dLoss/dX (#K by 3L) at the latents Z.
  virtual void decode_backward(const strand_rows& Z, const strand_rows& dX, strand_rows& dZ) const = 0;
  /// Latents whose decoding is close to the local strands X (#K by 3L): the codec's encoder,
  /// used to start the optimisation from traced strands.
  virtual void encode(const strand_rows& X, strand_rows& Z) const = 0;
  /// A short name for reports ("pca-v0", ...).
  virtual std::string name() const = 0;
};

/// The linear PCA codec (see the file comment).
class pca_strand_codec final : public strand_codec {
 public:
  pca_strand_codec() = default;
  /// \param mean    3L local mean strand (point 0 is the root, zero)
  /// \param basis   3L by C scaled principal directions (column k = unit direction · stddev k)
  /// \param stddev  C standard deviations of the components on the training set
  pca_strand_codec(Eigen::VectorXf mean, Eigen::MatrixXf basis, Eigen::VectorXf stddev, std::string name = "pca")
      : mean_(std::move(mean)), basis_(std::move(basis)), stddev_(std::move(stddev)), name_(std::move(name)) {
    if (mean_.size() < 6 || mean_.size() % 3 != 0 || basis_.rows() != mean_.size() || basis_.cols() < 1 ||
        stddev_.size() != basis_.cols())
      throw error("the PCA codec's mean, basis and standard deviations have inconsistent sizes", "PCA codec " + name_);
    if (!mean_.allFinite() || !basis_.allFinite() || !stddev_.allFinite())
      throw error("the PCA codec holds values that are not finite", "PCA codec " + name_);
    // Least-squares encoder: Z = (X - mean) · pinv(basis)ᵀ, with pinv from the normal equations
    // (the columns are orthogonal up to rounding, so this is well conditioned).
    const Eigen::MatrixXd B = basis_.cast<double>();
    const Eigen::MatrixXd gram = B.transpose() * B;
    encoder_ = (gram.ldlt().solve(B.transpose())).transpose().cast<float>();
  }

  int latent_size() const override { return int(basis_.cols()); }
  int points_per_strand() const override { return int(mean_.size() / 3); }
  std::string name() const override { return name_; }

  void decode(const strand_rows& Z, strand_rows& X) const override {
    check_latents(Z, "pca_strand_codec::decode");
    X.resize(Z.rows(), mean_.size());
    X.noalias() = Z * basis_.transpose();
    X.rowwise() += mean_.transpose();
  }
  void decode_backward(const strand_rows& Z, const strand_rows& dX, strand_rows& dZ) const override {
    check_latents(Z, "pca_strand_codec::decode_backward");
    if (dX.rows() != Z.rows() || dX.cols() != mean_.size())
      throw error("dX has the wrong shape", "pca_strand_codec::decode_backward");
    dZ.resize(dX.rows(), basis_.cols());
    dZ.noalias() = dX * basis_;
  }
  void encode(const strand_rows& X, strand_rows& Z) const override {
    if (X.cols() != mean_.size()) throw error("X has the wrong width", "pca_strand_codec::encode");
    Z.resize(X.rows(), basis_.cols());
    Z.noalias() = (X.rowwise() - mean_.transpose()) * encoder_;
  }

  const Eigen::VectorXf& mean() const { return mean_; }
  const Eigen::MatrixXf& basis() const { return basis_; }
  const Eigen::VectorXf& stddev() const { return stddev_; }

 private:
  void check_latents(const strand_rows& Z, const char* where) const {
    (void)where;
    if (Z.cols() != basis_.cols())
      throw error("latents have " + std::to_string(Z.cols()) + " components but the codec has " +
                      std::to_string(basis_.cols()) + " (latents of another codec?)",
                  "PCA codec " + name_);
  }
  Eigen::VectorXf mean_;
  Eigen::MatrixXf basis_;
  Eigen::VectorXf stddev_;
  Eigen::MatrixXf encoder_;  // 3L by C
  std::string name_ = "pca";
};

/// What a PCA fit measured.
struct pca_fit_summary {
  std::size_t strands = 0;
  double explained_variance = 0;  ///< share of the total variance the kept components explain
  double rms_error = 0;           ///< root mean squared point error of encode∘decode on the data
};

/// Fits a PCA codec to local strands.
/// \param X           #N by 3L local strands (point 0 at the root; it is made exactly 0)
/// \param components  C, at most 3L - 3
/// \param summary     optional: what the fit measured
inline pca_strand_codec fit_pca_strand_codec(const Eigen::MatrixXd& X, int components,
                                             pca_fit_summary* summary = nullptr, const std::string& name = "pca") {
  const Eigen::Index N = X.rows(), D = X.cols();
  if (D < 6 || D % 3 != 0) throw error("strands must have 3L columns with L >= 2", "fit_pca_strand_codec");
  if (components < 1 || components > D - 3) throw error("need 1 <= components <= 3L - 3", "fit_pca_strand_codec");
  if (N < 2) throw error("need at least two strands", "fit_pca_strand_codec");
  if (!X.allFinite()) throw error("non-finite strand points", "fit_pca_strand_codec");
  // Mean and covariance by deterministic chunked sums (the root columns are dropped: always 0).
  const Eigen::Index d = D - 3;
  auto rows = [&](Eigen::Index lo, Eigen::Index hi) { return X.block(lo, 3, hi - lo, d); };
  const std::size_t chunk = 4096;
  Eigen::VectorXd mean = parallel_reduce(
      0, std::size_t(N), chunk, Eigen::VectorXd(Eigen::VectorXd::Zero(d)),
      [&](std::size_t lo, std::size_t hi) -> Eigen::VectorXd {
        return rows(Eigen::Index(lo), Eigen::Index(hi)).colwise().sum().transpose();
      },
      [](Eigen::VectorXd a, const Eigen::VectorXd& b) { return Eigen::VectorXd(a + b); });
  mean /= double(N);
  Eigen::MatrixXd cov = parallel_reduce(
      0, std::size_t(N), chunk, Eigen::MatrixXd(Eigen::MatrixXd::Zero(d, d)),
      [&](std::size_t lo, std::size_t hi) -> Eigen::MatrixXd {
        const Eigen::MatrixXd c = rows(Eigen::Index(lo), Eigen::Index(hi)).rowwise() - mean.transpose();
        return c.transpose() * c;
      },
      [](Eigen::MatrixXd a, const Eigen::MatrixXd& b) { return Eigen::MatrixXd(a + b); });
  cov /= double(N - 1);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  if (eig.info() != Eigen::Success) throw error("eigen decomposition failed", "fit_pca_strand_codec");
  // Eigenvalues ascend: take the last C, largest first, with a deterministic sign (the
  // largest-magnitude entry positive).
  Eigen::VectorXf full_mean = Eigen::VectorXf::Zero(D);
  full_mean.tail(d) = mean.cast<float>();
  Eigen::MatrixXf basis = Eigen::MatrixXf::Zero(D, components);
  Eigen::VectorXf stddev(components);
  const double total = std::max(1e-300, eig.eigenvalues().sum());
  double kept = 0;
  for (int k = 0; k < components; ++k) {
    const Eigen::Index e = d - 1 - k;
    Eigen::VectorXd v = eig.eigenvectors().col(e);
    Eigen::Index arg = 0;
    v.cwiseAbs().maxCoeff(&arg);
    if (v[arg] < 0) v = -v;
    const double lambda = std::max(0.0, eig.eigenvalues()[e]);
    kept += lambda;
    const double s = std::sqrt(lambda);
    stddev[k] = float(s);
    basis.col(k).tail(d) = (v * (s > 0 ? s : 1.0)).cast<float>();
  }
  pca_strand_codec codec(full_mean, basis, stddev, name);
  if (summary) {
    summary->strands = std::size_t(N);
    summary->explained_variance = kept / total;
    const std::size_t L = std::size_t(D / 3);
    double sq = parallel_reduce(
        0, std::size_t(N), chunk, 0.0,
        [&](std::size_t lo, std::size_t hi) {
          strand_rows x = X.middleRows(Eigen::Index(lo), Eigen::Index(hi - lo)).cast<float>();
          x.leftCols(3).setZero();
          strand_rows z, y;
          codec.encode(x, z);
          codec.decode(z, y);
          return double((y - x).cast<double>().squaredNorm());
        },
        [](double a, double b) { return a + b; });
    summary->rms_error = std::sqrt(sq / double(std::size_t(N) * L));
  }
  return codec;
}

}  // namespace geomhair
