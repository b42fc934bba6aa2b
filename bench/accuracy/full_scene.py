#!/usr/bin/python3
"""Side-by-side table of the belt-vortex report's numbers: fast-preset runs on several
seeds against one paper-stiffness run (bench/accuracy/full_scene.sh prints it).

  full_scene.py [--paper DIR] FAST_DIR...

Each DIR holds a finished run's summary.csv (and DIR.time: user, system, wall seconds).
Fast: the mean over the seeds and its 95 % Student interval between seeds (the flow's
variation between packings, the honest error bar of a chaotic flow). Paper: its time mean
and the batch-mean interval within the run (a single packing, so it does not hold the
between-packing variation). The difference is flagged where it exceeds the fast interval.
Without --paper (or while the paper run has no summary.csv) the table shows each fast run's
own time mean with its batch-mean interval beside the mean between seeds.
"""
import argparse
import csv
import math
import os
import re
import sys

try:
    from scipy.stats import t as student_t
except ImportError:  # the quantile is all that is needed; scipy is python3-scipy on Debian
    sys.exit("full_scene.py: needs scipy (apt install python3-scipy)")

ORDER = ["sigma_n_CD_over_AB", "sigma_n_CD", "sigma_n_AB", "floor_share", "circulation",
         "vortex_x", "vortex_y", "core_strain_ratio", "overturning_moment", "tau_AB",
         "tau_CD"]


def summary(d):
    path = os.path.join(d, "summary.csv")
    try:
        with open(path, newline="") as f:
            rows = {r["quantity"]: r for r in csv.DictReader(f)}
    except OSError as e:
        sys.exit(f"full_scene.py: {path}: {e.strerror} (did the run finish?)")
    return rows


def cost(d):
    """CPU and wall seconds of a run, added over the pieces of a resumed one (a line each)"""
    try:
        cpu = wall = 0.0
        with open(d.rstrip("/") + ".time") as f:
            lines = [ln.split() for ln in f if ln.strip() and not ln.startswith("Command")]
        for u, s, e in (ln[:3] for ln in lines):
            cpu += float(u) + float(s)
            wall += float(e)
        return (cpu, wall) if lines else (math.nan, math.nan)
    except (OSError, ValueError):
        return math.nan, math.nan


def between(values):
    n = len(values)
    m = sum(values) / n
    if n < 2:
        return m, math.nan
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1))
    return m, student_t.ppf(0.975, n - 1) * sd / math.sqrt(n)


def fmt(m, h):
    if not math.isfinite(m):
        return "-"
    return f"{m:.4g} +- {h:.2g}" if math.isfinite(h) else f"{m:.4g} (no interval)"


def own(row):
    h = float(row["half_95"]) if row["half_95"] else math.nan
    return fmt(float(row["mean"]), h)


def label(names):
    """what the runs are, from full_scene.sh's folder names: E<value>_fast_<seed> for a
    candidate stiffness, [scenario_]fast_<seed> for the fast preset"""
    e = {m.group(1) for m in (re.search(r"E([^_]+)_fast_\d+$", n) for n in names) if m}
    return f"E = {e.pop()} Pa" if len(e) == 1 else "fast preset"


def fast_only(fast, names):
    print(f"{label(names)}: {len(fast)} seeds ({', '.join(names)}); no finished paper run")
    print("| quantity | " + " | ".join(f"{n} (95 % batch means)" for n in names) +
          " | mean +- 95 % between seeds |")
    print("|---|" + "---|" * (len(names) + 1))
    for q in ORDER:
        if not all(q in f for f in fast):
            continue
        m, h = between([float(f[q]["mean"]) for f in fast])
        print(f"| {q} ({fast[0][q]['unit']}) | " + " | ".join(own(f[q]) for f in fast) +
              f" | {fmt(m, h)} |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--paper")
    ap.add_argument("fast", nargs="+")
    a = ap.parse_args()
    fast = [summary(d) for d in a.fast]
    names = [os.path.basename(d.rstrip("/")) for d in a.fast]
    fc = [cost(d) for d in a.fast]
    fcpu = sorted(c[0] for c in fc)
    if not a.paper or not os.path.exists(os.path.join(a.paper, "summary.csv")):
        fast_only(fast, names)
        print(f"\ncost: fast median {fcpu[len(fcpu) // 2]:.0f} CPU s per run")
        return
    paper = summary(a.paper)
    what = label(names)
    print(f"{what}: {len(fast)} seeds ({', '.join(names)}); paper: {a.paper}")
    print(f"| quantity | {what} (mean +- 95 % between seeds) | paper (mean +- 95 % batch "
          f"means) | paper - it | beyond its interval |")
    print("|---|---|---|---|---|")
    for q in ORDER:
        vals = [float(s[q]["mean"]) for s in fast if q in s]
        if not vals or q not in paper:
            continue
        fm, fh = between(vals)
        pm = float(paper[q]["mean"])
        ph = float(paper[q]["half_95"]) if paper[q]["half_95"] else math.nan
        d = pm - fm
        flag = "-" if not math.isfinite(fh) else ("yes" if abs(d) > fh else "no")
        print(f"| {q} ({paper[q]['unit']}) | {fmt(fm, fh)} | {fmt(pm, ph)} | {d:+.3g} | {flag} |")
    pc = cost(a.paper)
    print(f"\ncost: fast median {fcpu[len(fcpu) // 2]:.0f} CPU s per run; paper {pc[0]:.0f} CPU s"
          f" ({pc[1] / 3600:.2f} h wall)")


if __name__ == "__main__":
    main()
