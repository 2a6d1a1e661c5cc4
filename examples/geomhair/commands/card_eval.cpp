// geomhair card-eval: how well strands follow hair cards: the median angle between strand
// segments and the UV flow of the nearest card face, the share of card area within 3 mm of a
// strand point and the share of strand points within 5 mm of a card (recon/hair_cards.hpp).

#include <cstdio>
#include <string>

#include <geomhair/mesh/obj.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/recon/hair_cards.hpp>
#include <geomhair/strands/strand_io.hpp>

#include "cli.hpp"

namespace {

int run_card_eval(geomhair_cli::arguments& args) {
  args.value_option("--scale", "S",
                    "multiply the cards' coordinates by S (as reconstruct --scale; the strands are read as they are)");
  args.value_option("--coverage-mm", "X", "card area within X mm of a strand point is covered (default 3)");
  args.value_option("--on-card-mm", "X", "strand points within X mm of a card are on it (default 5)");
  args.value_option("--json", "OUT", "also write the figures as JSON");
  if (!args.parse(2, 2)) return 0;
  args.output_file("--json", {"json"});
  const std::string cards_path = args.positional(0);
  const double scale = args.number("--scale", 1.0, 1e-12, 1e12);
  geomhair::card_agreement_params p;
  p.coverage_radius = args.number("--coverage-mm", 3.0, 1e-6, 1e6) / 1000;
  p.on_card_radius = args.number("--on-card-mm", 5.0, 1e-6, 1e6) / 1000;
  geomhair::mesh_arrays cards;
  if (geomhair::detail::lower_extension(cards_path) == "obj") {
    geomhair::obj_read_options ro;
    ro.split_attribute_seams = true;  // every corner its own UV
    cards = geomhair::read_obj(cards_path, ro);
  } else {
    cards = geomhair::read_mesh(cards_path);
  }
  if (!cards.has_uv())
    throw geomhair::error("the mesh has no texture coordinates: no UV flow to compare with", cards_path);
  cards.V *= scale;
  const geomhair::strand_set strands = geomhair::read_strands(args.positional(1));
  if (strands.empty()) throw geomhair::error("no strands", args.positional(1));
  const geomhair::hair_mesh_classification kind = geomhair::classify_hair_mesh(cards);
  // The root end of a card is the one nearer the strands' roots' centroid (inside the scalp's cap).
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  std::size_t offset = 0;
  for (int c : strands.counts) centre += strands.points.row(Eigen::Index(offset)).transpose(), offset += std::size_t(c);
  centre /= double(strands.num_strands());
  const geomhair::card_flow flow =
      geomhair::make_card_flow(cards.V, cards.F, cards.UV, centre, Eigen::Vector3d::UnitY());
  const geomhair::card_agreement a = geomhair::measure_card_agreement(strands, flow, p);
  std::printf("%s: %s\n", cards_path.c_str(), kind.reason.c_str());
  std::printf("%zu cards, %zu with the root at high v\n", flow.cards, flow.root_at_high_v_count);
  std::printf("median angle to the UV flow %.1f deg (directed %.1f, mean %.1f) over %zu segments\n",
              a.median_angle_degrees, a.median_directed_angle_degrees, a.mean_angle_degrees, a.segments);
  std::printf("coverage (card area within %g mm of a strand point) %.3f\n", p.coverage_radius * 1000, a.coverage);
  std::printf("strand points within %g mm of a card %.3f (of %zu)\n", p.on_card_radius * 1000, a.points_on_cards,
              a.points);
  if (args.has("--json")) {
    geomhair::json j = a.to_json();
    j["classification"] = kind.to_json();
    j["card_flow"] = flow.to_json();
    j["cards"] = cards_path;
    j["strands"] = args.positional(1);
    j["scale"] = scale;
    j.save(args.get("--json"));
  }
  return 0;
}

geomhair_cli::registrar reg_card_eval{
    {"card-eval", "CARDS STRANDS [--scale S] [--coverage-mm X] [--on-card-mm X] [--json OUT]",
     "strands against hair cards: angle to the UV flow, coverage, points on the cards", run_card_eval}};

}  // namespace
