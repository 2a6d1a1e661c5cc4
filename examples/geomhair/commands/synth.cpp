// geomhair synth: a procedural hairstyle on the head proxy, with its scan-like mesh, the head
// mesh and the hair map for training.

#include <cstdio>
#include <string>

#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/strands/hair_map.hpp>
#include <geomhair/strands/hairstyle.hpp>
#include <geomhair/strands/scan_mesh.hpp>
#include <geomhair/strands/strand_io.hpp>

#include "cli.hpp"

namespace {

int run_synth(geomhair_cli::arguments& args) {
  args.value_option("--style", "NAME", "straight, wavy, curly, ponytail, bun or bangs");
  args.value_option("--seed", "N", "random seed (the same seed gives the same files)");
  args.value_option("--strands", "K", "number of strands (default 10000)");
  args.value_option("--length", "L", "short, medium (default) or long");
  args.value_option("-o", "GT.hair", "output strands (.hair .ply .data .bin .obj .npy .usda)", "--output");
  args.value_option("--scan", "SCAN.ply", "also write a scan-like mesh of the hairstyle and the head");
  args.value_option("--head", "HEAD.ply", "also write the head proxy mesh");
  args.value_option("--hair-map", "MAP.npz", "also write the hair map (roots, frames, strands per texel) for training");
  args.value_option("--voxel", "M", "scan mesh grid spacing in metres (default: about 1.1 mm)");
  if (!args.parse(0, 0)) return 0;
  geomhair::hairstyle_options o;
  o.style = geomhair::hairstyle_from_name(args.require("--style"));
  o.seed = std::uint64_t(args.integer("--seed", 0, 0));
  if (!args.has("--seed")) throw geomhair_cli::usage_error("option --seed is required");
  o.strands = int(args.integer("--strands", 10000, 1, 10000000));
  o.length = geomhair::hair_length_from_name(args.choice("--length", {"short", "medium", "long"}, "medium"));
  const std::string out = args.require("-o");
  auto& bar = args.progress();
  const geomhair::head_proxy head;
  const geomhair::ellipsoid_scalp scalp(head);
  const geomhair::strand_set strands = geomhair::generate_hairstyle(head, scalp, o, bar.callback());
  geomhair::write_strands(out, strands);
  if (!args.quiet())
    std::printf("%s: %s %s hair, %zu strands of %d points, seed %llu\n", out.c_str(), geomhair::hair_length_name(o.length),
                geomhair::hairstyle_name(o.style), strands.num_strands(), o.points_per_strand,
                static_cast<unsigned long long>(o.seed));
  if (args.has("--head")) {
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    head.mesh(V, F, 0.003);
    geomhair::write_mesh(args.get("--head"), V, F);
    if (!args.quiet()) std::printf("%s: head proxy, %ld faces\n", args.get("--head").c_str(), long(F.rows()));
  }
  if (args.has("--scan")) {
    geomhair::scan_mesh_options so;
    so.voxel = args.number("--voxel", 0.0, 1e-5, 1.0);
    so.seed = o.seed;
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    const auto report = geomhair::make_scan_mesh(strands, &head, so, V, F, bar.callback());
    geomhair::write_mesh(args.get("--scan"), V, F);
    if (!args.quiet())
      std::printf("%s: scan-like mesh, %ld vertices, %ld faces (voxel %.2f mm)\n", args.get("--scan").c_str(),
                  long(V.rows()), long(F.rows()), report.voxel * 1000);
  }
  if (args.has("--hair-map")) {
    geomhair::hair_map map = geomhair::make_hair_map(scalp, 256);
    geomhair::attach_strands(map, strands);
    geomhair::write_hair_map(args.get("--hair-map"), map);
    if (!args.quiet()) std::printf("%s: hair map 256 x 256\n", args.get("--hair-map").c_str());
  }
  return 0;
}

geomhair_cli::registrar reg{
    {"synth",
     "--style NAME --seed N [--strands K] [--length short|medium|long] -o GT.hair [--scan SCAN.ply] [--head HEAD.ply]",
     "a procedural hairstyle with its scan-like mesh", run_synth}};

}  // namespace
