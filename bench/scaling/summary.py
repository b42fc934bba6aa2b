#!/usr/bin/env python3
"""Medians of a bench/scaling/run.sh results file: summary.py RESULTS

One line per run: size N threads tag steps wall_s user_s sys_s rss_kB; tag "setup" (0 steps,
subtracted) or "runK". Rates in particle-steps/s over the time-stepping alone."""
import statistics
import sys


def main():
    groups = {}
    for line in open(sys.argv[1]):
        size, n, t, tag, steps, wall, user, sys_, rss = line.split()
        g = groups.setdefault((int(n), int(t)), {"setup": None, "runs": []})
        row = dict(steps=int(steps), wall=float(wall), cpu=float(user) + float(sys_),
                   rss=int(rss))
        if tag == "setup":
            g["setup"] = row
        else:
            g["runs"].append(row)
    print("\nmedians; loop = run minus the 0-step run; rates in 1e6 particle-steps/s")
    print("%8s %7s %5s %6s %8s %8s %8s %8s %9s %9s %8s %8s" % (
        "N", "threads", "runs", "steps", "wall_s", "setup_s", "wall", "cpu", "ns/p-st",
        "speedup", "RSS_MiB", "B/part"))
    one_thread = {}
    for (n, t) in sorted(groups):
        g = groups[(n, t)]
        if not g["runs"]:
            continue
        s = g["setup"] or dict(wall=0.0, cpu=0.0)
        wall = statistics.median(r["wall"] for r in g["runs"]) - s["wall"]
        cpu = statistics.median(r["cpu"] for r in g["runs"]) - s["cpu"]
        rss = statistics.median(r["rss"] for r in g["runs"])
        work = float(n) * g["runs"][0]["steps"]
        r_wall = work / wall if wall > 0 else float("nan")
        r_cpu = work / cpu if cpu > 0 else float("nan")
        if t == 1:
            one_thread[n] = r_wall
        speedup = r_wall / one_thread[n] if n in one_thread else float("nan")
        print("%8d %7d %5d %6d %8.2f %8.2f %8.3f %8.3f %9.1f %9.2f %8.1f %8.0f" % (
            n, t, len(g["runs"]), g["runs"][0]["steps"], wall + s["wall"], s["wall"],
            r_wall / 1e6, r_cpu / 1e6, 1e9 / r_wall * t, speedup, rss / 1024.0,
            rss * 1024.0 / n))
    print("ns/p-st: wall time x threads per particle-step (core-nanoseconds); speedup: wall "
          "rate against 1 thread at the same N")
    # the two targets of issue 7 that this benchmark measures (docs/performance.md)
    if len(one_thread) >= 2:
        cost = {n: 1e9 / r for n, r in one_thread.items()}
        lo, hi = min(cost), max(cost)
        ratio = cost[hi] / cost[lo]
        print("cost per particle-step, 1 thread: %.1f ns at N = %d, %.1f ns at N = %d: "
              "%.2fx (flat within 20%%: %s)" % (cost[lo], lo, cost[hi], hi, ratio,
                                                 "yes" if ratio <= 1.2 else "no"))
    for n in sorted(one_thread):
        if (n, 2) in groups and groups[(n, 2)]["runs"]:
            g, s = groups[(n, 2)], groups[(n, 2)]["setup"] or dict(wall=0.0)
            wall = statistics.median(r["wall"] for r in g["runs"]) - s["wall"]
            sp = float(n) * g["runs"][0]["steps"] / wall / one_thread[n] if wall > 0 else 0
            print("two threads at N = %d: %.2fx one thread (target 1.8x: %s)" % (
                n, sp, "met" if sp >= 1.8 else "not met"))


if __name__ == "__main__":
    main()
