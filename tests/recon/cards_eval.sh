#!/bin/sh
# Hair cards (issue 21), with repository commands only: every MakeHuman hair mesh of
# ../shared/data/real/makehuman reconstructed alone (no body, no scalp: `reconstruct NAME.obj
# --scale 0.1`, decimetres to metres) and fitted on the base body with its .mhclo (`mhclo-fit`),
# in the mode reconstruct detects (cards) and, as the baseline, in the scan mode; each result
# measured with `card-eval` against the cards it was made from (median angle to the UV flow of
# the nearest card face, coverage of the card area within 3 mm, strand points within 5 mm).
#
#   tests/recon/cards_eval.sh GEOMHAIR OUTDIR [more reconstruct options]
#   e.g. tests/recon/cards_eval.sh build/geomhair /tmp/cards
#
# Reconstruct's settings are quick ones (README, "Real hair on real heads"); options given after
# OUTDIR are added (and win). MESHES and MODES (environment) choose a subset. Results:
# OUTDIR/<mesh>_<placement>_<mode>/card_eval.json and a table on stdout.
set -eu
if [ $# -lt 2 ]; then
  echo "usage: $0 GEOMHAIR OUTDIR [reconstruct options]" >&2
  exit 2
fi
cli=$1
out=$2
shift 2
data=${GEOMHAIR_SHARED_DIR:-$(dirname "$0")/../../../shared}/data/real/makehuman
meshes=${MESHES:-"afro01 bob01 long01 ponytail01 short02 short04"}
modes=${MODES:-"auto scan"}
placements=${PLACEMENTS:-"alone fitted"}
quick="--iterations 200 --milestones 120,160 --strands-per-iter 256 --resolution 96 --latent-sizes 8,16,32 \
--min-strands 15000 --views 6 --view-size 384 --sample-pool 40000"
mkdir -p "$out"
printf '%-10s %-7s %-6s %-8s %8s %9s %9s\n' mesh placed mode chosen angle coverage on_cards
for m in $meshes; do
  for placement in $placements; do
    if [ "$placement" = fitted ]; then
      cards=$out/$m.fitted.obj
      "$cli" mhclo-fit "$data/$m.mhclo" "$data/base_hm08.obj" -o "$cards" >/dev/null
    else
      cards=$data/$m.obj
    fi
    for mode in $modes; do
      run=$out/${m}_${placement}_$mode
      mode_option=
      [ "$mode" = auto ] || mode_option="--mode $mode"
      # shellcheck disable=SC2086
      "$cli" reconstruct "$cards" -o "$run" --scale 0.1 $quick $mode_option "$@" --quiet >"$run.log" 2>&1 ||
        { echo "reconstruct failed: $run.log" >&2; exit 1; }
      "$cli" card-eval "$cards" "$run/strands.hair" --scale 0.1 --json "$run/card_eval.json" --quiet --threads 1 >>"$run.log"
      python3 - "$run" "$m" "$placement" "$mode" <<'PY'
import json, sys
run, m, placement, mode = sys.argv[1:]
e = json.load(open(run + "/card_eval.json"))
r = json.load(open(run + "/report.json"))
print("%-10s %-7s %-6s %-8s %7.1f° %9.3f %8.1f%%" % (m, placement, mode, r["mode"]["mode"], e["median_angle_degrees"],
      e["coverage"], 100 * e["points_on_cards"]))
PY
    done
  done
done
