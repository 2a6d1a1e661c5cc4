// geomhair guide-eval: the median angle between strands and orientation guides (a reconstruct
// run's orientations_3d.ply, the crest lines), over the segments with a guide nearby
// (recon/guide_agreement.hpp).

#include <cstdio>
#include <string>

#include <geomhair/mesh/oriented_points_ply.hpp>
#include <geomhair/recon/guide_agreement.hpp>
#include <geomhair/strands/strand_io.hpp>

#include "cli.hpp"

namespace {

int run_guide_eval(geomhair_cli::arguments& args) {
  args.value_option("--radius", "R", "segments with a guide within R (strand units) count (default 0.005)");
  args.value_option("--json", "OUT", "also write the figures as JSON");
  if (!args.parse(2, 2)) return 0;
  args.output_file("--json", {"json"});
  const double radius = args.number("--radius", 0.005, 1e-12, 1e12);
  const geomhair::strand_set strands = geomhair::read_strands(args.positional(0));
  const geomhair::oriented_points guides = geomhair::read_oriented_points_ply(args.positional(1));
  if (guides.empty()) throw geomhair::error("holds no guide points", args.positional(1));
  const geomhair::guide_agreement a = geomhair::measure_guide_agreement(strands, guides, radius);
  std::printf("median angle to the guides %.1f deg (mean %.1f) over %.1f%% of %zu segments (a guide within %g)\n",
              a.median_angle_degrees, a.mean_angle_degrees, 100 * a.share_near_guides, a.segments, radius);
  if (args.has("--json")) {
    geomhair::json j = a.to_json();
    j["radius"] = radius;
    j.save(args.get("--json"));
  }
  return 0;
}

geomhair_cli::registrar reg_guide_eval{
    {"guide-eval", "STRANDS GUIDES.ply [--radius R] [--json OUT]",
     "median angle between strands and orientation guides (e.g. orientations_3d.ply)", run_guide_eval}};

}  // namespace
