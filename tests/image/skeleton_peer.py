"""Peer for the skeleton tests and benchmark: scikit-image's skeletonize on the same pixels.

  skeleton_peer.py cases OUT            write test cases (inputs and scikit-image's skeletons)
  skeleton_peer.py run IN OUT [REPEAT]  skeletonize a raw image, print the best wall and CPU time
                                        of REPEAT runs

Files: b"GHSK", uint32 count, then per image: uint32 name length, name, uint32 height,
uint32 width, height*width bytes of input (0/1) and, for `cases`, as many of scikit-image's output.
"""
import struct
import sys
import time

import numpy as np
from scipy import ndimage as ndi
from skimage.morphology import skeletonize


def write_images(path, images):
    with open(path, 'wb') as f:
        f.write(b'GHSK' + struct.pack('<I', len(images)))
        for name, arrays in images:
            h, w = arrays[0].shape
            f.write(struct.pack('<I', len(name)) + name.encode() + struct.pack('<II', h, w))
            for a in arrays:
                f.write(np.ascontiguousarray(a, dtype=np.uint8).tobytes())


def read_images(path):
    data = open(path, 'rb').read()
    assert data[:4] == b'GHSK'
    (count,), at = struct.unpack_from('<I', data, 4), 8
    images = []
    for _ in range(count):
        (n,) = struct.unpack_from('<I', data, at)
        at += 4
        name = data[at:at + n].decode()
        at += n
        h, w = struct.unpack_from('<II', data, at)
        at += 8
        images.append((name, np.frombuffer(data, np.uint8, h * w, at).reshape(h, w).copy()))
        at += h * w
    return images


def blobs(rng, h, w, sigma, level):
    field = ndi.gaussian_filter(rng.standard_normal((h, w)), sigma)
    return field > level * field.std()


def cases():
    rng = np.random.default_rng(20240519)
    out = []
    for k in range(6):  # random blobs, various sizes and densities
        out.append((f'blobs{k}', blobs(rng, 40 + 9 * k, 56 + 5 * k, 1.5 + k * 0.7, -0.3 + 0.2 * k)))
    # shapes with holes: rings, a frame, a perforated block
    yy, xx = np.mgrid[0:64, 0:72]
    r = np.hypot(yy - 31.3, xx - 35.8)
    out.append(('ring', (r > 9) & (r < 20)))
    out.append(('thin_ring', (r > 14) & (r < 16.5)))
    frame = np.zeros((50, 60), bool)
    frame[5:45, 5:55] = True
    frame[12:38, 14:46] = False
    out.append(('frame', frame))
    block = np.ones((48, 48), bool)
    block[rng.random((48, 48)) < 0.08] = False
    out.append(('perforated', block))
    holes = blobs(rng, 70, 70, 3, -0.8) & ~blobs(rng, 70, 70, 2, 1.2)
    out.append(('blobs_with_holes', holes))
    # one-pixel lines: axis-aligned, diagonal, random polylines
    lines = np.zeros((60, 60), bool)
    lines[10, 3:57] = True
    lines[3:57, 40] = True
    for i in range(45):
        lines[5 + i, 5 + i] = True
        lines[55 - i, 8 + i] = True
    out.append(('lines', lines))
    poly = np.zeros((64, 80), bool)
    for _ in range(8):
        p0, p1 = rng.integers(0, [64, 80], 2), rng.integers(0, [64, 80], 2)
        n = int(max(abs(p1 - p0))) + 1
        for t in np.linspace(0, 1, n):
            y, x = np.round(p0 + t * (p1 - p0)).astype(int)
            poly[y, x] = True
    out.append(('polylines', poly))
    # two-pixel diagonals and the staircase
    diag2 = np.zeros((40, 40), bool)
    for i in range(35):
        diag2[2 + i, 2 + i] = diag2[2 + i, 3 + i] = True
        diag2[37 - i, 10 + i // 2] = diag2[37 - i, 11 + i // 2] = True
    out.append(('diagonal2', diag2))
    diag2v = np.zeros((40, 40), bool)
    for i in range(35):
        diag2v[2 + i, 2 + i] = diag2v[3 + i, 2 + i] = True
    out.append(('diagonal2_vertical', diag2v))
    stair = np.zeros((40, 50), bool)
    for i in range(15):
        stair[2 + 2 * i:4 + 2 * i, 2 + 3 * i:6 + 3 * i] = True
    out.append(('staircase', stair))
    stair1 = np.zeros((30, 30), bool)
    for i in range(13):
        stair1[2 + 2 * i, 2 + 2 * i:5 + 2 * i] = True
        stair1[3 + 2 * i, 4 + 2 * i] = True
    out.append(('staircase1', stair1))
    wide_stair = np.zeros((36, 36), bool)
    for i in range(30):
        wide_stair[3 + i, 2 + i:6 + i] = True
    out.append(('staircase_band', wide_stair))
    # noise
    for k, p in enumerate((0.3, 0.5, 0.7, 0.9)):
        out.append((f'noise{k}', rng.random((50 + 7 * k, 45 + 3 * k)) < p))
    # touching the border, degenerate sizes
    out.append(('full', np.ones((20, 31), bool)))
    out.append(('empty', np.zeros((9, 7), bool)))
    out.append(('single', np.ones((1, 1), bool)))
    out.append(('row', rng.random((1, 40)) < 0.7))
    out.append(('column', rng.random((33, 1)) < 0.7))
    out.append(('two_by_two', np.ones((2, 2), bool)))
    edge = blobs(rng, 48, 64, 2.5, 0.0)
    edge[0, :] = True
    edge[:, -1] = True
    out.append(('border', edge))
    # an edge-map-like image: thick curvy bands
    bands = np.zeros((96, 96), bool)
    yy, xx = np.mgrid[0:96, 0:96]
    for k in range(5):
        phase = rng.random() * 6.28
        bands |= np.abs(yy - (15 + 17 * k + 4 * np.sin(xx / 9 + phase))) < 1.0 + k * 0.6
    out.append(('bands', bands))
    # many small random images of every kind above, odd sizes included
    for k in range(80):
        h, w = (int(v) for v in rng.integers(1, 64, 2))
        kind = k % 4
        if kind == 0:
            img = rng.random((h, w)) < rng.uniform(0.1, 0.9)
        elif kind == 1:
            img = blobs(rng, h, w, rng.uniform(0.5, 5), rng.uniform(-1, 1))
        elif kind == 2:
            img = blobs(rng, h, w, rng.uniform(1, 4), -0.5) & ~blobs(rng, h, w, rng.uniform(0.5, 2), 1.0)
        else:
            img = np.zeros((h, w), bool)
            yy, xx = np.mgrid[0:h, 0:w]
            for _ in range(int(rng.integers(1, 6))):
                p0, d = rng.uniform(0, [h, w]), rng.standard_normal(2)
                d /= np.hypot(*d) + 1e-12
                img |= np.abs((yy - p0[0]) * d[1] - (xx - p0[1]) * d[0]) < rng.uniform(0.4, 2.5)
        out.append((f'random{k}', img))
    return [(name, [img.astype(np.uint8), skeletonize(img).astype(np.uint8)]) for name, img in out]


def main():
    if sys.argv[1] == 'cases':
        write_images(sys.argv[2], cases())
    elif sys.argv[1] == 'run':
        repeat = int(sys.argv[4]) if len(sys.argv) > 4 else 1
        results = []
        best = best_cpu = float('inf')
        for name, img in read_images(sys.argv[2]):
            for _ in range(repeat):
                start, start_cpu = time.perf_counter(), time.process_time()
                skel = skeletonize(img > 0)
                best_cpu = min(best_cpu, time.process_time() - start_cpu)
                best = min(best, time.perf_counter() - start)
            results.append((name, [skel.astype(np.uint8)]))
        write_images(sys.argv[3], results)
        print(f'seconds {best:.6f} cpu {best_cpu:.6f}')
    else:
        raise SystemExit(__doc__)


if __name__ == '__main__':
    main()
