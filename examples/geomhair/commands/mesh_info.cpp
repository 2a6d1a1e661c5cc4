// geomhair mesh-info: what a mesh file holds and what loading it had to repair.

#include <cstdio>
#include <string>

#include <geomhair/core/json.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/mesh/boundary_loops.hpp>
#include <geomhair/mesh/bounding_box.hpp>
#include <geomhair/mesh/connected_components.hpp>
#include <geomhair/mesh/face_areas.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/read_mesh.hpp>

#include "cli.hpp"

namespace {

geomhair::json vector_json(const Eigen::Vector3d& v) { return geomhair::json::array({v.x(), v.y(), v.z()}); }

int run_mesh_info(geomhair_cli::arguments& args) {
  args.value_option("--json", "OUT", "also write the summary as JSON to OUT");
  args.value_option("--weld", "TOL", "merge vertices closer than TOL (absolute; 0: exact duplicates) before building");
  if (!args.parse(1, 1)) return 0;
  args.output_file("--json", {"json"});
  const std::string path = args.positional(0);
  geomhair::halfedge_mesh_options options;
  if (args.has("--weld")) {
    options.weld_vertices = true;
    options.weld_tolerance = args.number("--weld", 0.0, 0.0, 1e300);
  }

  geomhair::stopwatch clock;
  const geomhair::mesh_arrays file = geomhair::read_mesh(path);
  const double read_seconds = clock.lap();
  auto& bar = args.progress();
  const geomhair::progress_callback progress = bar.callback();
  const geomhair::HalfedgeMesh mesh = file.polygons.empty()
                                          ? geomhair::HalfedgeMesh(file.V, file.F, options, progress)
                                          : geomhair::HalfedgeMesh(file.V, file.polygons, options, progress);
  const double build_seconds = clock.lap();
  const auto loops = geomhair::boundary_loops(mesh);
  std::vector<int> component;
  const std::size_t components = geomhair::connected_components(mesh, component);
  const geomhair::bounding_box_3d box = geomhair::bounding_box(mesh.V());
  const double area = mesh.num_faces() ? geomhair::face_areas(mesh.V(), mesh.F()).sum() : 0.0;
  std::size_t border_edges = 0;
  for (const auto& loop : loops) border_edges += loop.size();
  const long euler = long(mesh.num_vertices()) - long(mesh.num_edges()) + long(mesh.num_faces());
  const geomhair::mesh_repair_summary& repairs = mesh.repairs();

  geomhair::json summary = geomhair::json::object();
  summary["path"] = path;
  summary["vertices"] = mesh.num_vertices();
  summary["faces"] = mesh.num_faces();
  summary["edges"] = mesh.num_edges();
  summary["boundary_loops"] = loops.size();
  summary["boundary_edges"] = border_edges;
  summary["components"] = components;
  summary["euler_characteristic"] = euler;
  summary["area"] = area;
  geomhair::json bbox = geomhair::json::object();
  bbox["min"] = vector_json(box.empty() ? Eigen::Vector3d::Zero() : box.min);
  bbox["max"] = vector_json(box.empty() ? Eigen::Vector3d::Zero() : box.max);
  bbox["diagonal"] = box.diagonal();
  summary["bounding_box"] = bbox;
  summary["file_vertices"] = std::size_t(file.V.rows());
  summary["file_faces"] = file.polygons.empty() ? std::size_t(file.F.rows()) : file.polygons.size();
  summary["has_uv"] = file.has_uv();
  summary["has_normals"] = file.has_normals();
  summary["attribute_conflicts"] = file.attribute_conflicts;
  summary["repairs"] = repairs.to_json();
  summary["seconds"] = geomhair::json::object({{"read", read_seconds}, {"build", build_seconds}});
  if (args.has("--json")) summary.save(args.get("--json"));

  std::printf("mesh:           %s\n", path.c_str());
  std::printf("vertices:       %zu (file: %zu)\n", mesh.num_vertices(), std::size_t(file.V.rows()));
  std::printf("faces:          %zu triangles (file: %zu faces)\n", mesh.num_faces(),
              file.polygons.empty() ? std::size_t(file.F.rows()) : file.polygons.size());
  std::printf("edges:          %zu, Euler characteristic %ld\n", mesh.num_edges(), euler);
  std::printf("boundary loops: %zu (%zu border edges)\n", loops.size(), border_edges);
  std::printf("components:     %zu\n", components);
  if (box.empty()) {
    std::printf("bounding box:   empty\n");
  } else {
    std::printf("bounding box:   min (%.9g, %.9g, %.9g) max (%.9g, %.9g, %.9g) diagonal %.9g\n", box.min.x(),
                box.min.y(), box.min.z(), box.max.x(), box.max.y(), box.max.z(), box.diagonal());
  }
  std::printf("area:           %.9g\n", area);
  std::printf("attributes:     %s%s%s\n", file.has_uv() ? "uv " : "", file.has_normals() ? "normals " : "",
              file.has_uv() || file.has_normals() ? "" : "none");
  if (repairs.clean()) {
    std::printf("repairs:        none\n");
  } else {
    std::printf("repairs:\n");
    const geomhair::json counts = repairs.to_json();
    for (const auto& [key, value] : counts.as_object())
      if (key != "input_vertices" && key != "input_faces" && value.as_number() != 0)
        std::printf("  %-24s %.0f\n", key.c_str(), value.as_number());
  }
  return 0;
}

geomhair_cli::registrar reg_mesh_info{
    {"mesh-info", "MESH [--json OUT] [--weld TOL]",
     "vertices, faces, boundary loops, components, bounding box and repairs of a mesh file", run_mesh_info}};

}  // namespace
