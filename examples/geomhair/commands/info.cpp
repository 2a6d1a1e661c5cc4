// geomhair info: what a strand file holds (strands, points, bounding box, lengths, segments).

#include <cstdio>
#include <string>

#include <geomhair/core/json.hpp>
#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/strand_statistics.hpp>

#include "cli.hpp"

namespace {

int run_info(geomhair_cli::arguments& args) {
  args.value_option("--json", "OUT", "also write the summary as JSON");
  if (!args.parse(1, 1)) return 0;
  args.output_file("--json", {"json"});
  const std::string path = args.positional(0);
  const geomhair::strand_set set = geomhair::read_strands(path);
  const geomhair::strand_summary s = geomhair::summarize_strands(set);
  std::printf("file               %s\n", path.c_str());
  std::printf("strands            %zu\n", s.strands);
  std::printf("points             %zu\n", s.points);
  std::printf("bounding box       [%.6g %.6g %.6g] .. [%.6g %.6g %.6g]\n", s.box_min.x(), s.box_min.y(), s.box_min.z(),
              s.box_max.x(), s.box_max.y(), s.box_max.z());
  std::printf("%-18s %12s %12s %12s %12s\n", "", "min", "mean", "median", "max");
  auto row = [](const char* name, const geomhair::value_summary& v) {
    std::printf("%-18s %12.6g %12.6g %12.6g %12.6g\n", name, v.min, v.mean, v.median, v.max);
  };
  row("points per strand", s.points_per_strand);
  row("strand length", s.length);
  row("segment length", s.segment_length);
  row("curvature", s.curvature);
  std::string attributes;
  if (s.has_thickness) attributes += " thickness";
  if (s.has_transparency) attributes += " transparency";
  if (s.has_colors) attributes += " colors";
  if (s.has_root_uv) attributes += " root_uv";
  std::printf("attributes        %s\n", attributes.empty() ? " none" : attributes.c_str());
  if (set.up_axis || set.meters_per_unit > 0)
    std::printf("declared           up %c, %g metres per unit\n", set.up_axis ? char(set.up_axis - 32) : '?',
                set.meters_per_unit);
  if (args.has("--json")) {
    geomhair::json j = s.to_json();
    geomhair::json out = geomhair::json::object();
    out["file"] = path;
    out["format"] = geomhair::strand_format_name(geomhair::strand_format_from_path(path));
    for (const auto& [key, value] : j.as_object()) out[key] = value;
    out.save(args.get("--json"));
  }
  return 0;
}

geomhair_cli::registrar reg_info{
    {"info", "FILE [--json OUT]", "strands, points, bounding box, length and segment statistics", run_info}};

}  // namespace
