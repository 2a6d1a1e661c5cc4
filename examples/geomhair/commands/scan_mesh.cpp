// geomhair scan-mesh: a scan-like mesh (the outer surface of the hair volume) from any strands.

#include <cstdio>
#include <string>

#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/recon/hair_mask_io.hpp>
#include <geomhair/strands/densify_strands.hpp>
#include <geomhair/strands/scan_mesh.hpp>
#include <geomhair/strands/strand_io.hpp>

#include "cli.hpp"

namespace {

int run_scan_mesh(geomhair_cli::arguments& args) {
  args.value_option("-o", "SCAN.ply", "output mesh (.ply .obj .off)", "--output");
  args.value_option("--head", "MESH", "a head mesh (.ply .obj .off) the hair surface is joined with");
  args.value_option("--densify", "K", "first interpolate K strands around every input strand (for sparse guides)");
  args.value_option("--voxel", "S", "grid spacing in strand units (default: bounding box diagonal / 360)");
  args.value_option("--strand-radius", "R",
                    "kernel radius around strands (default: 2 voxels); smaller = deeper grooves");
  args.value_option("--iso", "F", "iso level as a fraction of the median density in the hair (default 0.3)");
  args.value_option("--noise", "A", "smooth noise of amplitude A along the normals");
  args.value_option("--holes", "N", "cut N holes into the surface");
  args.value_option("--seed", "N", "seed of densification, noise and holes (default 0)");
  args.value_option("--strands-out", "FILE",
                    "also write the strands the scan is made of (after --densify; any strand format by extension)");
  args.value_option("--hair-faces", "FILE.ply",
                    "also write the scan with a per-face label 'hair' (1 where the hair made the surface, 0 the head): "
                    "the truth of a hair mask");
  if (!args.parse(1, 1)) return 0;
  args.require("-o");
  // Every output path is checked before the (long) scan, not after it.
  const std::string out = args.output_file("-o", geomhair_cli::mesh_extensions());
  args.output_file("--strands-out", geomhair_cli::strand_extensions());
  args.output_file("--hair-faces", {"ply"});
  geomhair::strand_set strands = geomhair::read_strands(args.positional(0));
  const std::uint64_t seed = std::uint64_t(args.integer("--seed", 0, 0));
  if (args.has("--densify")) {
    geomhair::densify_options d;
    d.per_guide = int(args.integer("--densify", 0, 0, 100000));
    d.seed = seed;
    strands = geomhair::densify_strands(strands, d);
  }
  geomhair::scan_mesh_options o;
  o.voxel = args.number("--voxel", 0.0, 0.0);
  o.strand_radius = args.number("--strand-radius", 0.0, 0.0);
  o.iso_fraction = args.number("--iso", 0.3, 1e-6, 1e6);
  o.noise = args.number("--noise", 0.0, 0.0);
  o.holes = int(args.integer("--holes", 0, 0, 100000));
  o.seed = seed;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  auto& bar = args.progress();
  geomhair::scan_head head;
  if (args.has("--head")) {
    const geomhair::mesh_arrays mesh = geomhair::read_mesh(args.get("--head"));
    head = geomhair::mesh_scan_head(mesh.V, mesh.F);
  }
  const auto report = geomhair::make_scan_mesh(strands, args.has("--head") ? &head : nullptr, o, V, F, bar.callback());
  geomhair::write_mesh(out, V, F);
  // The ground truth of a reconstruction from this scan: the densified strands, in the input's
  // units and axes (write_strands is atomic, like write_mesh).
  if (args.has("--strands-out")) geomhair::write_strands(args.get("--strands-out"), strands);
  if (args.has("--hair-faces")) geomhair::write_hair_mask_ply(args.get("--hair-faces"), V, F, report.hair_faces);
  if (!args.quiet())
    std::printf("%s: %ld vertices, %ld faces from %zu strands (voxel %g, strand radius %g)\n", out.c_str(),
                long(V.rows()), long(F.rows()), strands.num_strands(), report.voxel, report.strand_radius);
  return 0;
}

geomhair_cli::registrar reg_scan_mesh{
    {"scan-mesh", "STRANDS -o SCAN.ply [--head MESH] [--densify K] [--strands-out FILE] [--hair-faces FILE.ply]",
     "a scan-like mesh from any strand file", run_scan_mesh}};

}  // namespace
