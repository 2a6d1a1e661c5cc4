#pragma once
/// \file codec_fit.hpp
/// The fit of the PCA strand codec v0: procedural strands of every style and length, in their
/// root frames, through PCA. `geomhair codec-fit` runs it; its defaults made the embedded codec.
///
/// Root frames of a user's scalp follow its UV layout, whose +u direction may point anywhere
/// on the head, so each training strand is also turned about its root normal by a random angle
/// (`rotate_about_normal`): the basis then represents a strand equally well in any frame
/// orientation, at the cost of some compactness (measured by `geomhair codec-fit`).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../strands/hairstyle.hpp"
#include "../strands/head_proxy.hpp"
#include "../strands/scalp.hpp"
#include "../strands/strand_frames.hpp"

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/progress.hpp"
#include "../core/random.hpp"
#include "strand_codec.hpp"

namespace geomhair {

struct codec_fit_params {
  int components = 64;
  int points_per_strand = 100;
  int strands_per_hairstyle = 1500;  ///< per style × length × seed
  std::vector<std::uint64_t> seeds = {101, 202};
  bool rotate_about_normal = true;  ///< see the file comment
  std::uint64_t seed = 7;           ///< of the rotations
};

/// Local strands (#N by 3L) of every procedural style and length (see the file comment).
inline Eigen::MatrixXd procedural_local_strands(const codec_fit_params& params,
                                                std::vector<std::string>* names = nullptr,
                                                const progress_callback& progress = {}) {
  if (params.points_per_strand < 2 || params.strands_per_hairstyle < 1 || params.seeds.empty())
    throw error("invalid codec fit settings", "procedural_local_strands");
  const head_proxy head;
  const ellipsoid_scalp scalp(head);
  const std::vector<hairstyle> styles = all_hairstyles();
  const hair_length lengths[3] = {hair_length::short_hair, hair_length::medium, hair_length::long_hair};
  const int L = params.points_per_strand;
  const std::size_t per = std::size_t(params.strands_per_hairstyle);
  const std::size_t total = styles.size() * 3 * params.seeds.size() * per;
  Eigen::MatrixXd X(Eigen::Index(total), 3 * L);
  std::size_t row = 0, done = 0;
  const std::size_t jobs = styles.size() * 3 * params.seeds.size();
  for (hairstyle style : styles)
    for (hair_length length : lengths)
      for (std::uint64_t seed : params.seeds) {
        hairstyle_options o;
        o.style = style;
        o.length = length;
        o.seed = seed;
        o.strands = params.strands_per_hairstyle;
        o.points_per_strand = L;
        const strand_set set = generate_hairstyle(head, scalp, o);
        if (names)
          names->push_back(std::string(hairstyle_name(style)) + "/" + hair_length_name(length) + "/" +
                           std::to_string(seed));
        const auto offsets = set.offsets();
        rng turn = rng::stream(params.seed, row);
        for (std::size_t s = 0; s < set.num_strands(); ++s) {
          if (set.counts[s] != L) throw error("procedural strands must have L points", "procedural_local_strands");
          const Eigen::Vector2d uv = set.root_uv.row(Eigen::Index(s)).transpose();
          const root_frame f = scalp.frame(uv.x(), uv.y());
          const double a = params.rotate_about_normal ? turn.uniform(0, 2 * pi) : 0.0;
          const double ca = std::cos(a), sa = std::sin(a);
          const Eigen::Vector3d first = set.points.row(Eigen::Index(offsets[s])).transpose();
          for (int j = 0; j < L; ++j) {
            // Relative to the strand's first point (the root), in the frame at its UV.
            const Eigen::Vector3d q =
                f.basis().transpose() * (set.points.row(Eigen::Index(offsets[s]) + j).transpose() - first);
            X(Eigen::Index(row), 3 * j) = ca * q.x() - sa * q.y();
            X(Eigen::Index(row), 3 * j + 1) = sa * q.x() + ca * q.y();
            X(Eigen::Index(row), 3 * j + 2) = q.z();
          }
          ++row;
        }
        report_progress(progress, "codec fit: procedural hair", ++done, jobs);
      }
  return X;
}

/// The codec v0 fit (see the file comment).
inline pca_strand_codec fit_procedural_codec(const codec_fit_params& params, pca_fit_summary* summary = nullptr,
                                             std::vector<std::string>* names = nullptr,
                                             const progress_callback& progress = {}) {
  const Eigen::MatrixXd X = procedural_local_strands(params, names, progress);
  report_progress(progress, "codec fit: PCA", 0, 1);
  pca_strand_codec codec = fit_pca_strand_codec(X, params.components, summary, "pca-v0");
  report_progress(progress, "codec fit: PCA", 1, 1);
  return codec;
}

}  // namespace geomhair
