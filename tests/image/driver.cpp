#include <geomhair/core/json.hpp>
#include <geomhair/image/skeletonize.hpp>
#include <geomhair/mesh/oriented_points_ply.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/render/png.hpp>

#include <filesystem>

#include "grooved_mesh.hpp"
#include "image_test_support.hpp"

namespace {
std::string cli() { return std::string("'") + GEOMHAIR_CLI + "' "; }
std::string q(const std::string& s) { return "'" + s + "' "; }
}  // namespace

TEST_CASE("driver: geomhair skeleton writes the graph, the paths and a skeleton PNG identical to skeletonize") {
  geomhair_test::temp_dir dir("image_driver_skeleton");
  // A colour image: the shapes are in the first channel only (the others are noise-free junk).
  geomhair::byte_image img(60, 40, 3, 0);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 60; ++x) {
      const bool bar = y >= 8 && y < 14 && x >= 5 && x < 55;
      const bool stem = x >= 28 && x < 32 && y >= 14 && y < 36;
      img(x, y, 0) = bar || stem ? 200 : 0;
      img(x, y, 1) = 255;
      img(x, y, 2) = std::uint8_t(x);
    }
  geomhair::write_png(dir / "in.png", img);
  std::string out;
  REQUIRE_MESSAGE(geomhair_test::run(cli() + "skeleton " + q(dir / "in.png") + "-o " + q(dir / "paths.json") +
                                         "--skeleton " + q(dir / "skel.png") + "--quiet",
                                     &out) == 0,
                  out);
  const auto json = geomhair::json::parse_file(dir / "paths.json");
  CHECK(json.at("width").as_number() == 60);
  CHECK(json.at("height").as_number() == 40);
  CHECK(json.at("components").as_number() == 1);
  const auto& branches = json.at("branches").as_array();
  CHECK(branches.size() == 3);  // a T: three tip-junction branches
  for (const auto& b : branches) {
    CHECK(b.at("type").as_string() == "tip-junction");
    CHECK(b.at("type_code").as_number() == 1);
    CHECK(b.at("pixels").size() >= 2);
  }
  int junctions = 0;
  for (const auto& n : json.at("nodes").as_array()) junctions += n.at("kind").as_string() == "junction";
  CHECK(junctions == 1);
  const auto& paths = json.at("paths").as_array();
  REQUIRE(paths.size() >= 1);
  CHECK(paths[0].at("length").as_number() > 40);
  CHECK(paths[0].at("angles").size() == paths[0].at("pixels").size());
  // SKEL.png: 255 on skeletonize's pixels, 0 elsewhere.
  geomhair::byte_image binary(60, 40, 1, 0);
  for (std::size_t i = 0; i < binary.data.size(); ++i) binary.data[i] = img.at_index(i, 0) != 0;
  const auto expected = geomhair::skeletonize(binary);
  const auto skel = geomhair::read_image(dir / "skel.png");
  REQUIRE(skel.channels == 1);
  for (std::size_t i = 0; i < skel.data.size(); ++i) CHECK(skel.data[i] == (expected.data[i] ? 255 : 0));
  // The same image gives the same bytes, whatever the thread count.
  REQUIRE(geomhair_test::run(
              cli() + "skeleton " + q(dir / "in.png") + "-o " + q(dir / "again.json") + "--quiet --threads 1", &out) ==
          0);
  CHECK(geomhair::read_file(dir / "again.json") == geomhair::read_file(dir / "paths.json"));
  // --compact: one line, flat pixel lists, the same pixels.
  REQUIRE(geomhair_test::run(
              cli() + "skeleton " + q(dir / "in.png") + "-o " + q(dir / "compact.json") + "--compact --quiet", &out) ==
          0);
  const std::string compact_text = geomhair::read_file(dir / "compact.json");
  CHECK(compact_text.find('\n') == std::string::npos);
  const auto compact = geomhair::json::parse(compact_text);
  CHECK(compact.at("pixel_layout").as_string().find("flat") != std::string::npos);
  REQUIRE(compact.at("branches").size() == branches.size());
  for (std::size_t i = 0; i < branches.size(); ++i)
    CHECK(compact.at("branches")[i].at("pixels").size() == 2 * branches[i].at("pixels").size());
  CHECK(compact.at("path_settings").at("window").as_number() == json.at("path_settings").at("window").as_number());
  // Bad use: no output (exit 2), unreadable input (exit 1).
  CHECK(geomhair_test::run(cli() + "skeleton " + q(dir / "in.png"), &out) == 2);
  geomhair_test::write_text(dir / "bad.png", "not a png");
  CHECK(geomhair_test::run(cli() + "skeleton " + q(dir / "bad.png") + "-o " + q(dir / "x.json"), &out) == 1);
  CHECK(out.find("bad.png") != std::string::npos);
}

TEST_CASE("driver: geomhair orient2d writes oriented points on the mesh and the debug pictures") {
  geomhair_test::temp_dir dir("image_driver_orient2d");
  image_test::grooved_cylinder shape;
  shape.segments = 160;
  shape.stacks = 56;
  shape.width = 0.05;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape.build(V, F);
  geomhair::write_mesh(dir / "cylinder.ply", V, F);
  std::string out;
  REQUIRE_MESSAGE(
      geomhair_test::run(cli() + "orient2d " + q(dir / "cylinder.ply") + "-o " + q(dir / "orient.ply") +
                             "--views 2 --size 96 --up z --detector ridge --debug " + q(dir / "debug") + "--threads 1",
                         &out) == 0,
      out);
  CHECK(out.find("oriented points") != std::string::npos);
  const auto points = geomhair::read_oriented_points_ply(dir / "orient.ply");
  points.validate();
  CHECK(points.size() > 50);
  for (Eigen::Index i = 0; i < Eigen::Index(points.size()); ++i) {
    const double r = std::hypot(points.positions(i, 0), points.positions(i, 1));
    CHECK(r >= shape.radius - shape.depth - 1e-6);
    CHECK(r <= shape.radius + 1e-6);
  }
  for (const char* view : {"view_00_", "view_01_"})
    for (const char* kind : {"render", "edges", "skeleton", "overlay"}) {
      const std::string file = dir / (std::string("debug/") + view + kind + ".png");
      REQUIRE_MESSAGE(std::filesystem::exists(file), file);
      const auto png = geomhair::read_image(file);
      CHECK(png.width == 96);
      CHECK(png.channels == (std::string(kind) == "overlay" ? 3 : 1));
    }
  // The Gabor baseline runs through the same pipeline.
  REQUIRE_MESSAGE(geomhair_test::run(cli() + "orient2d " + q(dir / "cylinder.ply") + "-o " + q(dir / "gabor.ply") +
                                         "--views 1 --size 64 --up z --detector gabor --quiet",
                                     &out) == 0,
                  out);
  CHECK(geomhair::read_oriented_points_ply(dir / "gabor.ply").size() > 10);
  // TEED with the built-in weights (models/teed.safetensors) too, when this build has them.
  if (std::filesystem::exists(geomhair_test::source_dir() + "/models/teed.safetensors")) {
    REQUIRE_MESSAGE(geomhair_test::run(cli() + "orient2d " + q(dir / "cylinder.ply") + "-o " + q(dir / "teed.ply") +
                                           "--views 1 --size 64 --up z --detector teed --quiet",
                                       &out) == 0,
                    out);
    CHECK(geomhair::read_oriented_points_ply(dir / "teed.ply").size() > 10);
  }
  CHECK(geomhair_test::run(
            cli() + "orient2d " + q(dir / "cylinder.ply") + "-o " + q(dir / "x.ply") + "--detector canny", &out) == 2);
  CHECK(geomhair_test::run(
            cli() + "orient2d " + q(dir / "cylinder.ply") + "-o " + q(dir / "x.ply") + "--teed " + q(dir / "gabor.ply"),
            &out) == 2);
  CHECK(out.find("--teed needs --detector teed") != std::string::npos);
  CHECK(geomhair_test::run(cli() + "orient2d " + q(dir / "cylinder.ply") + "-o " + q(dir / "x.ply") +
                               "--detector teed --teed " + q(dir / "gabor.ply"),
                           &out) == 1);
  CHECK(out.find("gabor.ply") != std::string::npos);
  CHECK(geomhair_test::run(cli() + "orient2d " + q(dir / "missing.ply") + "-o " + q(dir / "x.ply"), &out) == 1);
}
