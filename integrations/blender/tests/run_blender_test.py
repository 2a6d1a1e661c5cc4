#!/usr/bin/env python3
"""The Blender add-on's test (CTest `blender/addon`): makes the demo's strands with the geomhair
driver, then runs blender_test.py inside `blender -b` (background mode).

    run_blender_test.py --cli build/geomhair --module-dir build/python --out OUT
                        [--blender blender] [--size 128] [--samples 8] [--strands 300]

Prints GEOMHAIR_SKIPPED when Blender is not installed (Debian: apt-get install blender).
The README's picture: --size 320 --samples 32 --strands 20000 --radius 0.00025 --render docs/images/blender_render.png
"""

import argparse
import os
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def run(cmd, **kw):
    print("+", " ".join(cmd), flush=True)
    return subprocess.run(cmd, check=True, **kw)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--cli", required=True)
    p.add_argument("--module-dir", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--blender", default="blender")
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--samples", type=int, default=8)
    p.add_argument("--strands", type=int, default=300, help="at least this many reconstructed strands")
    p.add_argument("--radius", type=float, default=0.0006, help="strand radius in the picture (metres)")
    p.add_argument("--render", default="", help="the picture's path (default OUT/render.png)")
    a = p.parse_args()
    blender = shutil.which(a.blender)
    if not blender:
        print("GEOMHAIR_SKIPPED: no Blender (%s) on this machine" % a.blender)
        return 0
    t0 = time.time()
    demo = os.path.join(a.out, "demo")
    if os.path.exists(a.out):
        shutil.rmtree(a.out)
    # The demo's strands, small: the quick configuration, given the scalp mesh (so that the
    # strands' roots lie on it), a few hundred strands.
    run([a.cli, "demo", "--quick", "--quiet", "--with-scalp", "--no-previews", "--threads", "2", "--min-strands",
         str(a.strands), "-o", demo], stdout=subprocess.DEVNULL)
    run([a.cli, "convert", "--quiet", os.path.join(demo, "strands.hair"), os.path.join(demo, "strands.data")])
    t1 = time.time()
    render = a.render or os.path.join(a.out, "render.png")
    cmd = [blender, "-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "--python",
           os.path.join(HERE, "blender_test.py"), "--", "--addon-dir", os.path.dirname(HERE), "--module-dir",
           os.path.abspath(a.module_dir), "--demo", demo, "--out", a.out, "--render", os.path.abspath(render), "--size",
           str(a.size), "--samples", str(a.samples), "--radius", str(a.radius)]
    print("+", " ".join(cmd), flush=True)
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(r.stdout)
    if r.returncode != 0 or "blender test: all checks passed" not in r.stdout:
        print("blender test FAILED (exit code %d)" % r.returncode)
        return 1
    print("demo %.1f s, blender %.1f s" % (t1 - t0, time.time() - t1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
