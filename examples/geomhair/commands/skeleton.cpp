// geomhair skeleton: skeleton of a binary image (bit-identical to scikit-image's skeletonize),
// its graph (skan semantics) and the longest paths with per-pixel orientations, as JSON.

#include <cstdio>
#include <string>

#include <geomhair/core/stopwatch.hpp>
#include <geomhair/image/path_orientation.hpp>
#include <geomhair/image/skeleton_json.hpp>
#include <geomhair/image/skeletonize.hpp>
#include <geomhair/render/png.hpp>

#include "cli.hpp"

namespace {

int run_skeleton(geomhair_cli::arguments& args) {
  args.value_option("--output", "PATHS.json", "nodes, branches (type, pixels) and the longest paths (pixels, angles)",
                    "-o");
  args.value_option("--skeleton", "SKEL.png", "the skeleton as an 8-bit PNG: 255 on the skeleton, 0 elsewhere");
  args.flag_option("--compact", "one-line JSON with flat pixel lists [x0, y0, x1, y1, ...] (about 60% of the size)");
  if (!args.parse(1, 1)) return 0;
  const std::string input = args.positional(0);
  args.require("--output");
  const std::string output = args.output_file("--output", {"json"});
  args.output_file("--skeleton", {"png"});

  // Any non-zero pixel of the first channel is foreground (16-bit images keep their small values).
  const geomhair::byte_image binary = geomhair::read_image_mask(input);

  geomhair::stopwatch clock;
  const geomhair::byte_image skeleton = geomhair::skeletonize(binary);
  const geomhair::skeleton_graph graph = geomhair::build_skeleton_graph(skeleton);
  // Paths as in the paper: small components dropped, spurs pruned, longest continuous paths.
  geomhair::orientation_path_params path_params;
  path_params.angle_image = false;  // the JSON holds the angles per path, not as an image
  const geomhair::orientation_paths paths = geomhair::extract_orientation_paths(skeleton, path_params);
  const double seconds = clock.seconds();

  geomhair::json settings = geomhair::json::object();
  settings["min_component_pixels"] = path_params.min_component_pixels;
  settings["spur_length"] = path_params.spur_length;
  settings["min_length"] = path_params.paths.min_length;
  settings["window"] = path_params.window;
  geomhair::json extra = geomhair::json::object();
  extra["path_settings"] = std::move(settings);
  // (no timing in the file: the same image gives the same bytes)
  geomhair::skeleton_json_options json_options;
  if (args.has("--compact")) json_options = {-1, true};
  std::string text;
  geomhair::write_skeleton_json(text, graph, paths.paths, paths.angles, &extra, json_options);
  geomhair::write_file_atomically(output, text);
  if (args.has("--skeleton")) {
    geomhair::byte_image png = skeleton;
    for (auto& v : png.data) v = v ? 255 : 0;
    geomhair::write_png(args.get("--skeleton"), png);
  }
  if (!args.quiet())
    std::fprintf(stderr, "%dx%d image: %zu skeleton pixels, %zu nodes, %zu branches, %zu paths in %.3f s\n",
                 binary.width, binary.height, graph.pixels.size(), graph.nodes.size(), graph.branches.size(),
                 paths.paths.size(), seconds);
  return 0;
}

geomhair_cli::registrar reg_skeleton{{"skeleton", "IMAGE -o PATHS.json [--skeleton SKEL.png]",
                                      "skeleton of a binary image, its graph and longest paths (JSON)", run_skeleton}};

}  // namespace
