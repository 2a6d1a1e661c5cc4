// The driver commands of the strands area: convert, info, synth, scan-mesh, eval, preview.

#include <geomhair/core/json.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/render/png.hpp>
#include <geomhair/strands/densify_strands.hpp>
#include <geomhair/strands/strand_io.hpp>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

namespace {
int cli(const std::string& arguments, std::string* output = nullptr) {
  std::string command = GEOMHAIR_CLI;
  command += ' ';
  command += arguments;
  std::string out;
  const int rc = geomhair_test::run(command, &out);
  if (output) *output = out;
  return rc;
}
}  // namespace

TEST_CASE("cli synth: strands, head, scan mesh and hair map, deterministic") {
  geomhair_test::temp_dir dir("strands_cli_synth");
  std::string out;
  REQUIRE(cli("synth --style curly --seed 7 --strands 300 --length short -o " + (dir / "gt.hair") + " --scan " +
                  (dir / "scan.ply") + " --head " + (dir / "head.ply") + " --hair-map " + (dir / "map.npz") +
                  " --voxel 0.005 --quiet",
              &out) == 0);
  const geomhair::strand_set gt = geomhair::read_strands(dir / "gt.hair");
  CHECK(gt.num_strands() == 300);
  CHECK(gt.num_points() == 300 * 100);
  const geomhair::mesh_arrays scan = geomhair::read_mesh(dir / "scan.ply");
  const geomhair::HalfedgeMesh mesh(scan.V, scan.F);
  CHECK(mesh.repairs().total() == 0);
  CHECK(mesh.num_border_halfedges() == 0);
  CHECK(geomhair::read_mesh(dir / "head.ply").F.rows() > 1000);
  CHECK(geomhair::read_file(dir / "map.npz").size() > 256 * 256 * 12);
  REQUIRE(cli("synth --style curly --seed 7 --strands 300 --length short -o " + (dir / "again.hair") + " --quiet") ==
          0);
  CHECK(geomhair::read_file(dir / "gt.hair") == geomhair::read_file(dir / "again.hair"));
  CHECK(cli("synth --style mohawk --seed 1 -o " + (dir / "x.hair"), &out) == 2);  // a bad argument value
  CHECK(out.find("unknown hairstyle 'mohawk'") != std::string::npos);
  CHECK(cli("synth --style bun -o " + (dir / "x.hair"), &out) == 2);
  CHECK(out.find("--seed") != std::string::npos);
  CHECK(cli("synth --style bun --seed 1 --length tall -o " + (dir / "x.hair"), &out) == 2);
}

TEST_CASE("cli convert and info: formats, axes, scale, resampling, JSON") {
  geomhair_test::temp_dir dir("strands_cli_convert");
  geomhair::write_strands(dir / "in.hair", strands_test::uniform_set(4, 6));
  std::string out;
  REQUIRE(cli("convert " + (dir / "in.hair") + " " + (dir / "out.usda") + " --up z --scale 2 --quiet") == 0);
  const geomhair::strand_set in = geomhair::read_strands(dir / "in.hair");
  const geomhair::strand_set usda = geomhair::read_strands(dir / "out.usda");
  CHECK(usda.up_axis == 'z');
  // .hair does not say its up axis: taken as Y-up, so (x, y, z) -> (x, -z, y), then doubled.
  CHECK(usda.points(4, 0) == doctest::Approx(2 * in.points(4, 0)));
  CHECK(usda.points(4, 1) == doctest::Approx(-2 * in.points(4, 2)));
  CHECK(usda.points(4, 2) == doctest::Approx(2 * in.points(4, 1)));
  REQUIRE(cli("convert " + (dir / "in.hair") + " " + (dir / "pc.ply") + " --points-per-strand 7 --quiet") == 0);
  const geomhair::strand_set pc = geomhair::read_strands(dir / "pc.ply", {7});
  CHECK(pc.num_strands() == 4);
  CHECK(pc.num_points() == 28);
  CHECK(pc.points.row(0) == in.points.row(0));
  CHECK(geomhair::read_file(dir / "pc.ply").find("element strand") == std::string::npos);
  REQUIRE(cli("convert " + (dir / "pc.ply") + " " + (dir / "pc.npy") + " --points-per-strand 7 --quiet") == 0);
  CHECK(strands_test::same_points(geomhair::read_strands(dir / "pc.npy"), pc));
  REQUIRE(cli("info " + (dir / "in.hair") + " --json " + (dir / "info.json"), &out) == 0);
  CHECK(out.find("strands            4") != std::string::npos);
  const geomhair::json j = geomhair::json::parse_file(dir / "info.json");
  CHECK(j.at("strands").as_number() == 4);
  CHECK(j.at("points").as_number() == 24);
  CHECK(j.at("format").as_string() == "hair");
  CHECK(j.at("bounding_box").at("min").size() == 3);
  CHECK(j.at("length").contains("mean"));
  CHECK(j.at("segment_length").contains("max"));
  CHECK(cli("convert " + (dir / "in.hair") + " " + (dir / "x.abc"), &out) == 2);
  CHECK(out.find("cannot write '.abc' files") != std::string::npos);
  CHECK(cli("convert " + (dir / "in.hair") + " " + (dir / "x.ply") + " --up x", &out) == 2);
  CHECK(cli("info " + (dir / "missing.hair"), &out) == 1);
  geomhair_test::write_text(dir / "bad.data", "xx");
  CHECK(cli("info " + (dir / "bad.data"), &out) == 1);
  CHECK(out.find("bad.data (byte offset 0)") != std::string::npos);
}

TEST_CASE("cli eval: a set against itself is 1 everywhere, JSON keys, millimetre files") {
  geomhair_test::temp_dir dir("strands_cli_eval");
  std::string out;
  REQUIRE(cli("synth --style straight --seed 2 --strands 200 -o " + (dir / "a.ply") + " --quiet") == 0);
  REQUIRE(cli("eval " + (dir / "a.ply") + " " + (dir / "a.ply") + " --json " + (dir / "m.json") + " --quiet", &out) ==
          0);
  CHECK(out.find("2mm 20deg") != std::string::npos);
  const geomhair::json j = geomhair::json::parse_file(dir / "m.json");
  const auto& t = j.at("thresholds");
  REQUIRE(t.size() == 4);
  const double mm[4] = {2, 3, 4, 4}, deg[4] = {20, 30, 40, 90};
  for (std::size_t k = 0; k < 4; ++k) {
    CHECK(t[k].at("mm").as_number() == mm[k]);
    CHECK(t[k].at("deg").as_number() == deg[k]);
    CHECK(t[k].at("precision").as_number() == 1.0);
    CHECK(t[k].at("recall").as_number() == 1.0);
    CHECK(t[k].at("f1").as_number() == 1.0);
  }
  // The same strands in millimetres with --mm-per-unit 1 score the same; read as metres they
  // are 1000 times too spread out for the thresholds and a shifted copy no longer matches.
  REQUIRE(cli("convert " + (dir / "a.ply") + " " + (dir / "mm.hair") + " --scale 1000 --quiet") == 0);
  REQUIRE(cli("convert " + (dir / "a.ply") + " " + (dir / "b.hair") + " --scale 1010 --quiet") == 0);
  REQUIRE(cli("eval " + (dir / "b.hair") + " " + (dir / "mm.hair") + " --mm-per-unit 1 --bidirectional --json " +
              (dir / "b.json") + " --quiet") == 0);
  const geomhair::json b = geomhair::json::parse_file(dir / "b.json");
  CHECK(b.at("bidirectional").as_bool());
  CHECK(b.at("thresholds")[0].at("precision").as_number() < 1.0);
  CHECK(cli("eval " + (dir / "a.ply"), &out) == 2);
}

TEST_CASE("cli scan-mesh and preview") {
  geomhair_test::temp_dir dir("strands_cli_scan");
  std::string out;
  REQUIRE(cli("synth --style ponytail --seed 4 --strands 200 -o " + (dir / "p.obj") + " --head " + (dir / "head.ply") +
              " --quiet") == 0);
  REQUIRE(cli("scan-mesh " + (dir / "p.obj") + " -o " + (dir / "scan.obj") +
              " --densify 2 --voxel 0.005 --holes 3 --noise 0.0005 --quiet") == 0);
  const geomhair::mesh_arrays scan = geomhair::read_mesh(dir / "scan.obj");
  const geomhair::HalfedgeMesh mesh(scan.V, scan.F);
  CHECK(mesh.repairs().total() == 0);
  CHECK(scan.F.rows() > 500);
  // Joined with a head mesh file (the proxy written by synth): closed, and the same bytes twice.
  for (const char* name : {"joined1.ply", "joined2.ply"})
    REQUIRE(cli("scan-mesh " + (dir / "p.obj") + " -o " + (dir / name) + " --head " + (dir / "head.ply") +
                " --voxel 0.01 --quiet") == 0);
  const geomhair::mesh_arrays joined = geomhair::read_mesh(dir / "joined1.ply");
  const geomhair::HalfedgeMesh joined_mesh(joined.V, joined.F);
  CHECK(joined_mesh.repairs().total() == 0);
  CHECK(joined_mesh.num_border_halfedges() == 0);
  // The head is inside the joined surface's box (within a voxel or two).
  const geomhair::mesh_arrays head = geomhair::read_mesh(dir / "head.ply");
  CHECK((joined.V.colwise().minCoeff() - head.V.colwise().minCoeff()).maxCoeff() < 0.02);
  CHECK((head.V.colwise().maxCoeff() - joined.V.colwise().maxCoeff()).maxCoeff() < 0.02);
  CHECK(geomhair::read_file(dir / "joined1.ply") == geomhair::read_file(dir / "joined2.ply"));
  REQUIRE(cli("preview " + (dir / "p.obj") + " -o " + (dir / "p.png") + " --head " + (dir / "head.ply") +
              " --views front,back --size 96 --quiet") == 0);
  const geomhair::byte_image img = geomhair::read_image(dir / "p.png");
  CHECK(img.width == 2 * 96);
  CHECK(img.height == 96);
  CHECK(img.channels == 3);
  // Other up axes and fronts (hairutil's Bangs is x up, facing -y).
  REQUIRE(cli("preview " + (dir / "p.obj") + " -o " + (dir / "x.png") +
              " --up x --front -y --views front,back --size 64 --quiet") == 0);
  const geomhair::byte_image xi = geomhair::read_image(dir / "x.png");
  CHECK(xi.width == 128);
  CHECK(cli("preview " + (dir / "p.obj") + " -o " + (dir / "q.png") + " --up x --front -x", &out) == 2);
  CHECK(out.find("must differ") != std::string::npos);
  CHECK(cli("preview " + (dir / "p.obj") + " -o " + (dir / "q.png") + " --front up", &out) == 2);
  CHECK(cli("preview " + (dir / "p.obj") + " -o " + (dir / "q.png") + " --views left", &out) == 2);
  CHECK(cli("preview " + (dir / "p.obj"), &out) == 2);
}

TEST_CASE("cli scan-mesh --strands-out: the densified strands the scan is made of") {
  geomhair_test::temp_dir dir("strands_cli_scan_out");
  std::string out;
  REQUIRE(cli("synth --style bangs --seed 5 --strands 60 --length short -o " + (dir / "g.hair") + " --quiet") == 0);
  for (const char* name : {"d1.ply", "d2.ply"})
    REQUIRE(cli("scan-mesh " + (dir / "g.hair") + " -o " + (dir / "scan.ply") + " --densify 3 --seed 9 --voxel 0.01" +
                " --strands-out " + (dir / name) + " --quiet") == 0);
  const geomhair::strand_set guides = geomhair::read_strands(dir / "g.hair");
  const geomhair::strand_set dense = geomhair::read_strands(dir / "d1.ply");
  CHECK(dense.num_strands() == 4 * guides.num_strands());
  geomhair::densify_options d;
  d.per_guide = 3;
  d.seed = 9;
  const geomhair::strand_set expect = geomhair::densify_strands(guides, d);
  REQUIRE(dense.num_points() == expect.num_points());
  CHECK((dense.points - expect.points).cwiseAbs().maxCoeff() < 1e-6);  // PLY stores float32
  CHECK(dense.up_axis == guides.up_axis);
  CHECK(geomhair::read_file(dir / "d1.ply") == geomhair::read_file(dir / "d2.ply"));
  // The scan is a surface around those strands: nearly all their points are inside its box (lone
  // thin tips may fall below the iso level), and the box is no more than a few voxels larger.
  const geomhair::mesh_arrays scan = geomhair::read_mesh(dir / "scan.ply");
  const Eigen::RowVector3d lo = scan.V.colwise().minCoeff(), hi = scan.V.colwise().maxCoeff();
  Eigen::Index inside = 0;
  for (Eigen::Index i = 0; i < dense.points.rows(); ++i)
    inside += (dense.points.row(i).array() >= lo.array()).all() && (dense.points.row(i).array() <= hi.array()).all();
  CHECK(double(inside) > 0.99 * double(dense.points.rows()));
  CHECK((dense.points.colwise().minCoeff() - lo).maxCoeff() < 0.03);
  CHECK((hi - dense.points.colwise().maxCoeff()).maxCoeff() < 0.03);
  // Without --densify the input strands themselves, in another format; a bad extension fails first.
  REQUIRE(cli("scan-mesh " + (dir / "g.hair") + " -o " + (dir / "s2.ply") + " --voxel 0.01 --strands-out " +
              (dir / "g.usda") + " --quiet") == 0);
  const geomhair::strand_set usda = geomhair::read_strands(dir / "g.usda");
  REQUIRE(usda.counts == guides.counts);
  CHECK((usda.points - guides.points).cwiseAbs().maxCoeff() < 1e-6);
  CHECK(cli("scan-mesh " + (dir / "g.hair") + " -o " + (dir / "s3.ply") + " --strands-out " + (dir / "g.abc"), &out) ==
        2);
  CHECK(out.find("cannot write '.abc' files") != std::string::npos);
  CHECK(!std::filesystem::exists(dir / "s3.ply"));
}

TEST_CASE("cli synth --scalp/--head: growing on a user's meshes, their units and up axis") {
  geomhair_test::temp_dir dir("strands_cli_synth_mesh");
  geomhair::mesh_arrays scalp;
  const geomhair::mesh_arrays head = strands_test::bumpy_head(&scalp, 24, 40);
  geomhair::write_mesh(dir / "head.ply", head);
  geomhair::write_mesh(dir / "scalp.ply", scalp);
  REQUIRE(geomhair::read_mesh(dir / "scalp.ply").has_uv());
  std::string out;
  const std::string common =
      " --seed 2 --strands 150 --length short --scalp " + (dir / "scalp.ply") + " --head " + (dir / "head.ply");
  REQUIRE(cli("synth --style bun" + common + " -o " + (dir / "a.hair") + " --scan " + (dir / "scan.ply") +
              " --hair-map " + (dir / "map.npz") + " --voxel 0.008 --quiet") == 0);
  REQUIRE(cli("synth --style bun" + common + " -o " + (dir / "b.hair") + " --quiet") == 0);
  CHECK(geomhair::read_file(dir / "a.hair") == geomhair::read_file(dir / "b.hair"));
  const geomhair::strand_set a = geomhair::read_strands(dir / "a.hair");
  CHECK(a.num_strands() == 150);
  const geomhair::mesh_arrays scan = geomhair::read_mesh(dir / "scan.ply");
  const geomhair::HalfedgeMesh scan_mesh(scan.V, scan.F);
  CHECK(scan_mesh.repairs().total() == 0);
  CHECK(scan_mesh.num_border_halfedges() == 0);
  CHECK(geomhair::read_file(dir / "map.npz").size() > 256 * 256 * 12);
  // The head mesh is read, not written, with --scalp.
  CHECK(geomhair::read_mesh(dir / "head.ply").V == head.V.cast<float>().cast<double>());
  // The same meshes in millimetres (guessed from their size) give the hair in millimetres.
  geomhair::mesh_arrays head_mm = head, scalp_mm = scalp;
  head_mm.V *= 1000;
  scalp_mm.V *= 1000;
  geomhair::write_mesh(dir / "head_mm.ply", head_mm);
  geomhair::write_mesh(dir / "scalp_mm.ply", scalp_mm);
  REQUIRE(cli("synth --style bun --seed 2 --strands 150 --length short --scalp " + (dir / "scalp_mm.ply") + " --head " +
              (dir / "head_mm.ply") + " -o " + (dir / "mm.hair") + " --quiet") == 0);
  const geomhair::strand_set mm = geomhair::read_strands(dir / "mm.hair");
  CHECK((mm.points.colwise().minCoeff() / 1000 - a.points.colwise().minCoeff()).cwiseAbs().maxCoeff() < 0.01);
  CHECK((mm.points.colwise().maxCoeff() / 1000 - a.points.colwise().maxCoeff()).cwiseAbs().maxCoeff() < 0.01);
  // Z-up meshes (turned as convert --up z turns them) grow the same hair turned: (x, y, z) -> (x, -z, y).
  geomhair::mesh_arrays head_z = head, scalp_z = scalp;
  for (geomhair::mesh_arrays* m : {&head_z, &scalp_z}) {
    const Eigen::VectorXd y = m->V.col(1);
    m->V.col(1) = -m->V.col(2);
    m->V.col(2) = y;
  }
  geomhair::write_mesh(dir / "head_z.ply", head_z);
  geomhair::write_mesh(dir / "scalp_z.ply", scalp_z);
  REQUIRE(cli("synth --style bun --seed 2 --strands 150 --length short --up z --scalp " + (dir / "scalp_z.ply") +
              " --head " + (dir / "head_z.ply") + " -o " + (dir / "z.usda") + " --quiet") == 0);
  const geomhair::strand_set z = geomhair::read_strands(dir / "z.usda");
  CHECK(z.up_axis == 'z');
  CHECK(std::abs(z.points.col(2).maxCoeff() - a.points.col(1).maxCoeff()) < 0.01);
  CHECK(std::abs(z.points.col(2).minCoeff() - a.points.col(1).minCoeff()) < 0.01);
  CHECK(std::abs(-z.points.col(1).maxCoeff() - a.points.col(2).minCoeff()) < 0.01);
  // Without UVs: a clear error.
  geomhair::write_mesh(dir / "no_uv.ply", head.V, head.F);
  CHECK(cli("synth --style bun --seed 1 --scalp " + (dir / "no_uv.ply") + " -o " + (dir / "x.hair"), &out) == 1);
  CHECK(out.find("no per-vertex UVs") != std::string::npos);
  CHECK(cli("synth --style bun --seed 1 --front -y -o " + (dir / "x.hair"), &out) == 2);
}
