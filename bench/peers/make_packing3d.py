#!/usr/bin/env python3
"""Turn one settled 3D granite packing into the same spheres for granite, LAMMPS and LIGGGHTS.

    make_packing3d.py VTU|CSV[.gz] OUTDIR [--tiles K] [--density 2500]
    make_packing3d.py --stats VTU|CSV[.gz]

reads the Points and radius arrays of an ASCII particles_*.vtp (output.vtk_format = "ascii") written by `granite run` on
a 3D scene (or a packing3d.csv[.gz] this script wrote before) and writes into OUTDIR:
  packing.csv       x,y,z,r       granite's particles generator "file"
  data.lammps       atom_style sphere (id type diameter density x y z), 3D box
  data.liggghts     atom_style granular (same columns, two atom types: grains and walls)
  packing.env       N, XLO, XHI, YLO, YHI, ZHI, RMAX: the walls and the box, for run.sh

The scene is bench/peers/granite_column.cfg's: walls at x = +-0.05, y = +-0.05 and the
floor z = 0. --tiles K places K copies of the column side by side along x (shifted by the
box width 0.1 m), so a larger scene keeps the settled contact network of the base one; the
wall at x = XHI moves out with them. --cut F keeps only the grains whose centre lies in the
lowest fraction F of the column's height (for a smaller scene with the same network).
Python standard library only, so the benchmark needs no numpy.
"""
import argparse
import gzip
import os
import re
import sys

WIDTH = 0.1                 # the box: [-0.05, 0.05]^2 (granite_column.cfg)
LO = -0.05


def read_array(text, name):
    m = re.search(r'<DataArray[^>]*Name="%s"[^>]*format="ascii">(.*?)</DataArray>' % name,
                  text, re.S)
    if not m:
        sys.exit("make_packing3d: no ASCII DataArray '%s' in the VTU" % name)
    return [float(v) for v in m.group(1).split()]


def load(path):
    """A 3D granite VTU (positions, radii, velocities), or a CSV x,y,z,r (plain or .gz)."""
    if path.endswith(".csv") or path.endswith(".csv.gz"):
        opener = gzip.open if path.endswith(".gz") else open
        parts = []
        with opener(path, "rt") as f:
            for line in f:
                line = line.strip()
                if not line or line[0] in "#xX":
                    continue
                x, y, z, r = (float(v) for v in line.split(",")[:4])
                parts.append((x, y, z, r))
        return parts, None
    with open(path) as f:
        text = f.read()
    pos = read_array(text, "position")
    rad = read_array(text, "radius")
    if len(pos) != 3 * len(rad):
        sys.exit("make_packing3d: %d positions for %d radii" % (len(pos) // 3, len(rad)))
    vel = read_array(text, "velocity")
    parts = [(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2], rad[i]) for i in range(len(rad))]
    speeds = [(vel[3 * i] ** 2 + vel[3 * i + 1] ** 2 + vel[3 * i + 2] ** 2) ** 0.5
              for i in range(len(rad))]
    return parts, speeds


def contacts(parts):
    """delta / R* of every touching pair (cells of the largest diameter)."""
    h = 2 * max(p[3] for p in parts)
    cells = {}
    for i, p in enumerate(parts):
        cells.setdefault(tuple(int((p[a] + 10.0) / h) for a in range(3)), []).append(i)
    out = []
    near = [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)]
    for (cx, cy, cz), here in cells.items():
        for dx, dy, dz in near:
            for j in cells.get((cx + dx, cy + dy, cz + dz), ()):
                for i in here:
                    if i >= j:
                        continue
                    xi, yi, zi, ri = parts[i]
                    xj, yj, zj, rj = parts[j]
                    d = ((xi - xj) ** 2 + (yi - yj) ** 2 + (zi - zj) ** 2) ** 0.5
                    if d < ri + rj:
                        out.append((ri + rj - d) * (ri + rj) / (ri * rj))
    return sorted(out)


def stats(path):
    parts, speeds = load(path)
    ov = contacts(parts)
    n = len(parts)
    q = lambda a, f: a[min(len(a) - 1, int(f * len(a)))] if a else 0.0
    top = max(p[2] + p[3] for p in parts)
    line = "%d spheres, top %.4f m | contacts/particle %.2f, delta/R*: median %.3g p99 %.3g " \
           "max %.3g" % (n, top, 2.0 * len(ov) / n, q(ov, .5), q(ov, .99), ov[-1] if ov else 0)
    if speeds:
        s = sorted(speeds)
        line += " | speed m/s: median %.3g p99 %.3g max %.3g" % (q(s, .5), q(s, .99), s[-1])
    print(line)


def arrange(parts, tiles, cut):
    if cut < 1.0:
        top = max(p[2] + p[3] for p in parts)
        parts = [p for p in parts if p[2] <= cut * top]
    out = []
    for k in range(tiles):
        out.extend((x + k * WIDTH, y, z, r) for x, y, z, r in parts)
    return out, LO, LO + tiles * WIDTH


def write_data(path, parts, box, density, ntypes, comment):
    """One atom type for the grains; LIGGGHTS wants a second (the walls' material)."""
    (xlo, xhi), (ylo, yhi), (zlo, zhi) = box
    with open(path, "w") as f:
        f.write("# %s\n\n%d atoms\n%d atom types\n\n" % (comment, len(parts), ntypes))
        f.write("%.9g %.9g xlo xhi\n%.9g %.9g ylo yhi\n%.9g %.9g zlo zhi\n\nAtoms\n\n"
                % (xlo, xhi, ylo, yhi, zlo, zhi))
        for i, (x, y, z, r) in enumerate(parts, 1):
            f.write("%d 1 %.9g %.9g %.9g %.9g %.9g\n" % (i, 2 * r, density, x, y, z))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("src")
    ap.add_argument("outdir", nargs="?", help="not needed with --stats")
    ap.add_argument("--tiles", type=int, default=1)
    ap.add_argument("--cut", type=float, default=1.0)
    ap.add_argument("--density", type=float, default=2500.0)
    ap.add_argument("--csv-only", action="store_true", help="granite's CSV alone")
    ap.add_argument("--stats", action="store_true",
                    help="print contact (and speed) statistics and write nothing")
    a = ap.parse_args()
    if a.stats:
        stats(a.src)
        return
    if not a.outdir:
        ap.error("OUTDIR is needed unless --stats")
    parts, _ = load(a.src)
    parts, xlo, xhi = arrange(parts, a.tiles, a.cut)
    if not parts:
        sys.exit("make_packing3d: no particles")
    os.makedirs(a.outdir, exist_ok=True)
    rmax = max(p[3] for p in parts)
    with open(os.path.join(a.outdir, "packing.csv"), "w") as f:
        f.write("x,y,z,r\n")
        for p in parts:
            f.write("%.9g,%.9g,%.9g,%.9g\n" % p)
    # The walls are planes and the column is open at the top; the peers' fixed box only
    # bounds their bins. A margin above keeps grains thrown up in the first steps inside
    # (a fixed boundary in LAMMPS and LIGGGHTS loses atoms that leave it).
    zhi = max(p[2] + p[3] for p in parts) + 0.05
    box = ((xlo - 2 * rmax, xhi + 2 * rmax), (LO - 2 * rmax, LO + WIDTH + 2 * rmax),
           (-2 * rmax, zhi))
    if not a.csv_only:
        src = os.path.basename(a.src)
        write_data(os.path.join(a.outdir, "data.lammps"), parts, box, a.density, 1,
                   "granite packing %s (LAMMPS, 3D)" % src)
        write_data(os.path.join(a.outdir, "data.liggghts"), parts, box, a.density, 2,
                   "granite packing %s (LIGGGHTS, 3D)" % src)
    with open(os.path.join(a.outdir, "packing.env"), "w") as f:
        f.write("N=%d\nXLO=%.9g\nXHI=%.9g\nYLO=%.9g\nYHI=%.9g\nZHI=%.9g\nRMAX=%.9g\n"
                % (len(parts), xlo, xhi, LO, LO + WIDTH, zhi, rmax))
    print("make_packing3d: %d spheres, walls at x = %g and %g -> %s"
          % (len(parts), xlo, xhi, a.outdir))


if __name__ == "__main__":
    main()
