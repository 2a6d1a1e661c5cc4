# synth, synthetic_scan, scan_mesh and reconstruct, against the CLI (same bytes).
import numpy as np
import pytest

import geomhair

TINY = dict(iterations=6, milestones=(4,), strands_per_iter=32, latent_sizes=(4, 8), resolution=16, min_strands=200,
            sample_pool=2000, views=2, view_size=64, no_previews=True, threads=2)


def tiny_tokens():
    out = []
    for k, v in TINY.items():
        name = "--" + k.replace("_", "-")
        out += [name] if v is True else [name, ",".join(map(str, v)) if isinstance(v, tuple) else str(v)]
    return out


def test_synth_matches_cli_bytes(tmp_path, cli):
    p, c = geomhair.synth("curly", 5, strands=30)
    assert len(c) == 30 and p.shape == (c.sum(), 3)
    geomhair.write_strands(tmp_path / "ours.hair", p, c)
    cli("synth", "--style", "curly", "--seed", 5, "--strands", 30, "-o", tmp_path / "cli.hair", "--quiet")
    assert (tmp_path / "ours.hair").read_bytes() == (tmp_path / "cli.hair").read_bytes()
    pz, _ = geomhair.synth("curly", 5, strands=30, up="z")
    assert np.allclose(pz[:, 2], p[:, 1]) and np.allclose(pz[:, 1], -p[:, 2])
    with pytest.raises(geomhair.Error):
        geomhair.synth("spiky", 1)


@pytest.fixture(scope="module")
def scan():
    return geomhair.synthetic_scan("wavy", 7, strands=400, voxel=0.006)


def test_synthetic_scan(scan):
    assert set(scan) == {"ground_truth", "scan", "head", "scalp"}
    pts, counts = scan["ground_truth"]
    assert len(counts) == 400 and pts.dtype == np.float32
    assert scan["scan"]["F"].shape[1] == 3 and len(scan["scan"]["F"]) > 1000
    assert scan["scalp"]["UV"] is not None and scan["scalp"]["UV"].shape == (len(scan["scalp"]["V"]), 2)


def test_scan_mesh_matches_cli(tmp_path, scan, cli):
    pts, counts = scan["ground_truth"]
    geomhair.write_strands(tmp_path / "gt.hair", pts, counts)
    ours = geomhair.scan_mesh(tmp_path / "gt.hair", voxel=0.006, densify=1, seed=3)
    cli("scan-mesh", tmp_path / "gt.hair", "-o", tmp_path / "scan.ply", "--voxel", 0.006, "--densify", 1, "--seed", 3,
        "--strands-out", tmp_path / "dense.hair", "--quiet")
    theirs = geomhair.read_mesh(tmp_path / "scan.ply")
    assert np.array_equal(ours["F"], theirs["F"])
    assert np.allclose(ours["V"], theirs["V"], atol=1e-6)
    dp, dc = geomhair.read_strands(tmp_path / "dense.hair")
    assert np.array_equal(ours["strands"][0], dp) and np.array_equal(ours["strands"][1], dc)
    assert len(dc) == 2 * len(counts)


def test_reconstruct_matches_cli(tmp_path, scan, cli):
    geomhair.write_mesh(tmp_path / "scan.ply", scan["scan"]["V"], scan["scan"]["F"])
    events = []
    r = geomhair.reconstruct(tmp_path / "scan.ply", tmp_path / "py", progress=lambda *e: events.append(e), **TINY)
    assert not r["stopped"] and r["points"].dtype == np.float32 and r["counts"].sum() == len(r["points"])
    # --min-strands counts the strands decoded; stray pruning may then drop a few
    assert len(r["counts"]) >= 150
    report = r["report"]
    for key in ("settings", "stages", "loss_curves", "counts", "warnings", "outputs"):
        assert key in report
    assert report["settings"]["iterations"] == 6 and report["counts"]["output_strands"] == len(r["counts"])
    assert any(stage == "optimise" for stage, *_ in events)
    p, c = geomhair.read_strands(tmp_path / "py" / "strands.hair")
    assert np.array_equal(p, r["points"]) and np.array_equal(c, r["counts"])
    cli("reconstruct", tmp_path / "scan.ply", "-o", tmp_path / "cli", "--quiet", *tiny_tokens())
    assert (tmp_path / "py" / "strands.hair").read_bytes() == (tmp_path / "cli" / "strands.hair").read_bytes()
    # arrays in, with the scalp mesh: the same run as from files
    r2 = geomhair.reconstruct((scan["scan"]["V"], scan["scan"]["F"]), tmp_path / "arr", scalp=scan["scalp"], **TINY)
    assert r2["report"]["scalp"]["source"] == "scalp mesh"


def test_reconstruct_options_are_the_clis(tmp_path, scan):
    help_text = geomhair.reconstruct_options()
    for option in ("--iterations", "--strands-per-iter", "--latent-sizes", "--no-2d", "--resume", "--threads"):
        assert option in help_text
    with pytest.raises(ValueError, match="unknown option --iteration"):
        geomhair.reconstruct(scan["scan"], tmp_path / "x", iteration=5)
    with pytest.raises(ValueError, match="--alpha must be in"):
        geomhair.reconstruct(scan["scan"], tmp_path / "x", alpha=2)
    with pytest.raises(geomhair.Error) as e:
        geomhair.reconstruct(tmp_path / "none.ply", tmp_path / "x", **TINY)
    assert e.value.where == str(tmp_path / "none.ply")


def test_reconstruct_cancel_and_resume(tmp_path, scan):
    class Stop(Exception):
        pass

    stopped_at = []

    def stop_in_optimise(stage, done, total, detail):
        if stage == "optimise" and done >= 3:
            stopped_at.append(done)
            raise Stop()

    opts = dict(TINY, checkpoint_every=1)
    with pytest.raises(Stop):
        geomhair.reconstruct(scan["scan"], tmp_path / "r", progress=stop_in_optimise, **opts)
    resumed = geomhair.reconstruct(scan["scan"], tmp_path / "r", resume=True, **opts)
    # the checkpoint of the iteration being reported is written after the report
    assert resumed["report"]["resumed_from_iteration"] == stopped_at[0] - 1
    full = geomhair.reconstruct(scan["scan"], tmp_path / "f", **opts)
    assert np.array_equal(resumed["points"], full["points"])


def test_example_script_quick(tmp_path):
    # examples/python/reconstruct_demo.py at its tiny settings: reconstructs, evaluates, plots.
    import os
    import subprocess
    import sys

    script = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python", "reconstruct_demo.py")
    r = subprocess.run([sys.executable, script, "-o", str(tmp_path / "ex"), "--quick"], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True)
    assert r.returncode == 0, r.stdout
    assert (tmp_path / "ex" / "plot.png").stat().st_size > 10000
    m = __import__("json").load(open(tmp_path / "ex" / "eval.json"))
    assert m["thresholds"][3]["precision"] > 0.3  # as the driver's demo --quick test asks
