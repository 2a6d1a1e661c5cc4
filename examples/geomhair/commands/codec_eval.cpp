// geomhair codec-eval: encodes and decodes every strand of a file with a strand codec and
// reports the reconstruction error.
//
// Strands are resampled to the codec's points per strand and expressed in root frames: with
// --scalp, the frame of the nearest scalp point (face normal, the face's UV +u direction, as
// reconstruct's hair map); without, a frame from the strand alone (normal = the direction of
// its first segment, t = world +x made tangent, or +y when +x is nearly along the normal).

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <geomhair/core/json.hpp>
#include <geomhair/mesh/aabb_tree.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/recon/codec_train.hpp>
#include <geomhair/strands/resample_strands.hpp>
#include <geomhair/strands/strand_frames.hpp>
#include <geomhair/strands/strand_io.hpp>

#include "cli.hpp"
#include "codec_choice.hpp"

namespace {

int run_codec_eval(geomhair_cli::arguments& args) {
  args.value_option("--scalp", "MESH", "scalp mesh with UVs: root frames from the nearest surface point");
  args.value_option("--mm-per-unit", "X", "millimetres per unit of the strand file (default 1000: metres)");
  args.value_option("--json", "OUT", "also write the errors as JSON");
  if (!args.parse(2, 2)) return 0;
  const std::string codec_name = args.positional(0), path = args.positional(1);
  const double mm_per_unit = args.number("--mm-per-unit", 1000.0, 1e-300, 1e300);
  const std::unique_ptr<geomhair::strand_codec> codec = geomhair_cli::load_codec_choice(codec_name);
  const int L = codec->points_per_strand();
  geomhair::strand_set set = geomhair::read_strands(path);
  if (set.num_strands() == 0) throw geomhair::error("no strands", path);
  for (std::size_t s = 0; s < set.num_strands(); ++s)
    if (set.counts[s] < 2) throw geomhair::error("strand " + std::to_string(s) + " has fewer than 2 points", path);
  const std::size_t S = set.num_strands();
  std::vector<geomhair::root_frame> frames;
  if (args.has("--scalp")) {
    frames.resize(S);
    const std::string mesh_path = args.get("--scalp");
    const geomhair::mesh_arrays m = geomhair::read_mesh(mesh_path);
    if (!m.has_uv()) throw geomhair::error("the scalp mesh has no per-vertex UVs", mesh_path);
    if (m.F.rows() == 0 || m.F.cols() != 3) throw geomhair::error("the scalp mesh has no triangles", mesh_path);
    const geomhair::aabb_tree tree(m.V, m.F);
    const auto offsets = set.offsets();
    geomhair::parallel_for(
        0, S,
        [&](std::size_t s) {
          const Eigen::Vector3d root = set.points.row(Eigen::Index(offsets[s])).transpose();
          const geomhair::closest_point_result c = tree.closest_point(root);
          if (c.face < 0) throw geomhair::error("no scalp point near strand " + std::to_string(s), mesh_path);
          const Eigen::Vector3d p0 = m.V.row(m.F(c.face, 0)).transpose(), p1 = m.V.row(m.F(c.face, 1)).transpose(),
                                p2 = m.V.row(m.F(c.face, 2)).transpose();
          const Eigen::Vector2d q0 = m.UV.row(m.F(c.face, 0)).transpose(), q1 = m.UV.row(m.F(c.face, 1)).transpose(),
                                q2 = m.UV.row(m.F(c.face, 2)).transpose();
          Eigen::Vector3d normal = (p1 - p0).cross(p2 - p0);
          const double du1 = q1.x() - q0.x(), dv1 = q1.y() - q0.y(), du2 = q2.x() - q0.x(), dv2 = q2.y() - q0.y();
          const double det = du1 * dv2 - du2 * dv1;
          const Eigen::Vector3d dpdu = std::abs(det) > 1e-300
                                           ? Eigen::Vector3d(((p1 - p0) * dv2 - (p2 - p0) * dv1) / det)
                                           : Eigen::Vector3d(p1 - p0);
          // Faces are oriented outwards only up to the mesh's convention: the normal is turned to
          // the side the strand grows to.
          const Eigen::Vector3d first = set.points.row(Eigen::Index(offsets[s]) + 1).transpose() - root;
          if (normal.dot(first) < 0) normal = -normal;
          if (!(normal.norm() > 0)) normal = first.norm() > 0 ? first : Eigen::Vector3d::UnitZ();
          frames[s] = geomhair::make_root_frame(root, normal, dpdu);
        },
        64);
  }
  const geomhair::strand_rows X =
      geomhair::codec_rows_from_strands(set, L, mm_per_unit, frames.empty() ? nullptr : &frames);
  const geomhair::codec_error e = geomhair::measure_codec(*codec, X, 1000.0);
  std::printf(
      "codec %s on %s: %zu strands, point error mean %.3f mm, median %.3f mm, p90 %.3f mm, max %.3f mm; median angle "
      "%.2f deg\n",
      codec->name().c_str(), path.c_str(), e.strands, e.mean_mm, e.median_mm, e.p90_mm, e.max_mm, e.median_angle_deg);
  if (args.has("--json")) {
    geomhair::json j = geomhair::json::object();
    j["codec"] = codec->name();
    j["strands"] = double(e.strands);
    j["mean_mm"] = e.mean_mm;
    j["median_mm"] = e.median_mm;
    j["p90_mm"] = e.p90_mm;
    j["max_mm"] = e.max_mm;
    j["median_angle_deg"] = e.median_angle_deg;
    j["frames"] = args.has("--scalp") ? "scalp" : "strand";
    j.save(args.get("--json"));
  }
  return 0;
}

geomhair_cli::registrar reg_codec_eval{
    {"codec-eval", "CODEC STRANDS [--scalp MESH] [--mm-per-unit X] [--json OUT]",
     "encode and decode strands with a codec (file, default, learned or pca-v0) and report the error", run_codec_eval}};

}  // namespace
