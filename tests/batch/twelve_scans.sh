#!/bin/sh
# The measurement of the README's "Batch" section (issue 20's "must show"), by hand, not a ctest:
#   tests/batch/twelve_scans.sh build/geomhair WORKDIR
# 12 synthetic scans (6 styles x 2 seeds, 3000 strands, 4 mm voxels: the demo's --quick scale) at
# quick settings (demo --quick's reconstruct settings) by 2 shards under GNU parallel, 1 thread each
# (2 cores); then a second run where shard 0 is SIGKILLed after 20 s and rerun. Prints the wall
# times, the summary and how many times each scan was reconstructed.
set -eu
cli=$(readlink -f "$1")
work=$2
quick="--iterations 30 --milestones 18,24 --strands-per-iter 128 --latent-sizes 4,8,16 --resolution 32 --min-strands 1000"
quick="$quick --sample-pool 5000 --views 4 --view-size 192"
export OMP_WAIT_POLICY=PASSIVE
rm -rf "$work"
mkdir -p "$work/scans"
cd "$work"
i=0
for round in 1 2; do
  for style in straight wavy curly ponytail bun bangs; do
    i=$((i + 1))
    n=$(printf "%02d" $i)
    "$cli" synth --style $style --seed $i --strands 3000 -o scans/${style}_$n.hair --scan scans/${style}_$n.ply --voxel 0.004 \
      --threads 1 --quiet
  done
done
echo "12 scans in $work/scans"

start=$(date +%s.%N)
# shellcheck disable=SC2086
parallel --will-cite -j 2 "$cli" batch scans -o out --shard {}/2 --threads 1 $quick --quiet ::: 0 1
end=$(date +%s.%N)
"$cli" batch-summary out
cat out/summary.csv
awk -v s="$start" -v e="$end" 'BEGIN { printf "12 scans by 2 shards: %.1f s wall, %.0f scans per hour\n", e - s, 12 * 3600 / (e - s) }'

# Kill shard 0 after 20 s, let shard 1 finish, rerun shard 0.
# shellcheck disable=SC2086
"$cli" batch scans -o killed --shard 0/2 --threads 1 $quick --quiet &
shard0=$!
# shellcheck disable=SC2086
"$cli" batch scans -o killed --shard 1/2 --threads 1 $quick --quiet &
shard1=$!
sleep 20
kill -KILL $shard0
wait $shard1
"$cli" batch-summary killed
# shellcheck disable=SC2086
"$cli" batch scans -o killed --shard 0/2 --threads 1 $quick
for d in killed/*/; do
  printf "%s reconstructed %s time(s), resumed from iteration %s\n" "$(basename "$d")" \
    "$(grep -c '^== .* reconstruct on ' "$d/batch.log")" \
    "$(sed -n 's/.*"resumed_from_iteration": \([0-9]*\).*/\1/p' "$d/batch_status.json")"
done
