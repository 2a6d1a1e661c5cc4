#!/bin/sh
# Reconstruction of real strands, with repository commands only: the CT2Hair "Bangs" sample
# (100 guide strands in millimetres, ../shared/data/hairutil) is densified into a scan-like mesh
# with its head, reconstructed on its scalp (Bangs_head.ply, UVs in s t) and evaluated against
# both the 100 guides and the densified strands the scan was made of (the fair ground truth: the
# guides alone are too sparse for precision to mean anything).
#
#   tests/recon/bangs_eval.sh GEOMHAIR OUTDIR [more reconstruct options]
#   e.g. tests/recon/bangs_eval.sh build/geomhair /tmp/bangs
#
# Reconstruct's settings are demo-sized (a few minutes on 2 cores); options given after OUTDIR
# are added (and win). Results: OUTDIR/eval_dense.json, OUTDIR/eval_guides.json.
set -eu
if [ $# -lt 2 ]; then
  echo "usage: $0 GEOMHAIR OUTDIR [reconstruct options]" >&2
  exit 2
fi
cli=$1
out=$2
shift 2
data=${GEOMHAIR_SHARED_DIR:-$(dirname "$0")/../../../shared}/data/hairutil
mkdir -p "$out"
set -x
# 1. The scan: 100 strands interpolated around each guide, a scan-like surface joined with the head
#    (millimetres, like the input); the densified strands are kept as the ground truth.
"$cli" scan-mesh "$data/Bangs_100.hair" --densify 100 --head "$data/Bangs_head.ply" -o "$out/scan.ply" \
  --strands-out "$out/dense_mm.hair" --quiet
# 2. Reconstruct in metres (--scale 0.001 scales the scan and the scalp), on the scalp's UVs.
"$cli" reconstruct "$out/scan.ply" --scalp "$data/Bangs_head.ply" --scale 0.001 -o "$out/recon" \
  --iterations 400 --strands-per-iter 256 --resolution 128 --latent-sizes 8,16,32,64 --min-strands 20000 --views 8 \
  --quiet "$@"
# 3. Evaluate in metres against the guides and against the densified strands.
"$cli" convert "$data/Bangs_100.hair" "$out/guides_m.hair" --scale 0.001 --quiet
"$cli" convert "$out/dense_mm.hair" "$out/dense_m.hair" --scale 0.001 --quiet
"$cli" eval "$out/recon/strands.hair" "$out/guides_m.hair" --json "$out/eval_guides.json" --quiet
"$cli" eval "$out/recon/strands.hair" "$out/dense_m.hair" --json "$out/eval_dense.json" --quiet
