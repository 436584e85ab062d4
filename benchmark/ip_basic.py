#!/usr/bin/python3
"""IP-Basic fill_in_fast in Python with OpenCV, the peer of `dnd baseline --method ip_basic`.

The formulation of Ku, Harakeh and Waslander (2018) as their Python code writes it, with the
suite's two settings (benchmark/baselines/completion.h): the inversion constant is raised to
max(sparse) + 1 when needed, and the 31x31 large-hole fill repeats until the map is dense (at
most 20 times). Reads an (N, H, W) float32 stack of sparse depth in metres (0 = empty), fills
each map, writes the dense stack and a JSON with the seconds of the fills alone:

  /usr/bin/python3 benchmark/ip_basic.py --sparse S.npy --out D.npy --json T.json
"""
import argparse
import json
import sys
import time

import cv2
import numpy as np

DIAMOND_KERNEL_5 = np.array([[0, 0, 1, 0, 0],
                             [0, 1, 1, 1, 0],
                             [1, 1, 1, 1, 1],
                             [0, 1, 1, 1, 0],
                             [0, 0, 1, 0, 0]], dtype=np.uint8)
FULL_KERNEL_5 = np.ones((5, 5), np.uint8)
FULL_KERNEL_7 = np.ones((7, 7), np.uint8)
FULL_KERNEL_31 = np.ones((31, 31), np.uint8)


def fill_in_fast(depth_map, max_depth=100.0, max_large_fills=20):
    """Returns the dense map of one sparse float32 map (metres, 0 = empty)."""
    depth_map = depth_map.copy()
    max_depth = np.float32(max(max_depth, float(depth_map.max()) + 1.0))
    valid_pixels = depth_map > 0.1
    depth_map[valid_pixels] = max_depth - depth_map[valid_pixels]
    depth_map = cv2.dilate(depth_map, DIAMOND_KERNEL_5)
    depth_map = cv2.morphologyEx(depth_map, cv2.MORPH_CLOSE, FULL_KERNEL_5)
    empty_pixels = depth_map < 0.1
    dilated = cv2.dilate(depth_map, FULL_KERNEL_7)
    depth_map[empty_pixels] = dilated[empty_pixels]
    for _ in range(max_large_fills):
        empty_pixels = depth_map < 0.1
        if not empty_pixels.any():
            break
        dilated = cv2.dilate(depth_map, FULL_KERNEL_31)
        depth_map[empty_pixels] = dilated[empty_pixels]
    blurred = cv2.medianBlur(depth_map, 5)
    valid_pixels = depth_map > 0.1
    depth_map[valid_pixels] = blurred[valid_pixels]
    blurred = cv2.bilateralFilter(depth_map, 5, 1.5, 2.0)
    depth_map[valid_pixels] = blurred[valid_pixels]
    out = np.zeros_like(depth_map)
    out[valid_pixels] = max_depth - depth_map[valid_pixels]
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sparse", required=True, help="(N, H, W) float32 .npy, metres")
    parser.add_argument("--out", required=True, help="dense (N, H, W) float32 .npy to write")
    parser.add_argument("--json", required=True, help="timing JSON to write")
    parser.add_argument("--threads", type=int, default=1, help="cv2.setNumThreads")
    args = parser.parse_args()
    sparse = np.load(args.sparse)
    if sparse.ndim != 3 or sparse.dtype != np.float32:
        sys.exit("error: %s: expected an (N, H, W) float32 stack, got %s %s"
                 % (args.sparse, sparse.dtype, sparse.shape))
    cv2.setNumThreads(args.threads)
    start = time.perf_counter()
    dense = np.stack([fill_in_fast(s) for s in sparse])
    seconds = time.perf_counter() - start
    np.save(args.out, dense)
    with open(args.json, "w") as f:
        json.dump({"images": int(sparse.shape[0]), "seconds": seconds,
                   "images_per_s": sparse.shape[0] / seconds, "opencv": cv2.__version__,
                   "numpy": np.__version__}, f)


if __name__ == "__main__":
    main()
