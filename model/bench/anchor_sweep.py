#!/usr/bin/python3
"""Compares sparse-anchoring schemes on one raw prediction, for choosing them on a dev split.

usage: anchor_sweep.py SPLIT PRED/depth.npy [STRIDE]
  PRED is a `dnd predict --sparse-anchor none` folder (its pred.json names the frames) made on
  a dev split, never on a test split that is reported. Every STRIDE-th frame (default 1) is
  used. It prints per-image mean F+B and F RMSE (valid ground truth inside split.json's
  gt_valid_range_m, F = mask > 0 with at least 20 pixels) for: no anchoring, `local` (one
  normalised-convolution pass, benchmark/baselines/sparse_anchor.h), coarse-to-fine chains
  of passes like `multiscale`, and `--sparse-anchor-people`'s per-person pass before `local`
  (priors 0.25 .. 2; with the pass's masks eroded / dilated by 2 px, the evaluation's exact). Pure NumPy + OpenCV; it mirrors the C++ passes, not the C++
  evaluation's conventions, so compare its rows with each other only.
"""
import json
import os
import sys

import cv2
import numpy as np


def anchor_pass(depth, sparse, sigma, prior_points, use_global):
    """One pass: depth * exp((G*r + w g) / (G*1 + w)), r = ln(sparse / depth) at the points."""
    s = (sparse > 0) & (depth > 0)
    if not s.any():
        return depth
    r = np.zeros_like(depth)
    r[s] = np.log(sparse[s] / depth[s])
    g = np.median(r[s]) if use_global else 0.0
    num = cv2.GaussianBlur(r, (0, 0), sigma, borderType=cv2.BORDER_REFLECT_101)
    den = cv2.GaussianBlur(s.astype(np.float64), (0, 0), sigma, borderType=cv2.BORDER_REFLECT_101)
    w = prior_points / (2 * np.pi * sigma * sigma)
    return depth * np.exp((num + w * g) / (np.maximum(den, 0) + w))


def people_pass(depth, sparse, mask, prior):
    """Each person instance times exp(sum r / (n + prior)) over its own n points."""
    out = depth.copy()
    s = (sparse > 0) & (depth > 0)
    for k in np.unique(mask):
        points = (mask == k) & s
        n = int(points.sum())
        if k == 0 or n == 0:
            continue
        inside = (mask == k) & (depth > 0)
        out[inside] = depth[inside] * np.exp(np.log(sparse[points] / depth[points]).sum() / (n + prior))
    return out


def chain(width, first_div, finest_div, prior, fine_prior):
    """Passes at width / first_div, halving down to width / finest_div."""
    passes, div = [], first_div
    while div <= finest_div:
        passes.append((max(1.0, width / div), prior if not passes else fine_prior, not passes))
        div *= 2
    return passes


def main():
    split, pred = sys.argv[1], sys.argv[2]
    stride = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    meta = json.load(open(os.path.join(split, "split.json")))
    enc = meta["encodings"]
    lo, hi = meta.get("gt_valid_range_m", [0.1, 10.0])
    frames = {}
    for line in open(os.path.join(split, "frames.jsonl")):
        f = json.loads(line)
        frames[f["id"]] = f
    ids = json.load(open(os.path.join(os.path.dirname(pred), "pred.json")))["frame_ids"]
    stack = np.load(pred)
    width = stack.shape[2]
    schemes = {"none": [], "local (width/32, 0.5)": [(max(1.0, width / 32), 0.5, True)]}
    for first in (16, 8, 4):
        for fine_prior in (0.1, 0.5):
            schemes[f"width/{first}..width/128 (0.5, then {fine_prior})"] = chain(
                width, first, 128, 0.5, fine_prior)

    local = [(max(1.0, width / 32), 0.5, True)]
    kernel = np.ones((5, 5), np.uint8)
    for prior in (0.25, 0.5, 1.0, 2.0):
        schemes[f"people ({prior}) + local"] = [("people", prior, None)] + local
    schemes["people (0.25) + local, pass mask eroded 2 px"] = [("people", 0.25, "erode")] + local
    schemes["people (0.25) + local, pass mask dilated 2 px"] = [("people", 0.25, "dilate")] + local
    schemes["local + people (0.25) after"] = local + [("people", 0.25, None)]

    def read(f, key):
        scale = enc[key]["scale"] or 1.0
        return cv2.imread(os.path.join(split, f[key]), -1).astype(np.float64) / scale

    results = {k: ([], []) for k in schemes}
    for i, fid in enumerate(ids):
        if i % stride:
            continue
        f = frames[fid]
        gt, sparse = read(f, "gt"), read(f, "sparse")
        mask = cv2.imread(os.path.join(split, f["mask"]), -1)
        valid = (gt > lo) & (gt < hi)
        person = valid & (mask > 0)
        for name, passes in schemes.items():
            d = stack[i].astype(np.float64)
            for a, b, c in passes:
                if a == "people":
                    m = mask if c is None else getattr(cv2, c)(mask, kernel)
                    d = people_pass(d, sparse, m, b)
                else:
                    d = anchor_pass(d, sparse, a, b, c)
            results[name][0].append(np.sqrt(np.mean((d[valid] - gt[valid]) ** 2)))
            if person.sum() >= 20:
                results[name][1].append(np.sqrt(np.mean((d[person] - gt[person]) ** 2)))
    for name, (fb, fp) in results.items():
        print(f"{name:42s} F+B RMSE {np.mean(fb):.4f}  F RMSE {np.mean(fp):.4f}  "
              f"({len(fb)} / {len(fp)} images)")


if __name__ == "__main__":
    main()
