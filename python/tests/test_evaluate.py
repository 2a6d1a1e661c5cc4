# evaluate(): the keys of `geomhair eval --json`, analytic thresholds, the CLI as a peer,
# progress and cancellation, the GIL released.
import threading
import time

import numpy as np
import pytest

import geomhair


def straight_strands(offset_mm=0.0):
    """5 straight vertical strands 5 cm apart (metres), 50 points 2 mm apart, shifted along x."""
    pts, counts = [], []
    for k in range(5):
        y = np.arange(50) * 0.002
        pts.append(np.stack([np.full(50, 0.05 * k + offset_mm / 1000), y, np.zeros(50)], axis=1))
        counts.append(50)
    return np.concatenate(pts).astype(np.float32), np.array(counts, dtype=np.int32)


def test_keys_and_analytic_thresholds():
    gt = straight_strands()
    pred = straight_strands(offset_mm=2.5)  # every point 2.5 mm from the truth, same direction
    m = geomhair.evaluate(pred, gt, mm_per_unit=1000)
    assert set(m) == {"thresholds", "bidirectional", "predicted_points", "ground_truth_points", "consistency_strands",
                      "seconds", "far_points_10mm", "stray_strands_10mm", "stray_roots_15mm", "far_mm", "root_mm"}
    assert m["far_points_10mm"] == 0 and m["stray_strands_10mm"] == 0 and m["stray_roots_15mm"] == 0
    t = m["thresholds"]
    assert [(x["mm"], x["deg"]) for x in t] == [(2, 20), (3, 30), (4, 40), (4, 90)]
    assert t[0]["precision"] == 0 and t[0]["recall"] == 0 and t[0]["f1"] == 0
    for x in t[1:]:
        assert x["precision"] == 1 and x["recall"] == 1 and x["f1"] == 1
    # the default unit is the millimetre: the 0.0025-unit shift is then 0.0025 mm, everything matches
    assert all(x["f1"] == 1 for x in geomhair.evaluate(pred, gt)["thresholds"])
    # own thresholds
    own = geomhair.evaluate(pred, gt, 1000, thresholds=[(2.4, 10), (2.6, 10)])
    assert [x["f1"] for x in own["thresholds"]] == [0, 1]


def test_matches_cli_eval_json(tmp_path, small_hair, cli):
    points, counts = small_hair
    rng = np.random.default_rng(1)
    noisy = (points + rng.normal(scale=0.002, size=points.shape)).astype(np.float32)
    geomhair.write_strands(tmp_path / "pred.hair", noisy, counts)
    geomhair.write_strands(tmp_path / "gt.hair", points, counts)
    cli("eval", tmp_path / "pred.hair", tmp_path / "gt.hair", "--json", tmp_path / "e.json", "--quiet")
    theirs = cli.json(tmp_path / "e.json")
    for pred in (str(tmp_path / "pred.hair"), (noisy, counts)):
        ours = geomhair.evaluate(pred, tmp_path / "gt.hair", mm_per_unit=1000)
        ours.pop("seconds")
        assert ours == {k: v for k, v in theirs.items() if k != "seconds"}
    assert 0 < theirs["thresholds"][1]["f1"] < 1


def test_progress_and_cancel():
    gt = straight_strands()
    events = []
    geomhair.evaluate(gt, gt, 1000, progress=lambda *e: events.append(e))
    assert events and all(isinstance(s, str) and d <= t or t == 0 for s, d, t, _ in events)
    assert any(s.startswith("metrics") for s, *_ in events)

    class Stop(Exception):
        pass

    def stop(*_):
        raise Stop()

    with pytest.raises(Stop):
        geomhair.evaluate(gt, gt, 1000, progress=stop)


def test_gil_released_during_long_work():
    # While one thread is inside a long geomhair call, another Python thread keeps running.
    ticks, span = [], []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    c = threading.Thread(target=count)
    c.start()
    time.sleep(0.01)
    start = time.perf_counter()
    geomhair.synthetic_scan("straight", 1, strands=600, voxel=0.006)
    span = (start, time.perf_counter())
    done.set()
    c.join()
    inside = [t for t in ticks if span[0] < t < span[1]]
    assert span[1] - span[0] > 0.05, "the call was too short to tell"
    assert len(inside) >= 5, "the other thread ran %d times during the %.2f s call" % (len(inside), span[1] - span[0])
