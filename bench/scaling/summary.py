#!/usr/bin/env python3
"""Medians of a bench/scaling/run.sh results file: summary.py RESULTS

One line per sample: size N threads tag steps reps loop_wall_s loop_cpu_s particle_steps
peak_rss_kB contacts_at_end [cpu]. Times are granite's own stepping-loop times (set-up
excluded), summed over the sample's runs; cpu is the CPU a run was pinned to, '-' (or
absent, in files written before pinning) for a run left to the scheduler.

Issue 7's two targets that this benchmark measures (docs/performance.md):
- the one-thread cost per particle-step within 20 % from the smallest N to the largest,
  compared on each pinned CPU by itself (else on the unpinned runs);
- two threads at least 1.8x one thread, where one thread is the faster CPU's run at that N
  (when pinned): the strict reading, since an unpinned one-thread run may land on the
  slower CPU. Beside it: the ceiling that the slower CPU leaves, 1 + its rate / the
  faster's, and two threads' rate as a share of the two CPUs' rates added.
"""
import statistics
import sys


def read(path):
    groups = {}
    for line in open(path):
        f = line.split()
        size, n, t, tag, steps, reps, wall, cpu, ps, rss, contacts = f[:11]
        core = f[11] if len(f) > 11 else "-"
        groups.setdefault((int(n), int(t), core), []).append(dict(
            steps=int(steps), reps=int(reps), wall=float(wall), cpu=float(cpu), ps=float(ps),
            rss=float(rss), contacts=float(contacts)))
    return groups


def table(groups):
    """prints the medians; returns {(n, t, core): (wall rate, cpu cost ns)}"""
    print("\nmedians over rounds; rates in 1e6 particle-steps/s of the stepping loop")
    print("%8s %7s %4s %6s %11s %8s %8s %9s %9s %8s %8s %9s" % (
        "N", "threads", "cpu", "rounds", "runs x st", "wall", "cpu", "ns/p-st", "cpu ns",
        "RSS_MiB", "B/part", "cont/gr"))
    out = {}
    for key in sorted(groups, key=lambda k: (k[0], k[1], k[2])):
        n, t, core = key
        g = groups[key]
        r_wall = statistics.median(x["ps"] / x["wall"] for x in g)
        r_cpu = statistics.median(x["ps"] / x["cpu"] for x in g)
        rss = statistics.median(x["rss"] for x in g)
        cont = statistics.median(x["contacts"] for x in g) / n
        out[key] = (r_wall, 1e9 / r_cpu)
        print("%8d %7d %4s %6d %5d x %3d %8.2f %8.2f %9.1f %9.1f %8.1f %8.0f %9.2f" % (
            n, t, core, len(g), g[0]["reps"], g[0]["steps"], r_wall / 1e6, r_cpu / 1e6,
            1e9 / r_wall * t, 1e9 / r_cpu, rss / 1024.0, rss * 1024.0 / n, cont))
    print("cpu: the CPU a one-thread run was pinned to ('-': left to the scheduler); "
          "ns/p-st: wall time x threads per particle-step (core-nanoseconds); cpu ns: CPU "
          "time of all threads per particle-step; cont/gr: contacts per grain at the end")
    return out


def flat_cost(res):
    """one line per CPU (or for the unpinned runs): the cost at the smallest and largest N"""
    cores = sorted({c for (n, t, c) in res if t == 1})
    verdicts = []
    for core in cores:
        cost = {n: res[(n, 1, core)][1] for (n, t, c) in res if t == 1 and c == core}
        if len(cost) < 2:
            continue
        lo, hi = min(cost), max(cost)
        ratio = cost[hi] / cost[lo]
        verdicts.append(ratio <= 1.2)
        where = "left to the scheduler" if core == "-" else "pinned to cpu %s" % core
        print("cost per particle-step, 1 thread %s (CPU): %.1f ns at N = %d, %.1f ns at "
              "N = %d: %.2fx (flat within 20%%: %s)" % (where, cost[lo], lo, cost[hi], hi,
                                                      ratio, "yes" if ratio <= 1.2 else "no"))
    if len(verdicts) > 1:
        print("cost flat within 20 %% on every CPU: %s" % ("yes" if all(verdicts) else "no"))


def two_threads(res):
    for n in sorted({n for (n, t, c) in res}):
        if (n, 2, "-") not in res:
            continue
        r2 = res[(n, 2, "-")][0]
        ones = {c: res[(n, 1, c)][0] for (m, t, c) in res if m == n and t == 1}
        pinned = {c: r for c, r in ones.items() if c != "-"}
        if len(pinned) >= 2:
            # two threads can use at most the two fastest CPUs
            fast, slow = sorted(pinned, key=pinned.get, reverse=True)[:2]
            sp = r2 / pinned[fast]
            print("two threads at N = %d: %.2fx one thread on the faster cpu %s, %.2fx on "
                  "cpu %s (ceiling %.2fx: two threads at %.0f %% of the two CPUs' rates "
                  "added) (target 1.8x: %s)" % (
                      n, sp, fast, r2 / pinned[slow], slow,
                      1 + pinned[slow] / pinned[fast], 100 * r2 / (pinned[fast] + pinned[slow]),
                      "met" if sp >= 1.8 else "not met"))
        elif ones:
            base = ones.get("-", max(ones.values()))
            sp = r2 / base
            print("two threads at N = %d: %.2fx one thread (target 1.8x: %s)" % (
                n, sp, "met" if sp >= 1.8 else "not met"))


def main():
    res = table(read(sys.argv[1]))
    flat_cost(res)
    two_threads(res)


if __name__ == "__main__":
    main()
