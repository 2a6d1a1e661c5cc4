# Shared by the pytest suite of the geomhair module (run by CTest `python/pytest`, PYTHONPATH set
# to <build>/python). Tests that compare with the CLI use $GEOMHAIR_CLI and skip without it.
import json
import os
import subprocess

import pytest


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("GEOMHAIR_CLI", "")
    if not path or not os.path.exists(path):
        pytest.skip("no geomhair CLI ($GEOMHAIR_CLI)")

    def run(*args, check=True):
        r = subprocess.run([path, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if check and r.returncode != 0:
            raise AssertionError("geomhair %s: exit %d: %s" % (" ".join(map(str, args)), r.returncode, r.stderr))
        return r

    run.json = lambda path: json.load(open(path))
    return run


@pytest.fixture(scope="session")
def small_hair():
    """40 wavy strands of 100 points from the procedural generator (deterministic)."""
    import geomhair

    return geomhair.synth("wavy", 3, strands=40)
