// Hair against skin in a scan (hair_mask.hpp): scan-mesh's per-face truth, the segmentation
// from geometry on synthetic heads with a face and on Sintel's scan, and the PLY round trip.

#include "geomhair_test.hpp"

#include <filesystem>

#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/recon/hair_mask.hpp>
#include <geomhair/recon/hair_mask_io.hpp>
#include <geomhair/recon/synthetic_scan.hpp>
#include <geomhair/strands/strand_io.hpp>

namespace {

geomhair::synthetic_scan small_scan(bool with_head, geomhair::hairstyle style) {
  geomhair::synthetic_scan_params p;
  p.include_head = with_head;
  p.hair.style = style;
  p.hair.strands = 2000;
  p.scan.voxel = 0.003;
  p.scan.noise = 0.0002;
  p.scalp_grid = 8;
  return geomhair::make_synthetic_scan(p);
}

double share(const std::vector<std::uint8_t>& x) {
  std::size_t n = 0;
  for (auto v : x) n += v;
  return x.empty() ? 0 : double(n) / double(x.size());
}

}  // namespace

TEST_CASE("scan-mesh's hair labels: the bare face is head, the hair over the scalp is hair") {
  const geomhair::synthetic_scan s = small_scan(true, geomhair::hairstyle::straight);
  const auto& hair = s.scan_report.hair_faces;
  REQUIRE(hair.size() == std::size_t(s.scan.F.rows()));
  // Faces in front of the face (z > centre + 0.8 radius, below the brow) are skin; faces
  // high over the crown are hair.
  std::size_t front = 0, front_hair = 0, crown = 0, crown_hair = 0;
  const auto& h = s.head;
  for (Eigen::Index f = 0; f < s.scan.F.rows(); ++f) {
    const Eigen::Vector3d c =
        (s.scan.V.row(s.scan.F(f, 0)) + s.scan.V.row(s.scan.F(f, 1)) + s.scan.V.row(s.scan.F(f, 2))).transpose() / 3;
    const Eigen::Vector3d d = c - h.center;
    if (d.z() > 0.8 * h.radii.z() && d.y() < 0 && std::abs(d.x()) < 0.3 * h.radii.x())
      ++front, front_hair += hair[std::size_t(f)];
    if (d.y() > 1.05 * h.radii.y()) ++crown, crown_hair += hair[std::size_t(f)];
  }
  REQUIRE(front > 100);
  REQUIRE(crown > 100);
  CHECK(double(front_hair) / double(front) < 0.05);
  CHECK(double(crown_hair) / double(crown) > 0.95);
  // Without a head every face is hair.
  const geomhair::synthetic_scan bare = small_scan(false, geomhair::hairstyle::straight);
  CHECK(share(bare.scan_report.hair_faces) == 1.0);
}

TEST_CASE("the hair mask separates grooved hair from smooth skin on synthetic heads with a face") {
#if defined(GEOMHAIR_SANITIZED)
  GEOMHAIR_SKIP("80 s under the sanitizers; the segmentation's code runs there in the scan-mesh label and driver tests");
#endif
  for (auto style : {geomhair::hairstyle::straight, geomhair::hairstyle::curly}) {
    CAPTURE(int(style));
    const geomhair::synthetic_scan s = small_scan(true, style);
    geomhair::hair_mask_report r;
    const auto mask = geomhair::segment_hair_faces(s.scan.V, s.scan.F, {}, &r);
    const auto a = geomhair::hair_mask_iou(s.scan.V, s.scan.F, s.scan_report.hair_faces, mask);
    MESSAGE("IoU " << a.iou << " precision " << a.precision << " recall " << a.recall);
    CHECK(a.iou > 0.88);
    CHECK(a.recall > 0.95);
    // Labelling everything hair (what reconstruct did before) is clearly worse.
    const std::vector<std::uint8_t> all(mask.size(), 1);
    CHECK(geomhair::hair_mask_iou(s.scan.V, s.scan.F, s.scan_report.hair_faces, all).iou < a.iou - 0.05);
  }
  // A scan of hair alone stays (almost) all hair.
  const geomhair::synthetic_scan bare = small_scan(false, geomhair::hairstyle::straight);
  const auto mask = geomhair::segment_hair_faces(bare.scan.V, bare.scan.F);
  CHECK(geomhair::hair_mask_iou(bare.scan.V, bare.scan.F, bare.scan_report.hair_faces, mask).iou > 0.95);
}

TEST_CASE("hair_mask.ply round trip and bad input") {
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 0, 1, 3;
  const std::string path = (std::filesystem::temp_directory_path() / "geomhair_hair_mask_test.ply").string();
  geomhair::write_hair_mask_ply(path, V, F, {1, 0});
  const geomhair::labelled_mesh m = geomhair::read_hair_mask_ply(path);
  CHECK(m.mesh.F == F);
  CHECK(m.hair == std::vector<std::uint8_t>{1, 0});
  const auto a = geomhair::hair_mask_iou(V, F, m.hair, {1, 1});
  CHECK(a.iou == doctest::Approx(0.5));
  CHECK(a.recall == doctest::Approx(1.0));
  CHECK_THROWS_AS(geomhair::write_hair_mask_ply(path, V, F, {1}), geomhair::error);
  geomhair::write_mesh(path, V, F);  // no labels
  CHECK_THROWS_WITH_AS(geomhair::read_hair_mask_ply(path), doctest::Contains("'hair'"), geomhair::error);
  std::filesystem::remove(path);
}

TEST_CASE("the hair mask on Sintel's scan with her head (../shared)") {
#if defined(GEOMHAIR_SANITIZED)
  GEOMHAIR_SKIP("90 s under the sanitizers: a figure test, run in the Release build");
#endif
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const std::string dir = geomhair_test::shared_data("real/sintel/");
  if (!std::filesystem::exists(dir + "sintel_hair.tfx")) GEOMHAIR_SKIP("no Sintel data in ../shared");
  const geomhair::strand_set strands = geomhair::read_strands(dir + "sintel_hair.tfx");
  const geomhair::mesh_arrays head = geomhair::read_mesh(dir + "sintel.obj");
  const geomhair::scan_head h = geomhair::mesh_scan_head(head.V, head.F);
  geomhair::scan_mesh_options o;
  o.voxel = 0.003;  // bench_real's scan is 2 mm (IoU 0.914 there); 3 mm keeps the test short
  o.noise = 0.0003;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  const geomhair::scan_mesh_report r = geomhair::make_scan_mesh(strands, &h, o, V, F);
  const auto mask = geomhair::segment_hair_faces(V, F);
  const auto a = geomhair::hair_mask_iou(V, F, r.hair_faces, mask);
  MESSAGE("Sintel hair mask IoU " << a.iou << " precision " << a.precision << " recall " << a.recall);
  CHECK(a.iou >= 0.9);
  CHECK(a.recall > 0.98);
}
