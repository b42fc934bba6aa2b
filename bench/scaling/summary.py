#!/usr/bin/env python3
"""Medians of a bench/scaling/run.sh results file: summary.py RESULTS

One line per sample: size N threads tag steps reps loop_wall_s loop_cpu_s particle_steps
peak_rss_kB contacts_at_end. Times are granite's own stepping-loop times (set-up excluded),
summed over the sample's runs."""
import statistics
import sys


def main():
    groups = {}
    for line in open(sys.argv[1]):
        size, n, t, tag, steps, reps, wall, cpu, ps, rss, contacts = line.split()
        groups.setdefault((int(n), int(t)), []).append(dict(
            steps=int(steps), reps=int(reps), wall=float(wall), cpu=float(cpu), ps=float(ps),
            rss=float(rss), contacts=float(contacts)))
    print("\nmedians over rounds; rates in 1e6 particle-steps/s of the stepping loop")
    print("%8s %7s %6s %11s %8s %8s %9s %9s %9s %8s %8s %9s" % (
        "N", "threads", "rounds", "runs x st", "wall", "cpu", "ns/p-st", "cpu ns", "speedup",
        "RSS_MiB", "B/part", "cont/gr"))
    one_thread, cpu_cost, wall_rate = {}, {}, {}
    for (n, t) in sorted(groups):
        g = groups[(n, t)]
        r_wall = statistics.median(x["ps"] / x["wall"] for x in g)
        r_cpu = statistics.median(x["ps"] / x["cpu"] for x in g)
        rss = statistics.median(x["rss"] for x in g)
        cont = statistics.median(x["contacts"] for x in g) / n
        wall_rate[(n, t)] = r_wall
        if t == 1:
            one_thread[n] = r_wall
            cpu_cost[n] = 1e9 / r_cpu
        speedup = r_wall / one_thread[n] if n in one_thread else float("nan")
        print("%8d %7d %6d %5d x %3d %8.2f %8.2f %9.1f %9.1f %9.2f %8.1f %8.0f %9.2f" % (
            n, t, len(g), g[0]["reps"], g[0]["steps"], r_wall / 1e6, r_cpu / 1e6,
            1e9 / r_wall * t, 1e9 / r_cpu, speedup, rss / 1024.0, rss * 1024.0 / n, cont))
    print("ns/p-st: wall time x threads per particle-step (core-nanoseconds); cpu ns: CPU "
          "time of all threads per particle-step; speedup: wall rate against 1 thread at the "
          "same N; cont/gr: contacts per grain at the end of a run")
    # the two targets of issue 7 that this benchmark measures (docs/performance.md)
    if len(cpu_cost) >= 2:
        lo, hi = min(cpu_cost), max(cpu_cost)
        ratio = cpu_cost[hi] / cpu_cost[lo]
        print("cost per particle-step, 1 thread (CPU): %.1f ns at N = %d, %.1f ns at N = %d: "
              "%.2fx (flat within 20%%: %s)" % (cpu_cost[lo], lo, cpu_cost[hi], hi, ratio,
                                                 "yes" if ratio <= 1.2 else "no"))
    for n in sorted(one_thread):
        if (n, 2) in wall_rate:
            sp = wall_rate[(n, 2)] / one_thread[n]
            print("two threads at N = %d: %.2fx one thread (target 1.8x: %s)" % (
                n, sp, "met" if sp >= 1.8 else "not met"))


if __name__ == "__main__":
    main()
