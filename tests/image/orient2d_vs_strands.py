"""Accuracy of `geomhair orient2d` on a synthetic scan against the strands it was made from.

  orient2d_vs_strands.py GEOMHAIR WORKDIR [--style wavy] [--seed 3] [--strands 2000] [--views 6] [--size 512]
                         [--detectors ridge,gabor] [--teed FILE] [--threads T]
                         [--strands-file FILE [--head MESH] [--scan-args "..."]]

Runs `geomhair synth` (strands and their scan-like mesh), `geomhair orient2d` with each detector
(default: the ridge detector and the Gabor baseline; `teed` uses the built-in weights or
--teed FILE), and reports for each the lifted points' distance to the
nearest ground-truth strand point and the angle between the lifted direction and that strand's
tangent (as axes: 0 to 90 degrees). With --strands-file, the strands are a file (e.g. the real strands
of ../shared/data/real/) and `geomhair scan-mesh` makes their scan (with --head, joined with it). Points that land on the bald head proxy count too, so this
is a lower bound on what a clean hair-only scan gives.
"""
import argparse
import os
import subprocess

import numpy as np
from scipy.spatial import cKDTree


def read_usc_data(path):
    d = open(path, 'rb').read()
    count, at = int(np.frombuffer(d, '<i4', 1, 0)[0]), 4
    points, tangents = [], []
    for _ in range(count):
        k = int(np.frombuffer(d, '<i4', 1, at)[0])
        at += 4
        x = np.frombuffer(d, '<f4', 3 * k, at).reshape(k, 3).astype(float)
        at += 12 * k
        if k < 2:
            continue
        t = np.gradient(x, axis=0)
        points.append(x)
        tangents.append(t / (np.linalg.norm(t, axis=1, keepdims=True) + 1e-12))
    return np.concatenate(points), np.concatenate(tangents)


def read_oriented_ply(path):
    b = open(path, 'rb').read()
    end = b.index(b'end_header\n') + len(b'end_header\n')
    header = b[:end].decode().split('\n')
    assert 'format binary_little_endian 1.0' in header, 'expects the binary PLY orient2d writes'
    count = int(next(l for l in header if l.startswith('element vertex')).split()[2])
    props = [l.split()[2] for l in header if l.startswith('property')]
    assert props[:6] == ['x', 'y', 'z', 'nx', 'ny', 'nz'], props
    types = {'float': '<f4', 'int': '<i4', 'double': '<f8', 'uchar': 'u1'}
    dtype = np.dtype([(l.split()[2], types[l.split()[1]]) for l in header if l.startswith('property')])
    rec = np.frombuffer(b, dtype, count, end)
    p = np.stack([rec['x'], rec['y'], rec['z']], 1).astype(float)
    n = np.stack([rec['nx'], rec['ny'], rec['nz']], 1).astype(float)
    return p, n


def main():
    a = argparse.ArgumentParser()
    a.add_argument('geomhair')
    a.add_argument('workdir')
    a.add_argument('--style', default='wavy')
    a.add_argument('--seed', default='3')
    a.add_argument('--strands', default='2000')
    a.add_argument('--views', default='6')
    a.add_argument('--size', default='512')
    a.add_argument('--detectors', default='ridge,gabor')
    a.add_argument('--teed', default=None)
    a.add_argument('--threads', default=None)
    a.add_argument('--strands-file', default=None)
    a.add_argument('--head', default=None)
    a.add_argument('--scan-args', default='')
    args = a.parse_args()
    os.makedirs(args.workdir, exist_ok=True)
    w = lambda name: os.path.join(args.workdir, name)
    threads = ['--threads', args.threads] if args.threads else []
    run = lambda *c: subprocess.run([args.geomhair, *c, '--quiet', *threads], check=True)
    if args.strands_file:
        head = ['--head', args.head] if args.head else []
        run('scan-mesh', args.strands_file, '-o', w('scan.ply'), '--strands-out', w('gt.data'), *head,
            *args.scan_args.split())
    else:
        run('synth', '--style', args.style, '--seed', args.seed, '--strands', args.strands, '-o', w('gt.hair'),
            '--scan', w('scan.ply'))
        run('convert', w('gt.hair'), w('gt.data'))
    P, T = read_usc_data(w('gt.data'))
    tree = cKDTree(P)
    for detector in args.detectors.split(','):
        extra = ['--teed', args.teed] if detector == 'teed' and args.teed else []
        run('orient2d', w('scan.ply'), '-o', w(f'orient_{detector}.ply'), '--views', args.views, '--size', args.size,
            '--detector', detector, *extra)
        q, d = read_oriented_ply(w(f'orient_{detector}.ply'))
        dist, idx = tree.query(q)
        err = np.degrees(np.arccos(np.clip(np.abs((d * T[idx]).sum(1)), 0, 1)))
        print(f'{detector}: {len(q)} points; nearest strand point median {1000 * np.median(dist):.2f} mm; '
              f'angle to its tangent: median {np.median(err):.2f} deg, p90 {np.percentile(err, 90):.2f} deg, {100 * np.mean(err < 10):.1f}% within 10 deg, '
              f'{100 * np.mean(err < 20):.1f}% within 20 deg')


if __name__ == '__main__':
    main()
