// geomhair convert: strands from one file format to another, with axis, scale and resampling.

#include <cstdio>
#include <string>

#include <geomhair/strands/resample_strands.hpp>
#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/transform_strands.hpp>

#include "cli.hpp"

namespace {

int run_convert(geomhair_cli::arguments& args) {
  args.value_option("--up", "y|z",
                    "up axis of the output; the input is taken to have the other one unless it says (.usda)");
  args.value_option("--scale", "S", "multiply coordinates and thickness by S (e.g. 0.001 for mm to m)");
  args.value_option("--points-per-strand", "N",
                    "points per strand of vertex-only inputs (default 100); when given, the output is resampled "
                    "to N points per strand (and a .ply output is a vertex-only point cloud)");
  if (!args.parse(2, 2)) return 0;
  const std::string in = args.positional(0);
  const std::string out = args.output_positional(1, "output", geomhair_cli::strand_extensions());
  const std::string up = args.choice("--up", {"y", "z"}, "");
  const double scale = args.number("--scale", 1.0, 1e-300, 1e300);
  const int points = int(args.integer("--points-per-strand", geomhair::default_points_per_strand, 2, 1000000));

  geomhair::strand_read_options read_options;
  read_options.points_per_strand = points;
  geomhair::strand_set set = geomhair::read_strands(in, read_options);
  const std::size_t strands_in = set.num_strands(), points_in = set.num_points();
  if (!up.empty()) {
    const char to = up[0];
    const char from = set.up_axis ? set.up_axis : (to == 'y' ? 'z' : 'y');
    geomhair::convert_up_axis(set, from, to);
  }
  if (args.has("--scale")) geomhair::scale_strands(set, scale);
  geomhair::strand_write_options write_options;
  if (args.has("--points-per-strand")) {
    int L = 0;
    if (!set.is_uniform(&L) || L != points) set = geomhair::resample_strands(set, points);
    write_options.ply_point_cloud = true;
  }
  geomhair::write_strands(out, set, write_options);
  if (!args.quiet())
    std::printf("%s: %zu strands, %zu points -> %s: %zu strands, %zu points\n", in.c_str(), strands_in, points_in,
                out.c_str(), set.num_strands(), set.num_points());
  return 0;
}

geomhair_cli::registrar reg_convert{{"convert", "IN OUT [--up y|z] [--scale S] [--points-per-strand N]",
                                     "convert strands between .hair .ply .data .bin .obj .npy .usda .tfx",
                                     run_convert}};

}  // namespace
