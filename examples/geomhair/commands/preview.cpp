// geomhair preview: pictures of strands from the front, side and back, over the head mesh.

#include <cstdio>
#include <sstream>
#include <string>

#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/strand_preview.hpp>

#include "cli.hpp"

namespace {

int run_preview(geomhair_cli::arguments& args) {
  args.value_option("-o", "IMG.png", "output picture (PNG)", "--output");
  args.value_option("--head", "MESH", "head mesh (.ply .obj .off) shaded beneath the strands");
  args.value_option("--views", "LIST", "comma-separated views of front, side, back, top (default front,side,back)");
  args.value_option("--size", "PX", "pixels of each (square) view (default 512)");
  args.value_option("--up", "x|y|z", "up axis of the data (default: the file's, else y)");
  args.value_option("--front", "AXIS",
                    "where the face looks: +x -x +y -y +z -z (default +z for y or x up, -y for z up)");
  if (!args.parse(1, 1)) return 0;
  args.require("-o");
  // Pictures are PNG: another extension (p.jpg) would put PNG bytes under a misleading name.
  const std::string out = args.output_file("-o", {"png"});
  const geomhair::strand_set set = geomhair::read_strands(args.positional(0));
  geomhair::strand_preview_options o;
  o.size = int(args.integer("--size", 512, 16, 8192));
  const std::string up = args.choice("--up", {"x", "y", "z"}, "");
  if (!up.empty()) o.up_axis = up[0];
  o.front = args.get("--front");
  // A bad axis fails here, before any rendering.
  (void)geomhair_cli::option_value("--front", [&] {
    return geomhair::head_frame_axes(up.empty() ? std::string(1, set.up_axis == 'z' ? 'z' : 'y') : up, o.front);
  });
  if (args.has("--views")) {
    o.views.clear();
    std::stringstream list(args.get("--views"));
    std::string view;
    while (std::getline(list, view, ','))
      if (!view.empty()) o.views.push_back(view);
    for (const auto& v : o.views)
      if (v != "front" && v != "side" && v != "back" && v != "top")
        throw geomhair_cli::usage_error("unknown view '" + v + "' (front, side, back, top)");
    if (o.views.empty()) throw geomhair_cli::usage_error("--views needs at least one view");
  }
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  if (args.has("--head")) {
    const geomhair::mesh_arrays head = geomhair::read_mesh(args.get("--head"));
    V = head.V;
    F = head.F;
  }
  geomhair_cli::about_file(args.positional(0), [&] { geomhair::write_strand_preview(out, set, V, F, o); });
  if (!args.quiet())
    std::printf("wrote %s (%zu views of %zu strands)\n", out.c_str(), o.views.size(), set.num_strands());
  return 0;
}

geomhair_cli::registrar reg_preview{
    {"preview", "STRANDS -o IMG.png [--head MESH] [--views front,side,back] [--up x|y|z] [--front AXIS]",
     "pictures of strands from the front, side and back", run_preview}};

}  // namespace
