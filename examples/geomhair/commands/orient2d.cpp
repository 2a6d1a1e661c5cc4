// geomhair orient2d: 2D strand orientations of a mesh from head-light renders (edge detector,
// skeleton, longest paths), lifted to 3D oriented points.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <geomhair/core/stopwatch.hpp>
#include <geomhair/image/gabor.hpp>
#include <geomhair/image/multiview_orientations.hpp>
#include <geomhair/image/ridge_detector.hpp>
#include <geomhair/mesh/oriented_points_ply.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/mesh/vertex_normals.hpp>
#include <geomhair/render/png.hpp>

#include "cli.hpp"
#include "detector_choice.hpp"

namespace {

// A colour wheel over line angles in [0, pi): 0 red, 60 degrees green, 120 degrees blue.
void angle_colour(double theta, float rgb[3]) {
  const double h = std::fmod(theta / geomhair::pi * 3.0, 3.0);  // 0..3 over the half turn
  for (int c = 0; c < 3; ++c) {
    double d = std::abs(h - c);
    d = std::min(d, 3.0 - d);  // distance on the wheel, 0..1.5
    rgb[c] = float(std::clamp(1.0 - d, 0.0, 1.0));
  }
}

void write_debug(const std::string& dir, std::size_t k, const geomhair::multiview_view& view) {
  char prefix[32];
  std::snprintf(prefix, sizeof prefix, "view_%02zu_", k);
  const std::string base = (std::filesystem::path(dir) / prefix).string();
  geomhair::write_png(base + "render.png", view.render);
  geomhair::write_png(base + "edges.png", geomhair::normalize_range(view.response.strength));
  geomhair::byte_image skeleton = view.skeleton;
  for (auto& v : skeleton.data) v = v ? 255 : 0;
  geomhair::write_png(base + "skeleton.png", skeleton);
  // The kept paths over a darkened render, coloured by their angle.
  geomhair::float_image overlay = geomhair::grey_to_rgb(view.render);
  for (auto& v : overlay.data) v *= 0.6f;
  for (std::size_t i = 0; i < overlay.pixel_count(); ++i) {
    const float theta = view.paths.angle.data[i];
    if (!std::isfinite(theta)) continue;
    float rgb[3];
    angle_colour(theta, rgb);
    for (int c = 0; c < 3; ++c) overlay.at_index(i, c) = rgb[c];
  }
  geomhair::write_png(base + "overlay.png", overlay);
}

int run_orient2d(geomhair_cli::arguments& args) {
  args.value_option("--output", "ORIENT.ply", "oriented points: positions, unit directions as nx ny nz, weight, line",
                    "-o");
  args.value_option("--views", "N", "number of views, on rings at elevations -15, 15 and 30 degrees (default 54)");
  args.value_option("--size", "PX", "render width and height in pixels (default 512)");
  args.value_option("--detector", "ridge|gabor|teed",
                    "edge detector: multi-scale Hessian ridges (default), the Gabor bank or TEED");
  args.value_option("--teed", "FILE",
                    "TEED weights (safetensors; default: the built-in ones, models/teed.safetensors)");
  args.value_option("--up", "x|y|z", "the mesh's up axis, around which the rings of views turn (default y)");
  args.value_option("--debug", "DIR", "write per view: render, edge map, skeleton and paths coloured by angle (PNG)");
  if (!args.parse(1, 1)) return 0;
  const std::string input = args.positional(0);
  args.require("--output");
  const std::string output = args.output_file("--output", {"ply"});
  const std::string debug = args.output_folder("--debug");

  geomhair::multiview_params params;
  params.rig.views = int(args.integer("--views", params.rig.views, 1, 10000));
  params.rig.width = params.rig.height = int(args.integer("--size", 512, 16, 8192));
  const std::string detector_name =
      args.choice("--detector", {"ridge", "gabor", "teed"}, geomhair_cli::default_detector_name());
  const geomhair::edge_detector detector = geomhair_cli::make_detector_choice(detector_name, args.get("--teed", ""));
  const std::string up = args.choice("--up", {"x", "y", "z"}, "y");
  if (up == "x") {
    params.rig.up = Eigen::Vector3d::UnitX();
    params.rig.front = Eigen::Vector3d::UnitZ();
  } else if (up == "z") {
    params.rig.up = Eigen::Vector3d::UnitZ();
    params.rig.front = -Eigen::Vector3d::UnitY();
  }
  auto& bar = args.progress();
  const geomhair::progress_callback progress = bar.callback();
  const geomhair::mesh_arrays mesh = geomhair::read_mesh(input);
  if (mesh.F.rows() == 0) throw geomhair::error("the mesh has no faces", input);
  // The debug folder is created once the input is known to be good.
  if (!debug.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(debug, ec);
    if (ec) throw geomhair::error("cannot create the debug folder: " + ec.message(), debug);
  }
  geomhair::stopwatch clock;
  const Eigen::MatrixXd N = geomhair::vertex_normals(mesh.V, mesh.F);
  std::size_t skeleton_pixels = 0, paths = 0;
  const geomhair::oriented_points points = geomhair::multiview_orientations(
      mesh.V, mesh.F, N, detector, params, progress, [&](std::size_t k, const geomhair::multiview_view& view) {
        for (auto v : view.skeleton.data) skeleton_pixels += v;
        paths += view.paths.paths.size();
        if (!debug.empty()) write_debug(debug, k, view);
      });
  const double seconds = clock.seconds();
  geomhair::write_oriented_points_ply(output, points);
  if (!args.quiet())
    std::fprintf(stderr,
                 "%lld faces, %d views at %dx%d (%s): %zu skeleton pixels, %zu paths, %zu oriented points in %.2f s\n",
                 static_cast<long long>(mesh.F.rows()), params.rig.views, params.rig.width, params.rig.height,
                 detector_name.c_str(), skeleton_pixels, paths, points.size(), seconds);
  return 0;
}

geomhair_cli::registrar reg_orient2d{
    {"orient2d", "MESH -o ORIENT.ply [--views N] [--size PX] [--detector ridge|gabor|teed] [--debug DIR]",
     "2D strand orientations from head-light renders, lifted to 3D oriented points", run_orient2d}};

}  // namespace
