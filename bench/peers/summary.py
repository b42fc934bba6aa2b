#!/usr/bin/env python3
"""Medians of a run.sh results file:  summary.py RESULTS N [--label WORD]

RESULTS has one line per run: code tag steps wall_s user_s sys_s peak_rss_kB. Tags: "one"
(a one-grain run: the code's fixed memory), "setup" (the scene with 0 steps), "runK" (timed).
Rates are particle-steps per second:
  wall  N steps / median wall time (what a user waits for, set-up included)
  loop  N steps / (median wall - set-up wall): the time-stepping alone
  cpu   N steps / (median user+sys - set-up user+sys): the same in CPU time, which a process
        waiting for a core does not accumulate, so it holds up on a busy machine
Memory: (median peak RSS - the one-grain run's) / N."""
import statistics
import sys


def summarise(rows, n):
    timed = [r for r in rows if r["tag"].startswith("run")]
    if not timed:
        return None
    setup = next((r for r in rows if r["tag"] == "setup"), None)
    one = next((r for r in rows if r["tag"] == "one"), None)
    med = lambda k: statistics.median(r[k] for r in timed)
    work = float(n) * timed[0]["steps"]
    wall, cpu, rss = med("wall"), med("cpu"), med("rss")
    s_wall = setup["wall"] if setup else 0.0
    s_cpu = setup["cpu"] if setup else 0.0
    rate = lambda t: work / t if t > 0 else float("nan")
    base = one["rss"] if one else 0
    return dict(runs=len(timed), steps=timed[0]["steps"], wall=wall, cpu=cpu, s_wall=s_wall,
                s_cpu=s_cpu, r_wall=rate(wall), r_loop=rate(wall - s_wall),
                r_cpu=rate(cpu - s_cpu), rss=rss / 1024.0, base=base / 1024.0,
                bpp=(rss - base) * 1024.0 / n,
                spread=(max(r["wall"] for r in timed) - min(r["wall"] for r in timed)) / wall)


def round_ratios(mine, theirs):
    """Per round K: (their runK cpu - their set-up cpu) / (mine likewise), the throughput
    ratio within one round, which load that comes and goes between rounds moves less."""
    def per_round(rows):
        setup = next((r["cpu"] for r in rows if r["tag"] == "setup"), 0.0)
        return {r["tag"]: r["cpu"] - setup for r in rows if r["tag"].startswith("run")}
    a, b = per_round(mine), per_round(theirs)
    return [b[t] / a[t] for t in sorted(a, key=lambda t: int(t[3:])) if t in b and a[t] > 0]


def main():
    path, n = sys.argv[1], int(sys.argv[2])
    rows = {}
    for line in open(path):
        code, tag, steps, wall, user, sys_, rss = line.split()
        rows.setdefault(code, []).append(dict(tag=tag, steps=int(steps), wall=float(wall),
                                              cpu=float(user) + float(sys_), rss=int(rss)))
    res = {c: s for c, s in ((c, summarise(r, n)) for c, r in rows.items()) if s}
    print("\nmedians of the timed runs; N = %d particles; rates in 1e6 particle-steps/s" % n)
    print("%-9s %4s %6s %8s %8s %7s %7s %7s %7s %7s %8s %8s %6s" % (
        "code", "runs", "steps", "wall_s", "cpu_s", "setup_s", "wall", "loop", "cpu",
        "ns/p-st", "RSS_MiB", "base_MiB", "B/part"))
    for code, r in res.items():
        print("%-9s %4d %6d %8.2f %8.2f %7.2f %7.3f %7.3f %7.3f %7.1f %8.1f %8.1f %6.0f" % (
            code, r["runs"], r["steps"], r["wall"], r["cpu"], r["s_wall"], r["r_wall"] / 1e6,
            r["r_loop"] / 1e6, r["r_cpu"] / 1e6, 1e9 / r["r_cpu"], r["rss"], r["base"],
            r["bpp"]))
    for code, r in res.items():
        if r["spread"] > 0.15:
            print("note: %s's wall times spread over %.0f %% of their median: the machine was "
                  "busy, so the cpu column is the one to compare" % (code, 100 * r["spread"]))
    for me in ("granite", "base"):
        g = res.get(me)
        for peer in ("liggghts", "lammps", "base"):
            p = res.get(peer)
            if g and p and peer != me and not (me == "base" and peer == "base"):
                print("%s/%-8s throughput: wall %.2fx  loop %.2fx  cpu %.2fx;  memory per "
                      "particle %.2fx" % (me, peer, g["r_wall"] / p["r_wall"],
                                          g["r_loop"] / p["r_loop"], g["r_cpu"] / p["r_cpu"],
                                          g["bpp"] / p["bpp"]))
                pr = round_ratios(rows[me], rows[peer])
                if pr:
                    print("%s/%-8s cpu throughput round by round: median %.3fx (%s)" % (
                        me, peer, statistics.median(pr), " ".join("%.3f" % x for x in pr)))


if __name__ == "__main__":
    main()
