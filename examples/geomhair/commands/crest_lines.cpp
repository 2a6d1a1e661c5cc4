// geomhair crest-lines: crest lines of a mesh as polylines, a JSON summary, and the 3D
// orientation guides they give.

#include <cstdio>
#include <string>

#include <geomhair/core/stopwatch.hpp>
#include <geomhair/crest.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/oriented_points_ply.hpp>
#include <geomhair/mesh/read_mesh.hpp>

#include "cli.hpp"

namespace {

int run_crest_lines(geomhair_cli::arguments& args) {
  args.value_option("--output", "LINES.ply", "crest lines: vertices with type, strength, line; edges", "-o");
  args.value_option("--json", "SUMMARY.json",
                    "summary: vertices, seconds, and per line its type, strength, length, points, closed");
  args.value_option("--orientations", "ORIENT.ply", "orientation guides: points with the unit direction as nx ny nz");
  args.value_option("--min-strength", "S", "drop lines with a strength (integral of |k| ds) below S (default 1)");
  args.value_option("--min-length", "L", "drop lines shorter than L times the bounding-box diagonal (default 0.01)");
  args.value_option("--min-cyclideness", "C",
                    "drop lines whose mean cyclideness times diagonal squared is below C (default 2)");
  args.value_option("--smoothing", "N", "iterations of extremality smoothing (default 0; noisy meshes get more)");
  args.value_option("--neighbours", "K", "grow k-rings until each fit has K vertices (default 16)");
  args.flag_option("--fixed-scale", "no noise-adaptive neighbourhoods: fit 2 rings (or --neighbours) everywhere");
  if (!args.parse(1, 1)) return 0;
  const std::string input = args.positional(0);
  args.require("--output");
  const std::string output = args.output_file("--output", {"ply"});
  args.output_file("--json", {"json"});
  args.output_file("--orientations", {"ply"});

  geomhair::crest_params params;
  params.filter.min_strength = args.number("--min-strength", params.filter.min_strength, 0, 1e12);
  params.filter.min_length = args.number("--min-length", params.filter.min_length, 0, 1e3);
  params.filter.min_cyclideness = args.number("--min-cyclideness", params.filter.min_cyclideness, 0, 1e300);
  params.smoothing_iterations = int(args.integer("--smoothing", params.smoothing_iterations, 0, 1000));
  params.curvature.min_points = std::size_t(args.integer("--neighbours", long(params.curvature.min_points), 10, 10000));
  if (args.has("--neighbours")) params.curvature.max_rings = 64;
  params.auto_scale = !args.has("--fixed-scale");

  auto& bar = args.progress();
  const geomhair::progress_callback progress = bar.callback();
  const geomhair::mesh_arrays file = geomhair::read_mesh(input);
  geomhair::stopwatch clock;
  const geomhair::HalfedgeMesh mesh(file.V, file.F, {}, progress);
  const auto result = geomhair::crest_lines(mesh, params, progress);
  geomhair::oriented_points guides;
  if (args.has("--orientations")) guides = geomhair::crest_orientations(result.lines);
  const double seconds = clock.seconds();

  geomhair::write_crest_lines_ply(output, result.lines);
  if (args.has("--json"))
    geomhair::crest_lines_summary(result.lines, mesh.num_vertices(), seconds).save(args.get("--json"));
  if (args.has("--orientations")) geomhair::write_oriented_points_ply(args.get("--orientations"), guides);
  if (!args.quiet()) {
    std::size_t ridges = 0;
    for (const auto& line : result.lines) ridges += line.type == geomhair::crest_type::ridge;
    std::fprintf(stderr, "%zu vertices: %zu crest lines (%zu ridges, %zu ravines) kept of %zu traced in %.3f s\n",
                 mesh.num_vertices(), result.lines.size(), ridges, result.lines.size() - ridges, result.traced,
                 seconds);
    if (result.rings > 0)
      std::fprintf(stderr, "noise %.3g (%.3g edge lengths): fits over %d rings, %d smoothing iterations\n",
                   result.noise, result.noise / result.mean_edge_length, result.rings, result.smoothing_iterations);
    if (mesh.repairs().total() > 0)
      std::fprintf(stderr, "mesh repairs: %s\n", mesh.repairs().to_json().dump(-1).c_str());
  }
  return 0;
}

geomhair_cli::registrar reg_crest_lines{
    {"crest-lines", "MESH -o LINES.ply [--json SUMMARY.json] [--orientations ORIENT.ply]",
     "crest lines (ridges and ravines) of a mesh, and the orientation guides they give", run_crest_lines}};

}  // namespace
