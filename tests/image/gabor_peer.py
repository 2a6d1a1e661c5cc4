"""Peer for bench_gabor: NeuralHaircut's Gabor orientation code (preprocess_custom_data/
calc_orientation_maps.py, the same calls) on a grey float image.

  gabor_peer.py IN OUT     IN: b"GHFL", uint32 height, uint32 width, float32 pixels (row by row)
                           OUT: the argmax filter index per pixel (uint8), same header with b"GHU8"
Prints "seconds S" (DoG + 180 convolutions + argmax, best of 2 runs).
"""
import math
import struct
import sys
import time

import numpy as np
from scipy import ndimage as ndi
from skimage.filters import difference_of_gaussians, gabor_kernel


def generate_gabor_filters(sigma_x, sigma_y, freq, num_filters):
    thetas = np.linspace(0, math.pi * (num_filters - 1) / num_filters, num_filters)
    return [np.real(gabor_kernel(freq, theta=math.pi - t, sigma_x=sigma_x, sigma_y=sigma_y)) for t in thetas]


def calc_orients(gray_img, kernels):
    filtered_image = difference_of_gaussians(gray_img, 0.4, 10)
    return np.abs(np.stack([ndi.convolve(filtered_image, k, mode='wrap') for k in kernels]))


def main():
    data = open(sys.argv[1], 'rb').read()
    assert data[:4] == b'GHFL'
    h, w = struct.unpack_from('<II', data, 4)
    img = np.frombuffer(data, np.float32, h * w, 12).reshape(h, w).astype(np.float64)
    kernels = generate_gabor_filters(1.8, 2.4, 0.23, 180)
    best = float('inf')
    for _ in range(2):
        start = time.perf_counter()
        index = calc_orients(img, kernels).argmax(0)
        best = min(best, time.perf_counter() - start)
    with open(sys.argv[2], 'wb') as f:
        f.write(b'GHU8' + struct.pack('<II', h, w) + index.astype(np.uint8).tobytes())
    print(f'seconds {best:.6f}')


if __name__ == '__main__':
    main()
