#!/bin/sh
# bench_scaling: how a reconstruction's time and peak memory grow with the scan's size and the
# number of output strands (issue 16). Each run is one `geomhair demo` at reconstruct's defaults
# on the straight style (a 20k-strand synthetic truth), the scan's face count set by the scan
# grid (--voxel) and the output strands by --min-strands; the time is report.json's (the
# reconstruction, per stage), the peak memory is the demo process's maximum resident set
# (/usr/bin/time; synthesis and evaluation included).
#
#   tests/recon/bench_scaling.sh [--quick] [--cli PATH] [--threads T] [--iterations N]
#                                [--voxels "V1 V2 .."] [--strands "S1 S2 .."] [--keep DIR]
#
# Defaults: voxels 0.0035 0.0016 0.0007 (0.12M, 0.76M, 9.2M faces on the straight scan), strands 20000 60000 200000
# (the first voxel with each strand count, then each voxel at 60000; below 50k strands the hair
# map is made smaller than the default 256², which gives ~57k), reconstruct's 1500 iterations.
# --quick: one tiny run (ctest: the script works and prints its table).
set -eu
cli=""
threads=1
iterations=""
voxels="0.0035 0.0016 0.0007"
strands="20000 60000 200000"
quick=0
keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --cli) cli="$2"; shift ;;
    --threads) threads="$2"; shift ;;
    --iterations) iterations="$2"; shift ;;
    --voxels) voxels="$2"; shift ;;
    --strands) strands="$2"; shift ;;
    --keep) keep="$2"; shift ;;
    *) echo "bench_scaling: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
[ -n "$cli" ] || cli="$(dirname "$0")/../../build/examples/geomhair/geomhair"
[ -x "$cli" ] || { echo "bench_scaling: no geomhair driver at $cli (--cli PATH)" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "bench_scaling: /usr/bin/time is needed for the peak memory" >&2; exit 2; }
work="${keep:-$(mktemp -d)}"
mkdir -p "$work"
[ -n "$keep" ] || trap 'rm -rf "$work"' EXIT

runs=""
if [ "$quick" = 1 ]; then
  runs="0.004:1000"
else
  first=${voxels%% *}
  for s in $strands; do runs="$runs $first:$s"; done
  for v in $voxels; do [ "$v" = "$first" ] || runs="$runs $v:60000"; done
fi

printf '| scan faces | strands decoded → kept | seconds | CPU s | initialise | optimise | decode+prune+write | peak MB |\n|---|---|---|---|---|---|---|---|\n'
for r in $runs; do
  v=${r%%:*}
  s=${r##*:}
  dir="$work/v${v}_s$s"
  if [ "$quick" = 1 ]; then
    opts="--quick --hair-strands 2000 --iterations 20 --milestones 10 --min-strands $s"
  else
    opts="--reconstruct-defaults --hair-strands 20000 --voxel $v --min-strands $s"
    # The default 256² hair map gives ~57k strands; fewer need a smaller map (decode only adds).
    [ "$s" -ge 50000 ] || opts="$opts --resolution $(python3 -c "print(round(256 * ($s / 57000) ** 0.5))")"
    [ -z "$iterations" ] || opts="$opts --iterations $iterations --milestones $((iterations * 6 / 10)),$((iterations * 8 / 10))"
  fi
  OMP_WAIT_POLICY=PASSIVE /usr/bin/time -f '%e %U %S %M' -o "$work/time.txt" \
    "$cli" demo -o "$dir" --style straight --hair-seed 11 --quiet --no-previews --threads "$threads" $opts >"$work/log.txt" 2>&1 ||
    { echo "bench_scaling: the run failed: $cli demo -o $dir --style straight $opts" >&2; cat "$work/log.txt" >&2; exit 1; }
  python3 - "$dir/report.json" "$work/time.txt" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
wall, user, sys_, rss = open(sys.argv[2]).read().split()[-4:]
st, c = r["stages"], r["counts"]
post = sum(st.get(k, 0) for k in ("decode", "prune", "write"))
decoded = r.get("stray_pruning", {}).get("strands_in", c["output_strands"])
print("| %d | %d → %d | %.1f | %.1f | %.1f | %.1f | %.1f | %.0f |" % (
    c["scan_faces"], decoded, c["output_strands"], r["seconds_total"], float(user) + float(sys_),
    st.get("initialise", 0), st.get("optimise", 0), post, int(rss) / 1024))
EOF
done
echo "each run: $cli demo -o DIR --style straight --hair-seed 11 --quiet --no-previews --threads $threads $opts (voxel, strands per row)"
echo "(seconds: report.json's reconstruction; CPU s and peak MB: the whole demo process, synthesis and evaluation included)"
