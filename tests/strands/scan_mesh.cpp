#include <geomhair/mesh/face_areas.hpp>
#include <geomhair/strands/densify_strands.hpp>
#include <geomhair/strands/hair_format.hpp>
#include <geomhair/strands/hairstyle.hpp>
#include <geomhair/strands/head_model.hpp>
#include <geomhair/strands/scan_mesh.hpp>

#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/read_mesh.hpp>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

namespace {
geomhair::strand_set small_style(geomhair::hairstyle style, int strands = 400) {
  static const geomhair::head_proxy head;
  static const geomhair::ellipsoid_scalp scalp(head);
  geomhair::hairstyle_options o;
  o.style = style;
  o.strands = strands;
  o.points_per_strand = 30;
  o.seed = 3;
  return geomhair::generate_hairstyle(head, scalp, o);
}
// A sheet of wisps: strands along +x at y in [0, 2 mm], grouped in wisps `spacing` apart in z.
geomhair::strand_set wisp_sheet(double spacing, double wisp_radius) {
  std::vector<Eigen::MatrixXd> lines;
  geomhair::rng r(9);
  for (int w = 0; w < 8; ++w)
    for (int s = 0; s < 40; ++s) {
      const double z = w * spacing + wisp_radius * r.uniform(-1, 1), y = 0.002 * r.uniform();
      Eigen::MatrixXd p(30, 3);
      for (int i = 0; i < 30; ++i) p.row(i) << 0.002 * i, y, z;
      lines.push_back(p);
    }
  return geomhair::make_strand_set(lines);
}
// Depth of the grooves: how far the top surface dips between the wisps, over the middle of
// the sheet (slices across the wisps without any surface count as dipping to the sheet's base).
double groove_depth(const geomhair::strand_set& sheet, double spacing, double radius) {
  geomhair::scan_mesh_options o;
  o.voxel = 0.0005;
  o.strand_radius = radius;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  geomhair::make_scan_mesh(sheet, nullptr, o, V, F);
  const int slices = 32;  // 0.8 mm wide: every slice holds vertices of the 0.5 mm grid
  std::vector<double> top(slices, 0.0);
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    if (V(v, 0) < 0.02 || V(v, 0) > 0.04) continue;
    const double t = (V(v, 2) - spacing) / (5 * spacing);
    if (t < 0 || t >= 1) continue;
    double& y = top[std::size_t(t * slices)];
    y = std::max(y, V(v, 1));
  }
  return *std::max_element(top.begin(), top.end()) - *std::min_element(top.begin(), top.end());
}
}  // namespace

TEST_CASE("scan mesh: every style gives a valid closed manifold with the head, cavities dropped") {
  const geomhair::head_proxy head;
  for (geomhair::hairstyle style : geomhair::all_hairstyles()) {
    INFO(geomhair::hairstyle_name(style));
    const geomhair::strand_set s = small_style(style, 250);
    geomhair::scan_mesh_options o;
    o.voxel = 0.005;
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    const auto report = geomhair::make_scan_mesh(s, &head, o, V, F);
    REQUIRE(F.rows() > 1000);
    const geomhair::HalfedgeMesh mesh(V, F);
    CHECK(mesh.repairs().total() == 0);
    CHECK(mesh.num_border_halfedges() == 0);
    CHECK(report.components >= 1);
    // The head is in it: the face (front of the ellipsoid) is on the surface.
    double front = -1;
    for (Eigen::Index v = 0; v < V.rows(); ++v)
      if (std::abs(V(v, 0)) < 0.01 && std::abs(V(v, 1)) < 0.01) front = std::max(front, V(v, 2));
    CHECK(front == doctest::Approx(head.radii.z()).epsilon(0.05));
  }
}

TEST_CASE("scan mesh: noise and holes keep it a valid manifold, deterministic") {
  const geomhair::head_proxy head;
  const geomhair::strand_set s = small_style(geomhair::hairstyle::wavy);
  geomhair::scan_mesh_options o;
  o.voxel = 0.004;
  o.noise = 0.001;
  o.holes = 6;
  o.seed = 4;
  Eigen::MatrixXd V, V2;
  Eigen::MatrixXi F, F2;
  const auto report = geomhair::make_scan_mesh(s, &head, o, V, F);
  CHECK(report.hole_faces > 0);
  const geomhair::HalfedgeMesh mesh(V, F);
  CHECK(mesh.repairs().total() == 0);
  CHECK(mesh.num_border_halfedges() > 0);
  geomhair::set_thread_count(1);
  geomhair::make_scan_mesh(s, &head, o, V2, F2);
  geomhair::set_thread_count(0);
  CHECK(V == V2);
  CHECK(F == F2);
}

TEST_CASE("scan mesh: hair alone, and grooves between wisps that the strand radius controls") {
  const geomhair::strand_set s = small_style(geomhair::hairstyle::straight);
  geomhair::scan_mesh_options o;
  o.voxel = 0.004;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  geomhair::make_scan_mesh(s, nullptr, o, V, F);
  const geomhair::HalfedgeMesh mesh(V, F);
  CHECK(mesh.repairs().total() == 0);
  CHECK(mesh.num_border_halfedges() == 0);
  // Wisps 5 mm apart, 3 mm wide, in a sheet 2 mm thick: a thin kernel leaves grooves between
  // them, a wider one fills them in.
  const geomhair::strand_set sheet = wisp_sheet(0.005, 0.0015);
  const double sharp = groove_depth(sheet, 0.005, 0.001), blurred = groove_depth(sheet, 0.005, 0.004);
  MESSAGE("groove depth: " << sharp * 1000 << " mm (strand radius 1 mm), " << blurred * 1000 << " mm (4 mm)");
  CHECK(sharp > 0.0015);
  CHECK(blurred < 0.5 * sharp);
}

TEST_CASE("densify: strands around every guide, interpolated shapes, guides kept") {
  // Guides: a 4 x 4 grid of roots on the plane z = 0, all growing along +z with a bend.
  std::vector<Eigen::MatrixXd> lines;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      Eigen::MatrixXd p(10, 3);
      for (int k = 0; k < 10; ++k) p.row(k) << 0.01 * i + 0.0005 * k * k, 0.01 * j, 0.005 * k;
      lines.push_back(p);
    }
  const geomhair::strand_set guides = geomhair::make_strand_set(lines);
  geomhair::densify_options o;
  o.per_guide = 5;
  const geomhair::strand_set d = geomhair::densify_strands(guides, o);
  CHECK(d.num_strands() == 16 * 6);
  // The guides come first, resampled evenly by arc length.
  const geomhair::strand_set even = geomhair::resample_strands(guides, 10);
  CHECK(d.points.topRows(160) == even.points);
  // Every guide has the same shape, so every new strand is that shape moved to its root, and
  // its root stays on the plane near its guide.
  double worst_shape = 0, worst_root = 0;
  for (std::size_t s = 16; s < d.num_strands(); ++s) {
    const Eigen::MatrixXd p = d.points.middleRows(Eigen::Index(s) * 10, 10);
    const Eigen::MatrixXd rel = p.rowwise() - p.row(0);
    const Eigen::MatrixXd guide_rel = even.points.topRows(10).rowwise() - even.points.row(0);
    worst_shape = std::max(worst_shape, (rel - guide_rel).cwiseAbs().maxCoeff());
    worst_root = std::max(worst_root, std::abs(p(0, 2)));
  }
  // The tips are pulled towards the own guide, so shapes differ by at most the root offset.
  CHECK(worst_shape < 0.01);
  CHECK(worst_root < 1e-12);
  o.clump_strength = 0;
  const geomhair::strand_set pure = geomhair::densify_strands(guides, o);
  double worst_pure = 0;
  for (std::size_t s = 16; s < pure.num_strands(); ++s) {
    const Eigen::MatrixXd p = pure.points.middleRows(Eigen::Index(s) * 10, 10);
    const Eigen::MatrixXd rel = p.rowwise() - p.row(0);
    const Eigen::MatrixXd guide_rel = even.points.topRows(10).rowwise() - even.points.row(0);
    worst_pure = std::max(worst_pure, (rel - guide_rel).cwiseAbs().maxCoeff());
  }
  CHECK(worst_pure < 1e-12);
}

TEST_CASE("scan mesh: joined with a head mesh through its signed distance") {
  // The head proxy's own mesh as an arbitrary head mesh: the result must match the analytic one
  // closely and be a closed manifold.
  const geomhair::head_proxy proxy;
  Eigen::MatrixXd HV;
  Eigen::MatrixXi HF;
  proxy.mesh(HV, HF, 0.006);
  const geomhair::scan_head head = geomhair::mesh_scan_head(HV, HF);
  CHECK(head.solid(proxy.center) > 0.05);
  CHECK(head.solid(Eigen::Vector3d(0, 0.2, 0)) == doctest::Approx(-(0.2 - proxy.radii.y())).epsilon(0.05));
  const geomhair::strand_set s = small_style(geomhair::hairstyle::bun, 250);
  geomhair::scan_mesh_options o;
  o.voxel = 0.005;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  geomhair::make_scan_mesh(s, &head, o, V, F);
  const geomhair::HalfedgeMesh mesh(V, F);
  CHECK(mesh.repairs().total() == 0);
  CHECK(mesh.num_border_halfedges() == 0);
  double front = -1;
  for (Eigen::Index v = 0; v < V.rows(); ++v)
    if (std::abs(V(v, 0)) < 0.01 && std::abs(V(v, 1)) < 0.01) front = std::max(front, V(v, 2));
  CHECK(front == doctest::Approx(proxy.radii.z()).epsilon(0.05));
}

TEST_CASE("scan mesh: the 100 Bangs guides densified give a valid mesh, alone and with Bangs_head") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const geomhair::strand_set bangs = geomhair::read_hair(geomhair_test::shared_data("hairutil/Bangs_100.hair"));
  geomhair::densify_options d;
  d.per_guide = 20;
  const geomhair::strand_set dense = geomhair::densify_strands(bangs, d);
  CHECK(dense.num_strands() == 2100);
  geomhair::scan_mesh_options o;
  o.voxel = 3.0;  // millimetres
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  geomhair::make_scan_mesh(dense, nullptr, o, V, F);
  CHECK(F.rows() > 1000);
  const geomhair::HalfedgeMesh mesh(V, F);
  CHECK(mesh.repairs().total() == 0);
  CHECK(mesh.num_border_halfedges() == 0);
  // With the (open) head mesh of the same frame: still a closed manifold.
  const geomhair::mesh_arrays head_mesh = geomhair::read_mesh(geomhair_test::shared_data("hairutil/Bangs_head.ply"));
  const geomhair::scan_head head = geomhair::mesh_scan_head(head_mesh.V, head_mesh.F);
  o.voxel = 4.0;
  geomhair::make_scan_mesh(dense, &head, o, V, F);
  const geomhair::HalfedgeMesh joined(V, F);
  CHECK(joined.repairs().total() == 0);
  CHECK(joined.num_border_halfedges() == 0);
  CHECK(F.rows() > 5000);
}

TEST_CASE("hairstyle on a mesh head: every style outside a tilted bumpy head, deterministic, valid scan") {
  geomhair::mesh_arrays scalp;
  const geomhair::mesh_arrays head = strands_test::bumpy_head(&scalp);
  const geomhair::HalfedgeMesh head_mesh(head.V, head.F);
  REQUIRE(head_mesh.num_border_halfedges() == 0);
  // The oracle: the scan head's pseudo-normal signed field (> 0 inside; exact on closed meshes).
  const geomhair::scan_head oracle = geomhair::mesh_scan_head(head.V, head.F);
  REQUIRE(oracle.solid(Eigen::Vector3d(0.012, 0.03, -0.008)) > 0.05);
  REQUIRE(oracle.solid(Eigen::Vector3d(0.3, 0.3, 0.3)) < 0);
  const geomhair::head_frame frame = geomhair::mesh_head_frame(scalp.V, 'y');
  const geomhair::mesh_head_model head_model(head.V, head.F, frame);
  CHECK(head_model.closed());
  const geomhair::mesh_scalp_model scalp_model(scalp.V, scalp.F, scalp.UV, frame.center);
  // The polar UV map is far from equal-area; the table makes roots uniform on the mesh.
  CHECK(scalp_model.area() == doctest::Approx(geomhair::face_areas(scalp.V, scalp.F).sum()).epsilon(0.03));
  for (geomhair::hairstyle style : geomhair::all_hairstyles()) {
    INFO(std::string(geomhair::hairstyle_name(style)));
    geomhair::hairstyle_options o;
    o.style = style;
    o.length = geomhair::hair_length::medium;
    o.strands = 240;
    o.points_per_strand = 30;
    o.seed = 3;
    const geomhair::strand_set s = geomhair::generate_hairstyle(head_model, scalp_model, o);
    REQUIRE(s.num_strands() == 240);
    CHECK_NOTHROW(s.validate());
    // No point or segment midpoint inside the head (roots lie on the scalp: 0.1 um tolerance).
    std::size_t inside = 0;
    double worst = -1, worst_mid = -1;
    for (Eigen::Index i = 0; i < s.points.rows(); ++i) {
      const double d = oracle.solid(s.points.row(i).transpose());
      worst = std::max(worst, d);
      inside += d > 1e-7;
      if ((i + 1) % o.points_per_strand != 0) {
        const double m = oracle.solid(0.5 * (s.points.row(i) + s.points.row(i + 1)).transpose());
        worst_mid = std::max(worst_mid, m);
        inside += m > 1e-7;
      }
    }
    INFO("deepest point " << worst << ", deepest segment midpoint " << worst_mid);
    CHECK(inside == 0);
    // Roots on the scalp mesh, texture UVs inside the polar map's disc.
    for (std::size_t k = 0; k < s.num_strands(); ++k) {
      const Eigen::Vector2d uv = s.root_uv.row(Eigen::Index(k)).transpose();
      CHECK((uv - Eigen::Vector2d(0.5, 0.5)).norm() < 0.481);
      CHECK(std::abs(oracle.solid(s.points.row(Eigen::Index(k) * o.points_per_strand).transpose())) < 1e-7);
    }
    // Hair hangs: the tips are on average lower than the roots along the up axis.
    double drop = 0;
    for (std::size_t k = 0; k < s.num_strands(); ++k)
      drop += (s.points.row(Eigen::Index(k) * 30) - s.points.row(Eigen::Index(k) * 30 + 29)).dot(frame.up.transpose());
    if (style != geomhair::hairstyle::bun) CHECK(drop / double(s.num_strands()) > 0.02);  // (a bun sits high)
    const geomhair::strand_set again = geomhair::generate_hairstyle(head_model, scalp_model, o);
    CHECK(strands_test::same_points(s, again));
    CHECK(s.root_uv == again.root_uv);
    if (style == geomhair::hairstyle::bangs || style == geomhair::hairstyle::bun) {
      geomhair::scan_mesh_options so;
      so.voxel = 0.008;
      Eigen::MatrixXd V;
      Eigen::MatrixXi F;
      geomhair::make_scan_mesh(s, &oracle, so, V, F);
      const geomhair::HalfedgeMesh mesh(V, F);
      CHECK(mesh.repairs().total() == 0);
      CHECK(mesh.num_border_halfedges() == 0);
      CHECK(F.rows() > 1000);
    }
  }
  // Open scalp only (no head mesh): strands stay on the outer side of the scalp.
  const geomhair::mesh_head_model open_head(scalp.V, scalp.F, frame);
  CHECK(!open_head.closed());
  geomhair::hairstyle_options o;
  o.style = geomhair::hairstyle::wavy;
  o.strands = 150;
  o.points_per_strand = 20;
  const geomhair::strand_set s = geomhair::generate_hairstyle(open_head, scalp_model, o);
  std::size_t under = 0;
  for (Eigen::Index i = 0; i < s.points.rows(); ++i)
    under += open_head.probe(s.points.row(i).transpose()).signed_distance < -1e-7;
  CHECK(under == 0);
}
