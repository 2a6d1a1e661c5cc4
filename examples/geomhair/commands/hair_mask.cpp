// geomhair hair-mask: hair against skin on a scan's faces (recon/hair_mask.hpp), and its
// agreement (IoU) with a known labelling such as `scan-mesh --hair-faces`.

#include <cstdio>
#include <string>

#include <geomhair/core/json.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/recon/hair_mask.hpp>
#include <geomhair/recon/hair_mask_io.hpp>

#include "cli.hpp"

namespace {

int run_hair_mask(geomhair_cli::arguments& args) {
  args.value_option("-o", "MASK.ply", "write the scan with the per-face label 'hair'", "--output");
  args.value_option("--mask", "MASK.ply", "score this labelling (e.g. a run's hair_mask.ply) instead of segmenting");
  args.value_option("--truth", "TRUTH.ply", "the true labels (scan-mesh --hair-faces): print IoU, precision, recall");
  args.value_option("--skin-roughness", "L", "log normal roughness under which a face is skin (default -5.5)");
  args.value_option("--json", "OUT", "also write the figures as JSON");
  if (!args.parse(1, 1)) return 0;
  const std::string out = args.output_file("-o", {"ply"});
  args.output_file("--json", {"json"});
  geomhair::mesh_arrays scan = geomhair::read_mesh(args.positional(0));
  if (!scan.polygons.empty() || scan.F.rows() == 0)
    throw geomhair::error("needs a triangle mesh with faces", args.positional(0));
  // The truth is read (and checked) before the segmentation.
  geomhair::labelled_mesh t;
  if (args.has("--truth")) {
    t = geomhair::read_hair_mask_ply(args.get("--truth"));
    if (t.mesh.F.rows() != scan.F.rows())
      throw geomhair::error(
          "has " + std::to_string(t.mesh.F.rows()) + " faces, the scan " + std::to_string(scan.F.rows()),
          args.get("--truth"));
  }
  geomhair::json j = geomhair::json::object();
  std::vector<std::uint8_t> mask;
  if (args.has("--mask")) {
    geomhair::labelled_mesh m = geomhair::read_hair_mask_ply(args.get("--mask"));
    if (m.mesh.F.rows() != scan.F.rows())
      throw geomhair::error(
          "has " + std::to_string(m.mesh.F.rows()) + " faces, the scan " + std::to_string(scan.F.rows()),
          args.get("--mask"));
    mask = std::move(m.hair);
  } else {
    geomhair::hair_mask_params p;
    p.threshold = args.number("--skin-roughness", p.threshold, -30, -0.01);
    geomhair::hair_mask_report r;
    mask = geomhair::segment_hair_faces(scan.V, scan.F, p, &r);
    j["segmentation"] = r.to_json();
    if (!args.quiet())
      std::printf("%zu of %zu faces hair (%.1f%% of the area)%s\n", r.hair_faces, r.faces, 100 * r.hair_area_share,
                  r.no_skin ? ": too little skin, all hair" : "");
  }
  if (!out.empty()) geomhair::write_hair_mask_ply(out, scan.V, scan.F, mask);
  if (args.has("--truth")) {
    const geomhair::hair_mask_agreement a = geomhair::hair_mask_iou(scan.V, scan.F, t.hair, mask);
    j["iou"] = a.iou;
    j["precision"] = a.precision;
    j["recall"] = a.recall;
    j["accuracy"] = a.accuracy;
    if (!args.quiet())
      std::printf("hair mask against %s (area-weighted): IoU %.4f, precision %.4f, recall %.4f, accuracy %.4f\n",
                  args.get("--truth").c_str(), a.iou, a.precision, a.recall, a.accuracy);
  }
  if (args.has("--json")) j.save(args.get("--json"));
  return 0;
}

geomhair_cli::registrar reg_hair_mask{
    {"hair-mask", "SCAN [-o MASK.ply] [--mask MASK.ply] [--truth TRUTH.ply] [--json OUT]",
     "hair against skin on a scan's faces, and its IoU with known labels", run_hair_mask}};

}  // namespace
