// The hair region on a head with a face: roots grow under the hair, not on skin that merely
// sees hair across air (bangs hanging in front of a bare face), and the region's picture.

#include "geomhair_test.hpp"

#include <cmath>

#include <geomhair/recon/hair_region.hpp>
#include <geomhair/recon/mesh_distance_field.hpp>

namespace {

const double region_pi = 3.14159265358979323846;

// A latitude-longitude hair map on the sphere of radius r (y up): every texel valid, root on
// the sphere, normal outward.
geomhair::hair_map sphere_map(double r, int n) {
  geomhair::hair_map m;
  m.width = m.height = n;
  const auto T = Eigen::Index(n) * n;
  m.valid.assign(std::size_t(T), 1);
  m.roots.resize(T, 3);
  m.normals.resize(T, 3);
  m.tangents.resize(T, 3);
  m.bitangents.resize(T, 3);
  for (int row = 0; row < n; ++row)
    for (int c = 0; c < n; ++c) {
      const double theta = region_pi * (row + 0.5) / n, phi = 2 * region_pi * (c + 0.5) / n;
      const Eigen::Vector3d d(std::sin(theta) * std::sin(phi), std::cos(theta), std::sin(theta) * std::cos(phi));
      const auto t = Eigen::Index(m.texel(c, row));
      m.roots.row(t) = r * d.transpose();
      m.normals.row(t) = d.transpose();
      const Eigen::Vector3d tan(std::cos(phi), 0, -std::sin(phi));
      m.tangents.row(t) = tan.transpose();
      m.bitangents.row(t) = d.cross(tan).transpose();
    }
  return m;
}

// The hair: a spherical cap of radius R over theta < theta_max (outward faces), and a box of
// bangs hanging in front of the face (z in [z0, z0 + 0.01], y in [-0.06, 0.02], x in ±0.04).
void hair_scan(double R, double theta_max, double z0, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  const int rings = 24, seg = 48;
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  v.emplace_back(0, R, 0);
  for (int i = 1; i <= rings; ++i)
    for (int j = 0; j < seg; ++j) {
      const double th = theta_max * i / rings, ph = 2 * region_pi * j / seg;
      v.emplace_back(R * std::sin(th) * std::sin(ph), R * std::cos(th), R * std::sin(th) * std::cos(ph));
    }
  auto id = [&](int i, int j) { return 1 + (i - 1) * seg + (j % seg); };
  for (int j = 0; j < seg; ++j) f.emplace_back(0, id(1, j), id(1, j + 1));
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < seg; ++j) {
      f.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      f.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  // Box corners, then its 12 outward triangles.
  const int b = int(v.size());
  for (int k = 0; k < 8; ++k) v.emplace_back((k & 1) ? 0.04 : -0.04, (k & 2) ? 0.02 : -0.06, (k & 4) ? z0 + 0.01 : z0);
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    f.emplace_back(b + q[0], b + q[1], b + q[2]);
    f.emplace_back(b + q[0], b + q[2], b + q[3]);
  }
  V.resize(Eigen::Index(v.size()), 3);
  F.resize(Eigen::Index(f.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) V.row(Eigen::Index(i)) = v[i].transpose();
  for (std::size_t i = 0; i < f.size(); ++i) F.row(Eigen::Index(i)) = f[i].transpose();
}

// Hair texels on the bare face (front, below the cap) and on the crown.
void count(const geomhair::hair_map& m, const geomhair::hair_region& region, int& face, int& crown) {
  face = crown = 0;
  for (std::size_t t = 0; t < m.texels(); ++t) {
    if (!region.hair[t]) continue;
    const Eigen::Vector3d p = m.roots.row(Eigen::Index(t)).transpose();
    if (p.y() < 0.01 && p.z() > 0.03) ++face;
    if (p.y() > 0.07) ++crown;
  }
}

}  // namespace

TEST_CASE("hair region: a face under no hair grows no roots, though bangs hang in front of it") {
  const geomhair::hair_map m = sphere_map(0.1, 64);
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  hair_scan(0.115, 1.4, 0.125, V, F);
  // The outward orientation holds as built, and a flipped scan is recognised.
  CHECK(geomhair::outward_orientation(V, F, Eigen::Vector3d::Zero()) == 1.0);
  const geomhair::mesh_distance_field scan(V, F);
  const double diagonal = 0.3;
  geomhair::hair_region region = geomhair::find_hair_region(m, scan, diagonal);
  int face = 0, crown = 0, crown_texels = 0;
  for (std::size_t t = 0; t < m.texels(); ++t) crown_texels += m.roots(Eigen::Index(t), 1) > 0.07 ? 1 : 0;
  count(m, region, face, crown);
  // Without the refinement the forehead and cheeks behind the bangs become roots.
  CHECK(face > 20);
  CHECK(crown == crown_texels);
  for (int flip = 0; flip < 2; ++flip) {
    CAPTURE(flip);
    Eigen::MatrixXi G = F;
    if (flip) G.col(1).swap(G.col(2));
    const geomhair::mesh_distance_field scan_g(V, G);
    geomhair::hair_region r = geomhair::find_hair_region(m, scan_g, diagonal);
    const geomhair::hair_region_refinement ref =
        geomhair::refine_hair_region(r, m, scan_g.tree(), V, G, Eigen::Vector3d::Zero());
    CHECK(ref.flipped_orientation == bool(flip));
    int f2 = 0, c2 = 0;
    count(m, r, f2, c2);
    CHECK(f2 == 0);
    CHECK(c2 == crown_texels);
    CHECK(ref.entered_from_air >= std::size_t(face));
    CHECK(r.count == ref.texels_out);
    CHECK(ref.texels_in - ref.texels_out == ref.entered_from_air);
    // The picture: orange hair, blue dropped texels, grey scalp.
    const geomhair::byte_image img = geomhair::hair_region_picture(m, r, &ref.dropped);
    CHECK(img.width == 64);
    CHECK(img.channels == 3);
    std::size_t orange = 0, blue = 0;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) {
        orange += img(x, y, 0) == 240 ? 1 : 0;
        blue += img(x, y, 2) == 230 ? 1 : 0;
      }
    CHECK(orange == r.count);
    CHECK(blue == ref.entered_from_air);
    const geomhair::byte_image big = geomhair::hair_region_picture(m, r, &ref.dropped, 4);
    CHECK(big.width == 256);
    CHECK(big(4 * 10 + 3, 4 * 20 + 1, 0) == img(10, 20, 0));
  }
  // Disabled, nothing changes.
  geomhair::hair_region r = region;
  geomhair::hair_region_refinement_params off;
  off.enabled = false;
  const auto ref = geomhair::refine_hair_region(r, m, scan.tree(), V, F, Eigen::Vector3d::Zero(), off);
  CHECK(r.hair == region.hair);
  CHECK(ref.entered_from_air == 0);
}
