// The scalp and hair map of a reconstruction: the head proxy fitted under synthetic hair
// shells (closed and open), the hair region found by rays, and a user's scalp mesh with UVs
// (../shared/data/hairutil/Bangs_head.ply).

#include "geomhair_test.hpp"

#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/mesh/sample_surface.hpp>
#include <geomhair/recon/mesh_distance_field.hpp>
#include <geomhair/recon/scalp_map.hpp>

namespace {

// A triangulated ellipsoid (latitude-longitude grid), outward, keeping the rows whose latitude
// is at least min_lat (radians; -pi/2 keeps everything). flip: inward-facing.
void ellipsoid_mesh(const Eigen::Vector3d& c, const Eigen::Vector3d& r, double min_lat, bool flip, Eigen::MatrixXd& V,
                    Eigen::MatrixXi& F) {
  const int nlat = 48, nlon = 96;
  const double pi = 3.14159265358979323846;
  std::vector<Eigen::Vector3d> pts;
  std::vector<Eigen::Vector3i> tris;
  std::vector<double> lats;
  for (int i = 0; i <= nlat; ++i) {
    const double lat = -pi / 2 + pi * i / nlat;
    if (lat >= min_lat - 1e-12) lats.push_back(lat);
  }
  for (double lat : lats)
    for (int j = 0; j < nlon; ++j) {
      const double lon = 2 * pi * j / nlon;
      pts.emplace_back(c + Eigen::Vector3d(r.x() * std::cos(lat) * std::cos(lon), r.y() * std::sin(lat),
                                           r.z() * std::cos(lat) * std::sin(lon)));
    }
  const int rows = int(lats.size());
  for (int i = 0; i + 1 < rows; ++i)
    for (int j = 0; j < nlon; ++j) {
      const int a = i * nlon + j, b = i * nlon + (j + 1) % nlon, cc = a + nlon, d = b + nlon;
      tris.emplace_back(a, cc, d);
      tris.emplace_back(a, d, b);
    }
  V.resize(Eigen::Index(pts.size()), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) V.row(Eigen::Index(i)) = pts[i].transpose();
  F.resize(Eigen::Index(tris.size()), 3);
  for (std::size_t i = 0; i < tris.size(); ++i) F.row(Eigen::Index(i)) = tris[i].transpose();
  // Orientation check: the first face's normal against the centre.
  const Eigen::Vector3d a = V.row(F(0, 0)), b = V.row(F(0, 1)), d = V.row(F(0, 2));
  const bool outward = (b - a).cross(d - a).dot(a - c) > 0;
  if (outward == flip) F.col(1).swap(F.col(2));
}

void append(Eigen::MatrixXd& V, Eigen::MatrixXi& F, const Eigen::MatrixXd& V2, const Eigen::MatrixXi& F2) {
  const Eigen::Index n = V.rows();
  V.conservativeResize(n + V2.rows(), 3);
  V.bottomRows(V2.rows()) = V2;
  const Eigen::Index m = F.rows();
  F.conservativeResize(m + F2.rows(), 3);
  F.bottomRows(F2.rows()) = F2.array() + int(n);
}

const geomhair::head_proxy truth;  // the strands area's default head

}  // namespace

TEST_CASE("scalp map: the head proxy fits under a closed hair shell") {
  // Inner side 3 mm above the head, outer side 15 mm, over the upper 70% of the head.
  Eigen::MatrixXd V, V2;
  Eigen::MatrixXi F, F2;
  ellipsoid_mesh(truth.center, truth.radii + Eigen::Vector3d::Constant(0.015), -0.5, false, V, F);
  ellipsoid_mesh(truth.center, truth.radii + Eigen::Vector3d::Constant(0.003), -0.5, true, V2, F2);
  append(V, F, V2, F2);
  const geomhair::mesh_distance_field field(V, F);
  const auto samples = geomhair::sample_surface(V, F, 4000, 1);
  const double D = (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
  const geomhair::head_fit_result fit = geomhair::fit_head_proxy(field, samples.positions, geomhair::head_axes{}, D);
  CHECK(fit.closed_shell);
  CHECK(fit.hits > 200);
  CHECK((fit.proxy.center - truth.center).norm() < 0.006);
  for (int k = 0; k < 3; ++k) CHECK(std::abs(fit.proxy.radii[k] - truth.radii[k] - 0.003) < 0.006);
}

TEST_CASE("scalp map: an open hair surface gives a proxy shrunk under it") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  ellipsoid_mesh(truth.center, truth.radii + Eigen::Vector3d::Constant(0.012), -0.4, false, V, F);
  const geomhair::mesh_distance_field field(V, F);
  const auto samples = geomhair::sample_surface(V, F, 4000, 2);
  const double D = (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
  const geomhair::head_fit_result fit = geomhair::fit_head_proxy(field, samples.positions, geomhair::head_axes{}, D);
  CHECK_FALSE(fit.closed_shell);
  for (int k = 0; k < 3; ++k) {
    CHECK(fit.proxy.radii[k] < truth.radii[k] + 0.012);  // under the hair
    CHECK(std::abs(fit.proxy.radii[k] / truth.radii[k] - 1) < 0.15);
  }
}

TEST_CASE("scalp map: the hair region is where normals meet the hair") {
  // Hair only over the top: a cap above the centre.
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  ellipsoid_mesh(truth.center, truth.radii + Eigen::Vector3d::Constant(0.01), 0.0, false, V, F);
  const geomhair::mesh_distance_field field(V, F);
  const double D = 0.3;
  const geomhair::scalp_source source = geomhair::scalp_source::from_proxy(truth, geomhair::head_axes{});
  const geomhair::hair_map map = geomhair::make_scalp_hair_map(source, 48);
  const geomhair::hair_region region = geomhair::find_hair_region(map, field, D);
  CHECK(region.count > 0);
  CHECK(region.count < map.valid_count());
  std::size_t wrong = 0;
  for (std::size_t t = 0; t < map.texels(); ++t) {
    if (!map.valid[t]) continue;
    const double y = map.roots(Eigen::Index(t), 1);
    // Well above the cap's rim: hair; well below: none.
    if (y > 0.02 && !region.hair[t]) ++wrong;
    if (y < -0.02 && region.hair[t]) ++wrong;
    if (region.hair[t] && y > 0.02) CHECK(region.thickness[t] == doctest::Approx(0.01).epsilon(0.5));
  }
  CHECK(wrong == 0);
  // Rotated axes: the same region in a Z-up scan.
  geomhair::head_axes z_up;
  z_up.up = Eigen::Vector3d::UnitZ();
  z_up.front = -Eigen::Vector3d::UnitY();
  const Eigen::Matrix3d R = z_up.rotation();
  const Eigen::MatrixXd VR = V * R.transpose();
  const geomhair::mesh_distance_field rotated(VR, F);
  const geomhair::hair_map mapR = geomhair::make_scalp_hair_map(geomhair::scalp_source::from_proxy(truth, z_up), 48);
  const geomhair::hair_region regionR = geomhair::find_hair_region(mapR, rotated, D);
  CHECK(regionR.count == region.count);
  CHECK((mapR.roots - map.roots * R.transpose()).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("scalp map: a scalp mesh with UVs (Bangs_head.ply)") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const geomhair::mesh_arrays head = geomhair::read_mesh(geomhair_test::shared_data("hairutil/Bangs_head.ply"));
  REQUIRE(head.has_uv());
  const geomhair::scalp_source source = geomhair::scalp_source::from_mesh(head.V, head.F, head.UV);
  const geomhair::hair_map map = geomhair::make_scalp_hair_map(source, 128);
  CHECK(map.valid_count() > 128 * 128 / 4);
  // Frames are orthonormal and normals point away from the head's centre.
  const Eigen::RowVector3d centre = head.V.colwise().mean();
  std::size_t outward = 0;
  for (std::size_t t = 0; t < map.texels(); ++t) {
    if (!map.valid[t]) continue;
    const auto i = Eigen::Index(t);
    CHECK(std::abs(map.tangents.row(i).dot(map.normals.row(i))) < 1e-9);
    CHECK(map.bitangents.row(i).norm() == doctest::Approx(1.0));
    outward += map.normals.row(i).dot(map.roots.row(i) - centre) > 0;
  }
  CHECK(double(outward) > 0.95 * double(map.valid_count()));
  // A "hair" shell 12 mm out (the head scaled about its centre) lies over every texel; the head
  // itself (what a scan including the face gives) is ignored near the roots.
  Eigen::MatrixXd shell = head.V;
  for (Eigen::Index v = 0; v < shell.rows(); ++v) shell.row(v) = centre + (shell.row(v) - centre) * 1.12;
  Eigen::MatrixXd V = shell;
  Eigen::MatrixXi F = head.F;
  append(V, F, head.V, head.F);
  const geomhair::mesh_distance_field field(V, F);
  const double D = (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
  geomhair::hair_region_params rp;
  rp.t_max = 0.3;
  const geomhair::hair_region region = geomhair::find_hair_region(map, field, D, rp);
  CHECK(double(region.count) > 0.9 * double(map.valid_count()));
  CHECK_THROWS_AS(geomhair::scalp_source::from_mesh(head.V, head.F, Eigen::MatrixXd()), geomhair::error);
}
