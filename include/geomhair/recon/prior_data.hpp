#pragma once
/// \file prior_data.hpp
/// Training data of the hair prior (hair_prior.hpp): latent hair maps of procedural
/// hairstyles, each with its attribute vector.
///
/// Map `index` of a seed's stream: a hairstyle with randomised options (style, length, parting,
/// volume, clumping, noise; `random_prior_hairstyle`) is grown on the default head proxy with
/// the scalp region `reconstruct` gives a fitted proxy (scalp_source::from_proxy), so that map
/// UVs mean what they mean in a reconstruction. It has S×S strands whose roots are stratified in
/// UV, one per cell of an S×S grid (generate_hairstyle's stratification), so cell (row, column)
/// holds the strand rooted at a random point of that cell: an S×S view of a finer map at a
/// random phase per cell, like the research code's strided sub-sampling of its 256×256 maps.
/// Each cell's strand is expressed in its root frame (the proxy's frame at its root UV, as the
/// hair map gives a texel) and encoded by the strand codec: the map is S×S×C, channel-last.
///
/// The attribute vector (`hair_attribute_names`): length (short 0, medium 0.5, long 1),
/// waviness and curliness (0/1), bangs, ponytail, bun (0/1), parting (side 1, centre 0, none −1)
/// and volume (the hair layer's thickness / 2 cm). Streamed: nothing is stored, a map is a
/// function of (codec, seed, index, S).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "../strands/hairstyle.hpp"
#include "../strands/head_proxy.hpp"
#include "../strands/scalp.hpp"
#include "../strands/strand_frames.hpp"

#include "../core/error.hpp"
#include "../core/random.hpp"
#include "codec_train.hpp"
#include "scalp_map.hpp"
#include "strand_codec.hpp"

namespace geomhair {

constexpr int hair_attribute_count = 8;

/// Names of the attribute vector's entries, in order.
inline const std::vector<std::string>& hair_attribute_names() {
  static const std::vector<std::string> n = {"length",   "waviness", "curliness", "bangs",
                                             "ponytail", "bun",      "parting",   "volume"};
  return n;
}

/// The attribute vector of hairstyle options (see the file comment).
inline std::vector<float> hairstyle_attributes(const hairstyle_options& o) {
  std::vector<float> a(hair_attribute_count, 0.0f);
  a[0] = o.length == hair_length::short_hair ? 0.0f : o.length == hair_length::medium ? 0.5f : 1.0f;
  a[1] = o.style == hairstyle::wavy ? 1.0f : 0.0f;
  a[2] = o.style == hairstyle::curly ? 1.0f : 0.0f;
  a[3] = o.style == hairstyle::bangs ? 1.0f : 0.0f;
  a[4] = o.style == hairstyle::ponytail ? 1.0f : 0.0f;
  a[5] = o.style == hairstyle::bun ? 1.0f : 0.0f;
  const hair_parting p = detail::parting_of(o);
  a[6] = p == hair_parting::side ? 1.0f : p == hair_parting::center ? 0.0f : -1.0f;
  a[7] = float(detail::style_volume(o) / 0.02);
  return a;
}

/// Randomised hairstyle options of map `index` (all styles, lengths and partings; volume,
/// clump size and strength, noise drawn around the styles' defaults).
inline hairstyle_options random_prior_hairstyle(std::uint64_t seed, std::uint64_t index, int strands, int points) {
  rng r = rng::stream(seed ^ 0x68616972ULL, index);
  hairstyle_options o;
  const std::vector<hairstyle> styles = all_hairstyles();
  o.style = styles[std::size_t(r.below(styles.size()))];
  o.length = std::array<hair_length, 3>{hair_length::short_hair, hair_length::medium,
                                        hair_length::long_hair}[std::size_t(r.below(3))];
  if (o.style == hairstyle::ponytail || o.style == hairstyle::bun) o.parting = hair_parting::none;
  else
    o.parting = std::array<hair_parting, 3>{hair_parting::side, hair_parting::side,
                                            hair_parting::center}[std::size_t(r.below(3))];
  o.seed = r();
  o.strands = strands;
  o.points_per_strand = points;
  o.clump_size = r.uniform(0.006, 0.016);
  o.clump_strength = r.uniform(0.5, 0.95);
  o.noise = r.uniform(0.5, 1.5);
  hairstyle_options d = o;
  d.volume = 0;
  o.volume = detail::style_volume(d) * r.uniform(0.7, 1.4);
  return o;
}

/// One latent hair map (see the file comment).
struct prior_map {
  int size = 0, channels = 0;
  std::vector<float> values;      ///< size·size·channels, cell (row, column) at (row·size + column)·channels
  std::vector<float> attributes;  ///< hair_attribute_count
  hairstyle_options options;
};

/// The scalp a reconstruction's fitted proxy gets (scalp_source::from_proxy), on the default proxy.
inline const ellipsoid_scalp& prior_data_scalp() {
  static const ellipsoid_scalp s(head_proxy{}, scalp_source::from_proxy(head_proxy{}, head_axes{}).region);
  return s;
}

/// The strands of map `index` (S² strands, world coordinates of the default proxy, metres).
inline strand_set prior_map_strands(std::uint64_t seed, std::uint64_t index, int size, int points,
                                    hairstyle_options* options = nullptr) {
  const hairstyle_options o = random_prior_hairstyle(seed, index, size * size, points);
  if (options) *options = o;
  return generate_hairstyle(head_proxy{}, prior_data_scalp(), o);
}

/// Map `index` of the seed's stream, encoded by `codec` (see the file comment).
inline prior_map make_prior_map(const strand_codec& codec, std::uint64_t seed, std::uint64_t index, int size = 32) {
  if (size < 2 || size > 512) throw error("prior map size must be in [2, 512]", "make_prior_map");
  const int L = codec.points_per_strand(), C = codec.latent_size();
  prior_map m;
  m.size = size;
  m.channels = C;
  const strand_set strands = prior_map_strands(seed, index, size, L, &m.options);
  m.attributes = hairstyle_attributes(m.options);
  const std::size_t S = strands.num_strands();
  std::vector<root_frame> frames(S);
  std::vector<int> cell_strand(std::size_t(size) * std::size_t(size), -1);
  const ellipsoid_scalp& scalp = prior_data_scalp();
  for (std::size_t s = 0; s < S; ++s) {
    const double u = strands.root_uv(Eigen::Index(s), 0), v = strands.root_uv(Eigen::Index(s), 1);
    frames[s] = scalp.frame(u, v);
    // The root is where the strand starts (the frame's point may differ by rounding).
    frames[s].root = strands.points.row(Eigen::Index(s) * L).transpose();
    const int c = std::clamp(int(std::floor(u * size)), 0, size - 1),
              r = std::clamp(int(std::floor(v * size)), 0, size - 1);
    cell_strand[std::size_t(r) * std::size_t(size) + std::size_t(c)] = int(s);
  }
  const strand_rows X = codec_rows_from_strands(strands, L, 1000.0, &frames);
  strand_rows Z;
  codec.encode(X, Z);
  m.values.assign(cell_strand.size() * std::size_t(C), 0.0f);
  for (std::size_t t = 0; t < cell_strand.size(); ++t) {
    // A cell without a strand (never with the stratified roots) takes its left or upper neighbour's.
    int s = cell_strand[t];
    for (std::size_t k = t; s < 0 && k-- > 0;) s = cell_strand[k];
    if (s < 0) s = 0;
    for (int c = 0; c < C; ++c) m.values[t * std::size_t(C) + std::size_t(c)] = Z(s, c);
  }
  return m;
}

}  // namespace geomhair
