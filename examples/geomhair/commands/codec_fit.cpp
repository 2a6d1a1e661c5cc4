// geomhair codec-fit: fits the PCA strand codec on procedural strands of every style and length
// and writes it as safetensors (and, with --header, as the header the library embeds).

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <geomhair/core/stopwatch.hpp>
#include <geomhair/recon/codec_fit.hpp>
#include <geomhair/recon/pca_codec_io.hpp>

#include "cli.hpp"

namespace {

int run_codec_fit(geomhair_cli::arguments& args) {
  args.value_option("--output", "CODEC.safetensors", "the codec file to write", "-o");
  args.value_option("--header", "HPP", "also write the header that embeds the codec (pca_codec_v0_data.hpp)");
  args.value_option("--components", "C", "latent size (default 64)");
  args.value_option("--strands", "N", "strands per style, length and seed (default 1500)");
  args.flag_option("--no-rotate", "do not turn training strands about their root normal");
  args.value_option("--seed", "S", "seed of the rotations (default 7)");
  if (!args.parse(0, 0)) return 0;
  args.require("--output");
  const std::string out = args.output_file("--output", {"safetensors"});
  args.output_file("--header", {"hpp", "h"});
  geomhair::codec_fit_params p;
  p.components = int(args.integer("--components", 64, 1, 297));
  p.strands_per_hairstyle = int(args.integer("--strands", 1500, 10, 1000000));
  p.rotate_about_normal = !args.has("--no-rotate");
  p.seed = std::uint64_t(args.integer("--seed", 7, 0));
  geomhair::stopwatch clock;
  geomhair::pca_fit_summary summary;
  std::vector<std::string> names;
  const geomhair::pca_strand_codec codec =
      geomhair::fit_procedural_codec(p, &summary, &names, args.progress().callback());
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ",") + n;
  char ev[64], rms[64];
  std::snprintf(ev, sizeof ev, "%.6f", summary.explained_variance);
  std::snprintf(rms, sizeof rms, "%.6g", summary.rms_error);
  const std::vector<std::pair<std::string, std::string>> meta = {
      {"training_hairstyles", list},
      {"training_strands", std::to_string(summary.strands)},
      {"rotate_about_normal", p.rotate_about_normal ? "1" : "0"},
      {"explained_variance", ev},
      {"rms_error", rms},
      {"units", "metres (head proxy)"}};
  const std::string bytes = geomhair::pca_codec_bytes(codec, meta);
  geomhair::write_file_atomically(out, bytes);
  if (args.has("--header")) {
    // The output file by name only: a scratch folder is no part of how the codec was made.
    std::string command = "geomhair codec-fit -o " + std::filesystem::path(out).filename().string();
    if (args.has("--components")) command += " --components " + std::to_string(p.components);
    if (args.has("--strands")) command += " --strands " + std::to_string(p.strands_per_hairstyle);
    if (!p.rotate_about_normal) command += " --no-rotate";
    if (args.has("--seed")) command += " --seed " + std::to_string(p.seed);
    command += " --header " + args.get("--header");
    geomhair::write_file_atomically(args.get("--header"), geomhair::pca_codec_header_text(bytes, command));
  }
  std::printf("codec %s: %d components, %d points per strand, fitted on %zu strands (%zu hairstyles) in %.1f s\n",
              out.c_str(), codec.latent_size(), codec.points_per_strand(), summary.strands, names.size(),
              clock.seconds());
  std::printf("explained variance %.6f, rms point error %.3f mm (training strands)\n", summary.explained_variance,
              summary.rms_error * 1000);
  // Held out: other seeds, per style.
  geomhair::codec_fit_params v = p;
  v.seeds = {303};
  v.strands_per_hairstyle = 300;
  v.seed = p.seed + 1;
  std::vector<std::string> vnames;
  const Eigen::MatrixXd X = geomhair::procedural_local_strands(v, &vnames);
  const std::size_t per = std::size_t(v.strands_per_hairstyle), L = std::size_t(codec.points_per_strand());
  std::printf("held-out rms point error (seed 303, %zu strands each):\n", per);
  for (std::size_t h = 0; h < vnames.size(); ++h) {
    geomhair::strand_rows x = X.middleRows(Eigen::Index(h * per), Eigen::Index(per)).cast<float>(), z, y;
    codec.encode(x, z);
    codec.decode(z, y);
    const double rms_h = std::sqrt((y - x).cast<double>().squaredNorm() / double(per * L));
    const double max_h = std::sqrt((y - x).cast<double>().rowwise().squaredNorm().maxCoeff() / double(L));
    std::printf("  %-22s %.3f mm (worst strand %.3f mm)\n", vnames[h].c_str(), rms_h * 1000, max_h * 1000);
  }
  return 0;
}

geomhair_cli::registrar reg_codec_fit{
    {"codec-fit", "-o CODEC.safetensors [--header HPP] [--components C] [--strands N] [--no-rotate]",
     "fit the PCA strand codec v0 on procedural strands", run_codec_fit}};

}  // namespace
