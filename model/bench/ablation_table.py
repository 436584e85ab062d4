#!/usr/bin/python3
"""Prints the ablation table (markdown) from WORK/results/*.json (`dnd eval` RESULT.json) and the
training logs WORK/runs/*/log.csv: F+B, F and B RMSE with 95 % bootstrap intervals, AbsRel,
delta < 1.25, and the steps / images per second of each run."""
import csv
import json
import pathlib
import sys


def fmt(region, metric):
    if region is None or region["mean"].get(metric) is None:
        return "n/a"
    v = region["mean"][metric]
    lo, hi = region["ci_low"].get(metric), region["ci_high"].get(metric)
    if lo is None or hi is None:
        return f"{v:.3f}"
    return f"{v:.3f} [{lo:.3f}, {hi:.3f}]"


def main():
    work = pathlib.Path(sys.argv[1])
    rows = []
    for path in sorted((work / "results").glob("*.json")):
        r = json.loads(path.read_text())
        regions = r.get("regions", {})
        fb, f, b = regions.get("FB"), regions.get("F"), regions.get("B")
        run = work / "runs" / path.stem / "log.csv"
        steps, ips = "", ""
        if run.exists():
            lines = list(csv.DictReader(run.open()))
            if lines:
                steps = lines[-1]["step"]
                ips = f'{float(lines[-1]["images_per_s"]):.2f}'
        absrel = fb["mean"].get("abs_rel") if fb else None
        d1 = fb["mean"].get("delta1") if fb else None
        rows.append((path.stem, fmt(fb, "rmse_m"), fmt(f, "rmse_m"), fmt(b, "rmse_m"),
                     "n/a" if absrel is None else f"{absrel:.3f}",
                     "n/a" if d1 is None else f"{d1:.3f}", steps, ips,
                     r.get("counts", {}).get("evaluated", "")))
    print("| method | F+B RMSE m [95% CI] | F RMSE m | B RMSE m | AbsRel F+B | delta1 F+B | train steps | train img/s | images |")
    print("|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(str(x) for x in row) + " |")


if __name__ == "__main__":
    main()
