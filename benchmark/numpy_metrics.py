#!/usr/bin/python3
"""NumPy implementation of the dnd depth metrics, for a side-by-side speed comparison with
the C++ kernel (`dnd bench eval`) and as an independent cross-check of its values.

Run with Debian's python3 and python3-numpy:
  /usr/bin/python3 benchmark/numpy_metrics.py --gt gt.npy --pred pred.npy --mask mask.npy \
      --min 0.1 --max 100 --clip --repeat 3 --out numpy.json

Inputs are (N, H, W) stacks: float32 ground truth and prediction (metres), uint16 mask
(0 = background, > 0 = person). Per image and region (FB, F = mask > 0, B = mask == 0), over
pixels with min < gt < max, predictions optionally clipped to [min, max]:
  abs_rel, sq_rel (/gt), rmse_m, rmse_log, delta1..3 (max(d/g, g/d) < 1.25^k), mae_m,
  imae_per_km, irmse_per_km, silog (100 * sqrt(mean(e^2) - mean(e)^2)), log10.
Arithmetic in float64. Writes {"seconds", "mpixel_per_s", "images", "pixels", "metrics":
{region: [[metric values in the order of METRICS] per image]}} as JSON.
"""
import argparse
import json
import sys
import time

import numpy as np

METRICS = ["abs_rel", "sq_rel", "rmse_m", "rmse_log", "delta1", "delta2", "delta3", "mae_m",
           "imae_per_km", "irmse_per_km", "silog", "log10"]


def region_metrics(d, g):
    """All metrics of one region; d and g are float64 1-D arrays of valid pixels."""
    if d.size == 0:
        return [None] * len(METRICS)
    diff = d - g
    e = np.log(d) - np.log(g)
    ratio = np.maximum(d / g, g / d)
    inv = 1.0 / d - 1.0 / g
    mean_e = e.mean()
    mean_e2 = (e * e).mean()
    return [
        float(np.mean(np.abs(diff) / g)),
        float(np.mean(diff * diff / g)),
        float(np.sqrt(np.mean(diff * diff))),
        float(np.sqrt(mean_e2)),
        float(np.mean(ratio < 1.25)),
        float(np.mean(ratio < 1.25 ** 2)),
        float(np.mean(ratio < 1.25 ** 3)),
        float(np.mean(np.abs(diff))),
        float(1000.0 * np.mean(np.abs(inv))),
        float(1000.0 * np.sqrt(np.mean(inv * inv))),
        float(100.0 * np.sqrt(max(0.0, mean_e2 - mean_e * mean_e))),
        float(np.mean(np.abs(e)) / np.log(10.0)),
    ]


def evaluate(gt, pred, mask, lo, hi, clip):
    out = {"FB": [], "F": [], "B": []}
    for i in range(gt.shape[0]):
        g = gt[i].astype(np.float64)
        d = pred[i].astype(np.float64)
        valid = (g > lo) & (g < hi)
        if clip:
            d = np.clip(d, lo, hi)
        person = mask[i] > 0
        for name, sel in (("FB", valid), ("F", valid & person), ("B", valid & ~person)):
            out[name].append(region_metrics(d[sel], g[sel]))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--gt", required=True)
    parser.add_argument("--pred", required=True)
    parser.add_argument("--mask", required=True)
    parser.add_argument("--min", type=float, default=0.1)
    parser.add_argument("--max", type=float, default=100.0)
    parser.add_argument("--clip", action="store_true")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    gt = np.load(args.gt)
    pred = np.load(args.pred)
    mask = np.load(args.mask)
    if gt.shape != pred.shape or gt.shape != mask.shape or gt.ndim != 3:
        sys.exit("error: gt, pred and mask must be (N, H, W) stacks of one shape; got %s, %s, %s"
                 % (gt.shape, pred.shape, mask.shape))
    best = None
    result = None
    for _ in range(max(1, args.repeat)):
        start = time.perf_counter()
        result = evaluate(gt, pred, mask, args.min, args.max, args.clip)
        seconds = time.perf_counter() - start
        best = seconds if best is None else min(best, seconds)
    pixels = int(gt.size)
    with open(args.out, "w") as f:
        json.dump({"seconds": best, "mpixel_per_s": pixels / best / 1e6, "images": gt.shape[0],
                   "pixels": pixels, "numpy": np.__version__, "metric_names": METRICS,
                   "metrics": result}, f)


if __name__ == "__main__":
    main()
