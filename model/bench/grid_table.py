#!/usr/bin/python3
"""Prints the loss-weight grid table (markdown) of model/bench/grid_search.sh.

Usage: grid_table.py GRID_DIR [CONFIG ...]
Reads GRID_DIR/results/grid-CONFIG.json (`dnd eval` RESULT.json on the validation split),
GRID_DIR/runs/grid-CONFIG/config.json (the effective weights) and log.csv (steps done); one row
per config sorted by F+B RMSE (runs without a result last), then the best config."""
import csv
import json
import pathlib
import sys


def metric(result, region, name):
    value = result.get("regions", {}).get(region, {}).get("mean", {}).get(name)
    return None if value is None else float(value)


def fmt(value):
    return "n/a" if value is None else f"{value:.4f}"


def main():
    grid = pathlib.Path(sys.argv[1])
    configs = sys.argv[2:] or sorted(p.name[len("grid-"):] for p in (grid / "runs").glob("grid-*"))
    rows = []
    for config in configs:
        name = f"grid-{config}"
        run = grid / "runs" / name
        weights = json.loads((run / "config.json").read_text())["weights"]
        steps = ""
        if (run / "log.csv").exists():
            lines = list(csv.DictReader((run / "log.csv").open()))
            steps = lines[-1]["step"] if lines else "0"
        result_path = grid / "results" / f"{name}.json"
        result = json.loads(result_path.read_text()) if result_path.exists() else {}
        rows.append({
            "config": config,
            "weights": weights,
            "fb": metric(result, "FB", "rmse_m"),
            "f": metric(result, "F", "rmse_m"),
            "absrel": metric(result, "FB", "abs_rel"),
            "steps": steps,
        })
    rows.sort(key=lambda r: (r["fb"] is None, r["fb"] if r["fb"] is not None else 0.0))
    print("| config | lambda_d | lambda_p | lambda_s | lambda_f | lambda_n | F+B RMSE m | F RMSE m "
          "| AbsRel F+B | steps |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        w = r["weights"]
        print(f"| {r['config']} | {w['depth']:g} | {w['photometric']:g} | {w['smoothness']:g} | "
              f"{w['flow_shape']:g} | {w['normal_scale']:g} | {fmt(r['fb'])} | {fmt(r['f'])} | "
              f"{fmt(r['absrel'])} | {r['steps']} |")
    best = next((r for r in rows if r["fb"] is not None), None)
    print()
    if best is None:
        print("best: none (no config was evaluated)")
    else:
        w = best["weights"]
        print(f"best (lowest F+B RMSE on the validation split): {best['config']}: "
              f"--w-depth {w['depth']:g} --w-photometric {w['photometric']:g} "
              f"--w-smoothness {w['smoothness']:g} --w-flow-shape {w['flow_shape']:g} "
              f"--w-normal-scale {w['normal_scale']:g} (F+B RMSE {best['fb']:.4f} m)")


if __name__ == "__main__":
    main()
