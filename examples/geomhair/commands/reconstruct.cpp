// geomhair reconstruct: a colourless hair scan in, strands out (see recon/reconstruct_run.hpp
// for the files it writes).

#include <cstdio>
#include <string>
#include <vector>

#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/recon/guides_2d.hpp>
#include <geomhair/recon/reconstruct_run.hpp>

#include "cli.hpp"
#include "recon_options.hpp"

namespace {

int run_reconstruct(geomhair_cli::arguments& args) {
  args.value_option("--output", "OUTDIR", "output folder", "-o");
  args.value_option("--scalp", "MESH", "scalp or head mesh with per-vertex UVs (default: a head proxy fitted under the hair)");
  recon_cli::declare_options(args);
  if (!args.parse(1, 1)) return 0;
  const std::string scan_path = args.positional(0);
  geomhair::reconstruct_run_options o = recon_cli::run_options(args);
  o.output_dir = args.require("--output");
  const geomhair::mesh_arrays scan = geomhair::read_mesh(scan_path);
  geomhair::mesh_arrays scalp;
  if (args.has("--scalp")) scalp = geomhair::read_mesh(args.get("--scalp"));
  o.settings["scan"] = scan_path;
  o.settings["scalp_mesh"] = args.has("--scalp") ? args.get("--scalp") : std::string();
  const geomhair::reconstruct_run_result r =
      geomhair::run_reconstruction(scan, args.has("--scalp") ? &scalp : nullptr, o, args.progress().callback());
  if (r.stopped) {
    std::printf("stopped after iteration %lld as asked; continue with --resume\n", o.stop_after);
    return 0;
  }
  recon_cli::print_summary(r, o);
  return 0;
}

geomhair_cli::registrar reg{
    {"reconstruct",
     "SCAN -o OUTDIR [--scalp MESH] [--iterations N] [--strands-per-iter K] [--seed S] [--threads T] [--alpha A] [--no-3d] "
     "[--no-2d] [--resume]",
     "reconstruct strands from a colourless hair scan", run_reconstruct}};

}  // namespace
