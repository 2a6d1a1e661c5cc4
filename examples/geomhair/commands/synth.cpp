// geomhair synth: a procedural hairstyle on the head proxy or on a user's scalp mesh (with UVs)
// and head mesh, with its scan-like mesh, the head mesh and the hair map for training.

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/strands/hair_map.hpp>
#include <geomhair/strands/hairstyle.hpp>
#include <geomhair/strands/head_model.hpp>
#include <geomhair/strands/scan_mesh.hpp>
#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/transform_strands.hpp>

#include "cli.hpp"

namespace {

// Y-up to Z-up as `convert --up z` does it: (x, y, z) -> (x, -z, y).
void synth_to_z_up(Eigen::MatrixXd& P) {
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    const double y = P(i, 1);
    P(i, 1) = -P(i, 2);
    P(i, 2) = y;
  }
}

// Metres per unit of a head mesh: from --mesh-unit, else guessed from its size (a head is about
// 0.25 m across: a box diagonal over 20 units is millimetres, over 2 centimetres).
double synth_metres_per_unit(const std::string& unit, const Eigen::MatrixXd& V) {
  if (unit == "m") return 1.0;
  if (unit == "cm") return 0.01;
  if (unit == "mm") return 0.001;
  const double diagonal = (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
  return diagonal > 20 ? 0.001 : diagonal > 2 ? 0.01 : 1.0;
}

int run_synth(geomhair_cli::arguments& args) {
  args.value_option("--style", "NAME", "straight, wavy, curly, ponytail, bun or bangs");
  args.value_option("--seed", "N", "random seed (the same seed gives the same files)");
  args.value_option("--strands", "K", "number of strands (default 10000)");
  args.value_option("--length", "L", "short, medium (default) or long");
  args.value_option("-o", "GT.hair", "output strands (.hair .ply .data .bin .obj .npy .usda)", "--output");
  args.value_option("--scan", "SCAN.ply", "also write a scan-like mesh of the hairstyle and the head");
  args.value_option(
      "--head", "HEAD.ply",
      "without --scalp: also write the head proxy mesh; with --scalp: the head mesh to collide with (read)");
  args.value_option("--scalp", "SCALP.ply",
                    "grow on this scalp mesh with per-vertex UVs (collide with it too, unless --head is given)");
  args.value_option(
      "--up", "y|z",
      "up axis (gravity is -up; y faces +z, z faces -y): of the --scalp/--head meshes (also x), else of the outputs");
  args.value_option("--front", "AXIS", "with --scalp: where the face looks (+x -x +y -y +z -z; default from --up)");
  args.value_option("--mesh-unit", "m|cm|mm", "units of the --scalp/--head meshes (default: guessed from their size)");
  args.value_option("--hair-map", "MAP.npz", "also write the hair map (roots, frames, strands per texel) for training");
  args.value_option("--voxel", "M", "scan mesh grid spacing in metres (default: about 1.1 mm)");
  if (!args.parse(0, 0)) return 0;
  geomhair::hairstyle_options o;
  o.style =
      geomhair_cli::option_value("--style", [&] { return geomhair::hairstyle_from_name(args.require("--style")); });
  o.seed = std::uint64_t(args.integer("--seed", 0, 0));
  if (!args.has("--seed")) throw geomhair_cli::usage_error("option --seed is required");
  o.strands = int(args.integer("--strands", 10000, 1, 10000000));
  o.length = geomhair::hair_length_from_name(args.choice("--length", {"short", "medium", "long"}, "medium"));
  args.require("-o");
  const bool on_mesh = args.has("--scalp");
  // Every argument and output path is checked before anything is computed or written.
  const std::string out = args.output_file("-o", geomhair_cli::strand_extensions());
  if (!on_mesh) args.output_file("--head", geomhair_cli::mesh_extensions());
  args.output_file("--scan", geomhair_cli::mesh_extensions());
  args.output_file("--hair-map", {"npz"});
  const double voxel_m = args.number("--voxel", 0.0, 1e-5, 1.0);
  if (args.has("--voxel") && !args.has("--scan")) throw geomhair_cli::usage_error("--voxel needs --scan");
  const char up = on_mesh ? args.choice("--up", {"x", "y", "z"}, "y")[0] : args.choice("--up", {"y", "z"}, "y")[0];
  const std::string unit = args.choice("--mesh-unit", {"m", "cm", "mm"}, "");
  if (!on_mesh && (!unit.empty() || args.has("--front")))
    throw geomhair_cli::usage_error("--mesh-unit and --front need --scalp");
  const geomhair::head_frame axes = geomhair_cli::option_value(
      "--front", [&] { return geomhair::head_frame_axes(std::string(1, up), args.get("--front")); });
  auto& bar = args.progress();
  const geomhair::head_proxy head;
  const geomhair::ellipsoid_scalp scalp(head);
  geomhair::strand_set strands;
  // The user's meshes (in their units) when growing on a scalp mesh.
  geomhair::mesh_arrays scalp_mesh, head_mesh;
  double mpu = 1.0;
  if (on_mesh) {
    scalp_mesh = geomhair::read_mesh(args.get("--scalp"));
    if (!scalp_mesh.has_uv())
      throw geomhair::error("the scalp mesh has no per-vertex UVs (PLY s t / u v, OBJ vt)", args.get("--scalp"));
    head_mesh = args.has("--head") ? geomhair::read_mesh(args.get("--head")) : scalp_mesh;
    mpu = synth_metres_per_unit(unit, head_mesh.V);
    // Grown in metres (the style's lengths), written in the meshes' units.
    const Eigen::MatrixXd scalp_m = scalp_mesh.V * mpu, head_m = head_mesh.V * mpu;
    // Problems found in the meshes (empty, flat, no area) name the scalp mesh.
    strands = geomhair_cli::about_file(args.get("--scalp"), [&] {
      const geomhair::head_frame frame = geomhair::mesh_head_frame(scalp_m, axes);
      const geomhair::mesh_head_model head_model(head_m, head_mesh.F, frame);
      const geomhair::mesh_scalp_model scalp_model(scalp_m, scalp_mesh.F, scalp_mesh.UV, frame.center);
      return geomhair::generate_hairstyle(head_model, scalp_model, o, bar.callback());
    });
    if (mpu != 1.0) geomhair::scale_strands(strands, 1.0 / mpu);
  } else {
    strands = geomhair::generate_hairstyle(head, scalp, o, bar.callback());
    if (up == 'z') geomhair::convert_up_axis(strands, 'y', 'z');
  }
  geomhair::write_strands(out, strands);
  if (!args.quiet())
    std::printf("%s: %s %s hair, %zu strands of %d points, seed %llu\n", out.c_str(),
                geomhair::hair_length_name(o.length), geomhair::hairstyle_name(o.style), strands.num_strands(),
                o.points_per_strand, static_cast<unsigned long long>(o.seed));
  if (args.has("--head") && !on_mesh) {
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    head.mesh(V, F, 0.003);
    if (up == 'z') synth_to_z_up(V);
    geomhair::write_mesh(args.get("--head"), V, F);
    if (!args.quiet()) std::printf("%s: head proxy, %ld faces\n", args.get("--head").c_str(), long(F.rows()));
  }
  if (args.has("--scan")) {
    geomhair::scan_mesh_options so;
    so.voxel = voxel_m / mpu;
    so.seed = o.seed;
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    geomhair::scan_mesh_report report;
    if (on_mesh) {
      const geomhair::scan_head sh = geomhair::mesh_scan_head(head_mesh.V, head_mesh.F);
      report = geomhair::make_scan_mesh(strands, &sh, so, V, F, bar.callback());
    } else if (up == 'z') {
      // Scanned Y-up (the proxy's analytic field), then turned like the strands.
      geomhair::strand_set y_up = strands;
      geomhair::convert_up_axis(y_up, 'z', 'y');
      report = geomhair::make_scan_mesh(y_up, &head, so, V, F, bar.callback());
      synth_to_z_up(V);
    } else {
      report = geomhair::make_scan_mesh(strands, &head, so, V, F, bar.callback());
    }
    geomhair::write_mesh(args.get("--scan"), V, F);
    if (!args.quiet())
      std::printf("%s: scan-like mesh, %ld vertices, %ld faces (voxel %.2f mm)\n", args.get("--scan").c_str(),
                  long(V.rows()), long(F.rows()), report.voxel * mpu * 1000);
  }
  if (args.has("--hair-map")) {
    geomhair::hair_map map = on_mesh ? geomhair::make_hair_map(scalp_mesh.V, scalp_mesh.F, scalp_mesh.UV, 256)
                                     : geomhair::make_hair_map(scalp, 256);
    if (up == 'z' && !on_mesh) {
      synth_to_z_up(map.roots);
      synth_to_z_up(map.tangents);
      synth_to_z_up(map.bitangents);
      synth_to_z_up(map.normals);
    }
    geomhair::attach_strands(map, strands);
    geomhair::write_hair_map(args.get("--hair-map"), map);
    if (!args.quiet()) std::printf("%s: hair map 256 x 256\n", args.get("--hair-map").c_str());
  }
  return 0;
}

geomhair_cli::registrar reg_synth{
    {"synth",
     "--style NAME --seed N [--strands K] [--length short|medium|long] -o GT.hair [--scan SCAN.ply] [--head HEAD.ply]"
     " [--scalp SCALP.ply] [--up y|z]",
     "a procedural hairstyle with its scan-like mesh", run_synth}};

}  // namespace
