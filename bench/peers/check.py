#!/usr/bin/env python3
"""Physics cross-check of run.sh (CHECK=1): the same observables after the same steps.

    check.py STEPS GRANITE_VTP LIGGGHTS_LOG LAMMPS_LOG

Translational and rotational kinetic energy (J) of all grains: granite's from its last
particles_*.vtp, written as ASCII (m = 4/3 pi r^3 rho, I = 2/5 m r^2, rho = 2500), the peers' from the last
thermo row of their screen output (ke, c_rke)."""
import math
import re
import sys

RHO = 2500.0


def granite_energy(path):
    text = open(path).read()
    arr = lambda name: [float(v) for v in re.search(
        r'<DataArray[^>]*Name="%s"[^>]*>(.*?)</DataArray>' % name, text, re.S).group(1).split()]
    r, v, w = arr("radius"), arr("velocity"), arr("spin")
    kt = kr = 0.0
    for i, ri in enumerate(r):
        m = 4.0 / 3.0 * math.pi * ri ** 3 * RHO
        kt += 0.5 * m * (v[3 * i] ** 2 + v[3 * i + 1] ** 2 + v[3 * i + 2] ** 2)
        kr += 0.5 * 0.4 * m * ri * ri * (w[3 * i] ** 2 + w[3 * i + 1] ** 2 + w[3 * i + 2] ** 2)
    return len(r), kt, kr


def peer_energy(path):
    last = None
    cols = None
    for line in open(path, errors="replace"):
        f = line.split()
        if f and f[0] == "Step":
            cols = f
        elif cols and f and f[0].isdigit() and len(f) == len(cols):
            last = dict(zip(cols, f))
        elif line.startswith("Loop time"):
            break
    if not last:
        sys.exit("check.py: no thermo row in %s" % path)
    return int(last["Atoms"]), float(last["KinEng"]), float(last.get("c_rke", last.get("rke")))


def main():
    steps, gvtu, llog, mlog = sys.argv[1:5]
    rows = [("granite", granite_energy(gvtu)), ("liggghts", peer_energy(llog)),
            ("lammps", peer_energy(mlog))]
    print("\nafter %s steps: kinetic energy of all grains (physics cross-check)" % steps)
    print("%-9s %7s %14s %14s %10s" % ("code", "N", "E_trans J", "E_rot J", "vs granite"))
    g = rows[0][1][1]
    for code, (n, kt, kr) in rows:
        print("%-9s %7d %14.6g %14.6g %10.3f" % (code, n, kt, kr, kt / g if g else float("nan")))


if __name__ == "__main__":
    main()
