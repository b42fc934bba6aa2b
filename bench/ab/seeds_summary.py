#!/usr/bin/env python3
"""Prints what bench/ab/seeds.sh measured: per number of seeds N, the mean of
sigma_n(CD)/sigma_n(AB) per variant with its 95 % interval over the seeds (N = 1: the run's
own batch-means interval), the paired difference psi20 - psi0 with its interval and p-values;
then what a seed cost (from cost.csv: the packing and each variant's run, CPU and wall
seconds). usage: seeds_summary.py WORK N..."""
import csv
import statistics
import sys

work, ns = sys.argv[1], [int(n) for n in sys.argv[2:]]
OBS = "ratio:CD/AB"


def num(s):
    return float(s) if s != "" else None


def fmt(x, spec=".3f"):
    return "-" if x is None else format(x, spec)


print(f"sigma_n(CD) / sigma_n(AB), mean +- 95 % interval ({work})")
print(f"{'N':>3} | {'psi0':>18} | {'psi20':>18} | {'psi20 - psi0':>18} | {'p (t)':>7} | "
      f"{'p (flip)':>8} | within-run +- (psi0, psi20)")
for n in ns:
    rows = {r["variant"]: r for r in csv.DictReader(open(f"{work}/ab-{n}.csv"))
            if r["observable"] == OBS}
    a, b = rows["psi0"], rows["psi20"]
    cell = {}
    for v, r in (("psi0", a), ("psi20", b)):
        half = num(r["half"]) if num(r["half"]) is not None else num(r["within_half"])
        tag = "" if num(r["half"]) is not None else "w"
        cell[v] = f"{fmt(num(r['mean']))} +- {fmt(half)}{tag}"
    d = f"{fmt(num(b['diff']), '+.3f')} +- {fmt(num(b['diff_half']))}"
    print(f"{n:>3} | {cell['psi0']:>18} | {cell['psi20']:>18} | {d:>18} | "
          f"{fmt(num(b['p_t']), '.4f'):>7} | {fmt(num(b['p_sign_flip']), '.4f'):>8} | "
          f"{fmt(num(a['within_half']))}, {fmt(num(b['within_half']))}")
print("(w: N = 1, the run's own batch-means interval; p (flip): exact sign-flip test)")

cost = list(csv.DictReader(open(f"{work}/cost.csv")))
print("\ncost per job (cost.csv), median [min, max] over the seeds:")
for label, sel in (("packing", lambda r: r["job"] == "packing"),
                   ("run psi0", lambda r: r["variant"] == "psi0"),
                   ("run psi20", lambda r: r["variant"] == "psi20")):
    rows = [r for r in cost if sel(r)]
    if not rows:
        continue
    for key in ("cpu_s", "wall_s"):
        v = [float(r[key]) for r in rows if r[key]]
        print(f"  {label:9} {key:6} {statistics.median(v):8.1f} [{min(v):.1f}, {max(v):.1f}]"
              f"  ({len(v)} jobs)")
pk = [float(r["cpu_s"]) for r in cost if r["job"] == "packing" and r["cpu_s"]]
rn = [float(r["cpu_s"]) for r in cost if r["job"] == "run" and r["cpu_s"]]
if pk and rn:
    per_seed = statistics.median(pk) + 2 * statistics.median(rn)
    print(f"one seed of this comparison (a packing and two runs): {per_seed / 60:.1f} "
          f"CPU-minutes (stepping loops; median jobs)")
