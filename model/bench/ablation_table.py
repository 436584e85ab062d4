#!/usr/bin/python3
"""Prints the ablation table (markdown) from WORK/results/*.json (`dnd eval` RESULT.json) and the
training logs WORK/runs/*/log.csv: F+B, F and B RMSE with 95 % bootstrap intervals, AbsRel,
delta < 1.25, and the steps / images per second of each run (a pretraining run `pre-<name>` adds
"+ N pre"); then the gate: `dnd compare`'s paired differences (WORK/compare/*-vs-dnd-full-s*.json)
of every classical fill against full of each seed on F+B and F RMSE."""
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


def last_step(log_csv):
    """(steps, images/s) of a run's last log line, or ("", "")."""
    if not log_csv.exists():
        return "", ""
    lines = list(csv.DictReader(log_csv.open()))
    if not lines:
        return "", ""
    return lines[-1]["step"], f'{float(lines[-1]["images_per_s"]):.2f}'


def print_gate(work):
    """The paired differences full - fill (negative: full better) with their 95 % intervals."""
    rows = []
    for path in sorted((work / "compare").glob("baseline-*-vs-dnd-full-s*.json")):
        c = json.loads(path.read_text())
        cells, wins = [], True
        for region in ("FB", "F"):
            m = c["regions"].get(region, {}).get("metrics", {}).get("rmse_m")
            if m is None:
                cells.append("n/a")
                wins = False
                continue
            cells.append(f'{m["difference"]:+.3f} [{m["ci_low"]:+.3f}, {m["ci_high"]:+.3f}]')
            wins = wins and m["b_better"] and m["significant"]
        rows.append((c["method_b"], c["method_a"], *cells, "yes" if wins else "no"))
    if not rows:
        return
    print()
    print("| full run | against | F+B RMSE full - fill [95% CI] | F RMSE full - fill [95% CI] | full better on both, interval excludes 0 |")
    print("|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(str(x) for x in row) + " |")


def main():
    work = pathlib.Path(sys.argv[1])
    rows = []
    for path in sorted((work / "results").glob("*.json")):
        r = json.loads(path.read_text())
        regions = r.get("regions", {})
        fb, f, b = regions.get("FB"), regions.get("F"), regions.get("B")
        steps, ips = last_step(work / "runs" / path.stem / "log.csv")
        pre_steps, _ = last_step(work / "runs" / ("pre-" + path.stem) / "log.csv")
        if pre_steps:
            steps = f"{steps} + {pre_steps} pre"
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
    print_gate(work)


if __name__ == "__main__":
    main()
