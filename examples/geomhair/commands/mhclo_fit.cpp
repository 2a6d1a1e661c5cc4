// geomhair mhclo-fit: a MakeHuman hair or clothes asset placed on a body with its .mhclo file
// (mesh/mhclo.hpp). The asset's OBJ is written again with only its `v` lines replaced, so its
// faces, UVs and groups stay as they are.

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

#include <geomhair/core/file_io.hpp>
#include <geomhair/mesh/mhclo.hpp>
#include <geomhair/mesh/obj.hpp>

#include "cli.hpp"

namespace {

int run_mhclo_fit(geomhair_cli::arguments& args) {
  args.value_option("--output", "OUT.obj", "the fitted asset", "-o");
  args.value_option("--asset", "ASSET.obj", "the asset's mesh (default: the file the .mhclo names, next to it)");
  if (!args.parse(2, 2)) return 0;
  args.require("--output");
  const std::string out = args.output_file("--output", {"obj"});
  const std::string mhclo_path = args.positional(0), body_path = args.positional(1);
  const geomhair::mhclo_fit fit = geomhair::read_mhclo(mhclo_path);
  std::string asset_path = args.get("--asset", "");
  if (asset_path.empty()) {
    if (fit.obj_file.empty()) throw geomhair::error("names no obj_file: give the asset with --asset", mhclo_path);
    asset_path = (std::filesystem::path(mhclo_path).parent_path() / fit.obj_file).string();
  }
  const geomhair::mesh_arrays body = geomhair::read_obj(body_path);
  const Eigen::MatrixXd V = geomhair_cli::about_file(mhclo_path, [&] { return geomhair::fit_mhclo(fit, body.V); });
  const std::string text = geomhair::read_file(asset_path);
  std::istringstream in(text);
  std::string line, result;
  result.reserve(text.size());
  Eigen::Index v = 0;
  char buf[128];
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) == 0) {
      if (v >= V.rows())
        throw geomhair::error("has more vertices than the .mhclo (" + std::to_string(V.rows()) + ")", asset_path);
      std::snprintf(buf, sizeof buf, "v %.6f %.6f %.6f", V(v, 0), V(v, 1), V(v, 2));
      result += buf;
      ++v;
    } else {
      result += line;
    }
    result += '\n';
  }
  if (v != V.rows())
    throw geomhair::error("has " + std::to_string(v) + " vertices, the .mhclo " + std::to_string(V.rows()), asset_path);
  geomhair::write_file_atomically(out, result);
  std::printf("%lld vertices of %s fitted on %s: %s\n", (long long)v, asset_path.c_str(), body_path.c_str(),
              out.c_str());
  return 0;
}

geomhair_cli::registrar reg_mhclo_fit{{"mhclo-fit", "ASSET.mhclo BODY.obj -o OUT.obj [--asset ASSET.obj]",
                                       "place a MakeHuman hair or clothes asset on a body with its .mhclo",
                                       run_mhclo_fit}};

}  // namespace
