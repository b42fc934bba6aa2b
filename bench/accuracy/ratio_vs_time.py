#!/usr/bin/env python3
"""sigma_n(CD) / sigma_n(AB) of belt-vortex runs in consecutive windows of the loading
stage, to see whether the ratio depends on how long the belts have run (docs/accuracy.md,
"CD/AB over the loading stage").

    /usr/bin/python3 bench/accuracy/ratio_vs_time.py [--width 4] RUN_DIR...

Each RUN_DIR is a finished `granite run` folder of the belt-vortex scene (walls.csv with
walls AB and CD). Per window of WIDTH seconds of loading (from its start) and per run: the
mean of the ratio of the window's mean stresses, with a 95 % interval from batch means of
1 s (the walls' sigma_n decorrelates in about 1 s; a shorter batch would understate it).
With several runs the last column is the mean over the runs and its 95 % interval between
runs (Student's t). Prints the commit of this checkout."""
import argparse
import csv
import math
import os
import subprocess
import sys

import numpy as np
try:
    from scipy import stats
except ImportError:
    sys.exit("ratio_vs_time.py: needs scipy (apt install python3-scipy)")

def t95(dof):
    """Student's t at 97.5 % for dof degrees of freedom"""
    return float(stats.t.ppf(0.975, dof))


def read_run(folder):
    """run time (s) of the loading stage's rows and the AB and CD stresses (N/m)"""
    t, ab, cd = {}, {}, {}
    with open(os.path.join(folder, "walls.csv"), newline="") as f:
        for row in csv.DictReader(f):
            if row["stage"] != "loading":
                continue
            key = float(row["time_s"])
            if row["wall"] == "AB":
                ab[key] = float(row["sigma_n_N_per_m"])
            elif row["wall"] == "CD":
                cd[key] = float(row["sigma_n_N_per_m"])
    times = sorted(set(ab) & set(cd))
    if len(times) < 4:
        sys.exit(f"ratio_vs_time.py: {folder}/walls.csv has no loading stage with walls AB "
                 "and CD")
    t = np.array(times)
    return t - t[0], np.array([ab[k] for k in times]), np.array([cd[k] for k in times])


def window_ratio(t, ab, cd, lo, hi):
    """ratio of the window's means and its 95 % half-width from 1 s batches (NaN when the
    window holds fewer than two batches)"""
    sel = (t >= lo) & (t < hi)
    if sel.sum() < 2:
        return math.nan, math.nan
    ratio = cd[sel].mean() / ab[sel].mean()
    edges = np.arange(lo, hi + 1e-9, 1.0)
    batches = []
    for a, b in zip(edges[:-1], edges[1:]):
        s = (t >= a) & (t < b)
        if s.sum() > 0:
            batches.append(cd[s].mean() / ab[s].mean())
    if len(batches) < 2:
        return ratio, math.nan
    b = np.array(batches)
    return ratio, t95(len(b) - 1) * b.std(ddof=1) / math.sqrt(len(b))


def fmt(m, h):
    if math.isnan(m):
        return "-"
    return f"{m:.3f}" + ("" if math.isnan(h) else f" ± {h:.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=float, default=4.0, help="window length, s (default 4)")
    ap.add_argument("runs", nargs="+")
    a = ap.parse_args()
    data = [read_run(r) for r in a.runs]
    end = min(d[0][-1] for d in data)
    names = [os.path.basename(os.path.normpath(r)) for r in a.runs]
    head = ["loading time, s"] + names + (["mean over runs"] if len(data) > 1 else [])
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    lo = 0.0
    while lo + a.width <= end + 0.5:   # the last sample is one output interval before the end
        cells, means = [], []
        for t, ab, cd in data:
            m, h = window_ratio(t, ab, cd, lo, lo + a.width)
            cells.append(fmt(m, h))
            means.append(m)
        if len(data) > 1:
            v = np.array(means)
            cells.append(fmt(v.mean(), t95(len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v))))
        print(f"| {lo:g}-{lo + a.width:g} | " + " | ".join(cells) + " |")
        lo += a.width
    here = os.path.dirname(os.path.abspath(__file__))
    rev = subprocess.run(["git", "-C", here, "rev-parse", "--short", "HEAD"],
                         capture_output=True, text=True).stdout.strip()
    print(f"\nratio_vs_time.py at commit {rev or 'unknown'}; intervals: 95 %, batches of 1 s "
          "within a run, Student's t between runs")


if __name__ == "__main__":
    main()
