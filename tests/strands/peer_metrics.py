"""Peer of bench_metrics: hair-gs `loss/metrics.py` semantics (scipy cKDTree radius queries and
the per-point loop of pct_matched_points), re-implemented here in plain numpy + scipy.

usage: peer_metrics.py PRED.npy GT.npy [WORKERS]   (N x L x 3 float32 strands, metres)

At its best, as hair-gs runs it: the eight passes (four thresholds, precision and recall) run in
parallel in a process pool of WORKERS processes (default 1), each cKDTree query with workers=1 so the
pool alone decides the parallelism.
prints one JSON line: {"seconds": t, "precision": [...], "recall": [...], "strand_consistency": [...]}
"""
import json
import multiprocessing
import sys
import time

import numpy as np
from scipy.spatial import cKDTree


def oriented(strands):
    n, length, _ = strands.shape
    directions = strands[:, 1:] - strands[:, :-1]
    points = strands[:, :-1].reshape(-1, 3).astype(np.float64)
    directions = directions.reshape(-1, 3).astype(np.float64)
    norms = np.linalg.norm(directions, axis=1)
    keep = norms > 0
    ids = np.repeat(np.arange(n), length - 1)
    return points[keep], directions[keep] / norms[keep, None], ids[keep]


def matched(p1, d1, s1, p2, d2, s2, dist, angle, consistency):
    cos_th = np.cos(np.deg2rad(angle))
    tree = cKDTree(p2)
    balls = tree.query_ball_point(p1, r=dist, workers=1)
    count = 0
    stats = {}
    for i in range(p1.shape[0]):
        sid = s1[i]
        entry = stats.setdefault(sid, [[], 0])
        entry[1] += 1
        near = balls[i]
        if len(near) == 0:
            continue
        near = np.asarray(near)
        dots = d2[near] @ d1[i]
        mask = dots >= cos_th
        if np.any(mask):
            count += 1
            if consistency:
                entry[0].extend(np.unique(s2[near[mask]]))
    consistency_value = 0.0
    if consistency:
        total = 0.0
        for ids, npoints in stats.values():
            if ids:
                _, counts = np.unique(np.asarray(ids), return_counts=True)
                total += counts.max() / npoints
        consistency_value = total / len(stats)
    return count / p1.shape[0], consistency_value


_DATA = {}


def _pass(job):
    which, dist, angle = job
    pred, gt = _DATA["pred"], _DATA["gt"]
    if which == "precision":
        return matched(*pred, *gt, dist, angle, False)
    return matched(*gt, *pred, dist, angle, True)


def main():
    pred = np.load(sys.argv[1])
    gt = np.load(sys.argv[2])
    workers = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    start = time.time()
    _DATA["pred"] = oriented(pred)
    _DATA["gt"] = oriented(gt)
    thresholds = [(2e-3, 20), (3e-3, 30), (4e-3, 40), (4e-3, 90)]
    jobs = [(which, d, a) for d, a in thresholds for which in ("precision", "recall")]
    if workers > 1:
        # fork: the workers inherit the oriented points without pickling them
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            results = pool.map(_pass, jobs)
    else:
        results = [_pass(j) for j in jobs]
    out = {"precision": [], "recall": [], "strand_consistency": [], "workers": workers}
    for k in range(len(thresholds)):
        out["precision"].append(results[2 * k][0])
        recall, consistency = results[2 * k + 1]
        out["recall"].append(recall)
        out["strand_consistency"].append(consistency)
    out["seconds"] = time.time() - start
    print(json.dumps(out))


if __name__ == "__main__":
    main()
