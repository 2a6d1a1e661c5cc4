// geomhair eval: precision, recall, F1 and strand consistency of predicted strands against
// ground truth at the thresholds of the literature.

#include <cstdio>
#include <string>

#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/strand_metrics.hpp>

#include "cli.hpp"

namespace {

int run_eval(geomhair_cli::arguments& args) {
  args.value_option("--mm-per-unit", "X", "millimetres per unit of the strand files (default 1000: metres)");
  args.flag_option("--bidirectional", "compare directions up to sign (root-to-tip order unknown)");
  args.value_option("--json", "OUT", "also write the metrics as JSON");
  if (!args.parse(2, 2)) return 0;
  args.output_file("--json", {"json"});
  const geomhair::strand_set pred = geomhair::read_strands(args.positional(0));
  const geomhair::strand_set gt = geomhair::read_strands(args.positional(1));
  // Against no ground truth every score is zero: refused rather than reported as a result.
  if (gt.num_points() == 0)
    throw geomhair::error("the ground truth holds no strands: nothing to evaluate against", args.positional(1));
  if (pred.num_points() == 0)
    std::fprintf(stderr, "geomhair eval: warning: %s holds no strands: precision and recall are 0\n",
                 args.positional(0).c_str());
  geomhair::strand_metrics_options o;
  o.mm_per_unit = args.number("--mm-per-unit", 1000.0, 1e-300, 1e300);
  o.bidirectional = args.has("--bidirectional");
  auto& bar = args.progress();
  const geomhair::strand_metrics m = geomhair::evaluate_strands(pred, gt, o, bar.callback());
  std::printf("%-12s %10s %10s %10s %12s\n", "threshold", "precision", "recall", "F1", "consistency");
  for (const auto& t : m.thresholds) {
    char name[64];
    std::snprintf(name, sizeof name, "%gmm %gdeg", t.threshold.mm, t.threshold.degrees);
    std::printf("%-12s %10.4f %10.4f %10.4f %12.4f\n", name, t.precision, t.recall, t.f1, t.strand_consistency);
  }
  std::printf(
      "far points (> %g mm from every true point) %.4f, stray strands (a point that far) %.4f, "
      "stray roots (> %g mm from every true root) %.4f\n",
      m.far_mm, m.far_points, m.stray_strands, m.root_mm, m.stray_roots);
  std::printf("%zu predicted and %zu ground-truth points%s, %.2f s\n", m.predicted_points, m.ground_truth_points,
              o.bidirectional ? ", bidirectional" : "", m.seconds);
  if (args.has("--json")) m.to_json().save(args.get("--json"));
  return 0;
}

geomhair_cli::registrar reg_eval{{"eval", "PRED GT [--mm-per-unit X] [--bidirectional] [--json OUT]",
                                  "precision, recall and F1 of strands against ground truth", run_eval}};

}  // namespace
