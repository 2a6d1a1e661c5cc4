#!/usr/bin/env python3
"""Reconstructs the demo's scan with the geomhair Python module and plots the result.

    PYTHONPATH=build/python python3 examples/python/reconstruct_demo.py -o demo-py [--quick]
    PYTHONPATH=build/python python3 examples/python/reconstruct_demo.py -o demo-py --scan demo-out/input/scan.ply \
        --truth demo-out/input/ground_truth.hair

Without --scan it makes the demo's input itself (geomhair.synthetic_scan: the wavy hairstyle, seed
7, on the head proxy, and its grooved scan), reconstructs strands from the scan alone at the
demo's settings (those of `geomhair demo`; --quick: seconds), evaluates them against the truth
and writes OUT/strands.hair (and the rest of a reconstruct run), OUT/eval.json and OUT/plot.png:
side views of the scan, the truth and the reconstruction, and precision/recall/F1 at the four
thresholds.
"""

import argparse
import json
import os
import sys
import time

import numpy as np

import geomhair


def side_view(ax, points, counts, title, colour, max_strands=1500):
    """Strands seen from the side (x to the right is the scan's -z, y up), every k-th strand."""
    offsets = np.concatenate([[0], np.cumsum(counts)])
    step = max(1, len(counts) // max_strands)
    for s in range(0, len(counts), step):
        p = points[offsets[s]:offsets[s + 1]]
        ax.plot(-p[:, 2], p[:, 1], color=colour, linewidth=0.3, alpha=0.6)
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    ax.axis("off")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-o", "--output", required=True, help="output folder")
    ap.add_argument("--scan", help="a scan mesh (default: make the demo's)")
    ap.add_argument("--truth", help="its ground-truth strands, for the evaluation")
    ap.add_argument("--quick", action="store_true", help="a tiny configuration (seconds)")
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(a.output, exist_ok=True)
    geomhair.set_threads(a.threads)
    last = [None]

    def progress(stage, done, total, detail):  # one line per stage, and the end of each
        if stage != last[0] or (total and done == total):
            print("  %-32s %d/%d %s" % (stage, done, total, detail), flush=True)
            last[0] = stage

    t0 = time.time()
    if a.scan:
        scan = geomhair.read_mesh(a.scan)
        truth = geomhair.read_strands(a.truth) if a.truth else None
    else:
        s = geomhair.synthetic_scan("wavy", 7, strands=3000 if a.quick else 10000, voxel=0.004 if a.quick else 0.003,
                                    progress=progress)
        scan, truth = s["scan"], s["ground_truth"]
        geomhair.write_mesh(os.path.join(a.output, "scan.ply"), scan["V"], scan["F"])
    print("scan: %d vertices, %d faces (%.1f s)" % (len(scan["V"]), len(scan["F"]), time.time() - t0))

    # The demo's settings (geomhair demo; --quick its tiny ones): any CLI option works here.
    if a.quick:
        options = dict(iterations=30, strands_per_iter=128, latent_sizes=(4, 8, 16), resolution=32, min_strands=1000,
                       sample_pool=5000, views=4, view_size=192)
    else:
        options = dict(iterations=400, strands_per_iter=256, latent_sizes=(8, 16, 32, 64), resolution=128,
                       min_strands=20000, sample_pool=30000, views=8, view_size=384)
    n = options["iterations"]
    r = geomhair.reconstruct(scan, a.output, milestones=(n * 6 // 10, n * 8 // 10), progress=progress, **options)
    points, counts = r["points"], r["counts"]
    print("reconstruction: %d strands, %d points (%.1f s)" % (len(counts), len(points), r["report"]["seconds_total"]))

    metrics = None
    if truth is not None:
        metrics = geomhair.evaluate((points, counts), truth, mm_per_unit=1000)  # the strands are in metres
        with open(os.path.join(a.output, "eval.json"), "w") as f:
            json.dump(metrics, f, indent=2)
        for t in metrics["thresholds"]:
            print("  %g mm, %g deg: precision %.3f recall %.3f F1 %.3f" % (t["mm"], t["deg"], t["precision"],
                                                                         t["recall"], t["f1"]))

    panels = 3 + (truth is not None)
    fig, axes = plt.subplots(1, panels, figsize=(3.2 * panels, 3.4), dpi=120)
    V = scan["V"]
    keep = np.random.default_rng(0).choice(len(V), size=min(len(V), 20000), replace=False)
    axes[0].scatter(-V[keep, 2], V[keep, 1], s=0.05, color="0.3")
    axes[0].set_title("scan (%d faces)" % len(scan["F"]), fontsize=9)
    axes[0].set_aspect("equal")
    axes[0].axis("off")
    i = 1
    if truth is not None:
        side_view(axes[i], truth[0], truth[1], "ground truth (%d strands)" % len(truth[1]), "tab:brown")
        i += 1
    side_view(axes[i], points, counts, "reconstruction (%d strands)" % len(counts), "tab:blue")
    i += 1
    ax = axes[i]
    if metrics is not None:
        labels = ["%g mm\n%g°" % (t["mm"], t["deg"]) for t in metrics["thresholds"]]
        x = np.arange(len(labels))
        for k, (key, colour) in enumerate((("precision", "tab:orange"), ("recall", "tab:green"), ("f1", "tab:blue"))):
            ax.bar(x + (k - 1) * 0.27, [t[key] for t in metrics["thresholds"]], 0.27, label=key, color=colour)
        ax.set_xticks(x, labels, fontsize=7)
        ax.set_ylim(0, 1)
        ax.legend(fontsize=7)
        ax.set_title("against the truth", fontsize=9)
    else:
        curves = r["report"]["loss_curves"]
        ax.plot(curves["iteration"], curves["total"])
        ax.set_title("loss", fontsize=9)
    fig.tight_layout()
    plot = os.path.join(a.output, "plot.png")
    fig.savefig(plot)
    print("plot: %s; strands: %s; %.1f s in all" % (plot, os.path.join(a.output, "strands.hair"), time.time() - t0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
