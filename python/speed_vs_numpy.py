#!/usr/bin/python3
"""dnd.evaluate on in-memory arrays against the NumPy formulas of benchmark/numpy_metrics.py,
side by side in one run, on the same frames.

  PYTHONPATH=build/python /usr/bin/python3 python/speed_vs_numpy.py --split SPLIT \
      [--repeat 3] [--threads 1]

Predictions are the ground truth times a seeded log-normal factor (sigma 0.1), held in memory.
Both sides evaluate the split's test frames with ground truth in F+B, F and B over
gt_valid_range_m with predictions clipped to it (protocol dnd). dnd.evaluate is timed twice:
on the split folder (it reads and decodes the ground truth and masks from the files on every
call) and on a dnd.GroundTruth decoded once beforehand (ground truth in memory, as the NumPy
side gets it; the training-loop use). Both must give the same dict. The NumPy side has no
bootstrap or bins. Prints, for each, the best wall-clock and CPU seconds of --repeat runs and
the speed-up over NumPy (CPU time is the fairer number on a loaded machine; both sides use one
thread with --threads 1).

On this VM a page fault is expensive, and glibc's malloc returns large freed blocks to the
kernel or keeps them depending on what the process allocated before (its dynamic mmap and
trim thresholds), so NumPy's per-image float64 temporaries either fault afresh on every call
or are recycled: the same NumPy run took 0.15 or 1.6 CPU-s (94K or 353K page faults). By
default both sides therefore run with fixed thresholds (mallopt: blocks up to 256 MB come
from the heap and the heap is never trimmed below 1 GB); --default-malloc keeps glibc's.
"""
import argparse
import ctypes
import importlib.util
import os
import sys
import time

import numpy as np

import dnd


def load_numpy_metrics():
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "benchmark",
                        "numpy_metrics.py")
    spec = importlib.util.spec_from_file_location("numpy_metrics", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def best_of(repeat, fn):
    """Best wall-clock and best CPU seconds (all threads of the process) of `repeat` runs."""
    wall, cpu = None, None
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        fn()
        seconds, cpu_seconds = time.perf_counter() - start, time.process_time() - start_cpu
        wall = seconds if wall is None else min(wall, seconds)
        cpu = cpu_seconds if cpu is None else min(cpu, cpu_seconds)
    return wall, cpu


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--split", required=True)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--default-malloc", action="store_true",
                        help="keep glibc's dynamic mmap/trim thresholds (see above)")
    args = parser.parse_args()
    if not args.default_malloc:
        libc = ctypes.CDLL("libc.so.6")
        m_trim_threshold, m_mmap_threshold = -1, -3
        if not (libc.mallopt(m_mmap_threshold, 256 << 20) and
                libc.mallopt(m_trim_threshold, 1 << 30)):
            sys.exit("error: mallopt failed (pass --default-malloc)")
    numpy_metrics = load_numpy_metrics()
    split = dnd.read_split(args.split)
    lo, hi = split["info"]["gt_valid_range_m"]
    frames = [f for f in split["frames"] if f["partition"] == "test" and f.get("gt")]
    if not frames:
        sys.exit("error: %s: no test frame with ground truth" % args.split)
    rng = np.random.default_rng(0)
    gt, pred, mask = [], {}, []
    for f in frames:
        g = dnd.read_depth(os.path.join(args.split, f["gt"]), width=f["camera"]["width"],
                           height=f["camera"]["height"])
        gt.append(g)
        pred[f["id"]] = (np.where(g > 0, g, 1.0) *
                         np.exp(0.1 * rng.standard_normal(g.shape))).astype(np.float32)
        if f.get("mask"):
            import cv2  # masks are 16-bit PNGs
            mask.append(cv2.imread(os.path.join(args.split, f["mask"]), cv2.IMREAD_UNCHANGED))
        else:
            mask.append(np.zeros(g.shape, np.uint16))
    pixels = sum(g.size for g in gt)
    gt_stack, mask_stack = np.stack(gt), np.stack(mask)
    pred_stack = np.stack([pred[f["id"]] for f in frames])

    start_cpu = time.process_time()
    ground_truth = dnd.GroundTruth(args.split, threads=args.threads)
    decode_cpu = time.process_time() - start_cpu
    lean = dict(bootstrap=0, depth_bins=[], threads=args.threads)

    def comparable(result):
        return {k: v for k, v in result.items() if k != "provenance"}

    for options in (lean, dict(threads=args.threads)):
        if (comparable(dnd.evaluate(args.split, pred, **options)) !=
                comparable(dnd.evaluate(ground_truth, pred, **options))):
            sys.exit("error: dnd.evaluate on a dnd.GroundTruth differs from the split's files")
    runs = [
        ("NumPy formulas (arrays in memory)", lambda: numpy_metrics.evaluate(
            gt_stack, pred_stack, mask_stack, lo, hi, True)),
        ("dnd.evaluate files, no bins, bootstrap 0", lambda: dnd.evaluate(
            args.split, pred, **lean)),
        ("dnd.evaluate files, defaults (bins, 1000)", lambda: dnd.evaluate(
            args.split, pred, threads=args.threads)),
        ("dnd.evaluate GroundTruth, no bins, bootstrap 0", lambda: dnd.evaluate(
            ground_truth, pred, **lean)),
        ("dnd.evaluate GroundTruth, defaults (bins, 1000)", lambda: dnd.evaluate(
            ground_truth, pred, threads=args.threads)),
    ]
    print("%d images, %.1f Mpixel, NumPy %s, dnd.evaluate threads=%d, best of %d, %s malloc; "
          "dnd.GroundTruth decoded once in %.3f CPU-s (same dicts as from the files)"
          % (len(frames), pixels / 1e6, np.__version__, args.threads, args.repeat,
             "glibc's default" if args.default_malloc else "fixed-threshold", decode_cpu))
    base = None
    for name, fn in runs:
        wall, cpu = best_of(args.repeat, fn)
        base = base or (wall, cpu)
        print("%-48s wall %7.3f s (%5.1fx)  CPU %7.3f s (%5.1fx)  %6.1f Mpixel/CPU-s"
              % (name, wall, base[0] / wall, cpu, base[1] / cpu, pixels / cpu / 1e6))


if __name__ == "__main__":
    main()
