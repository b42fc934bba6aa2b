#!/usr/bin/env python3
"""Turn one settled granite packing into the same particles for granite, LAMMPS and LIGGGHTS.

    make_packing.py VTU|CSV[.gz] OUTDIR [--tiles K] [--half] [--density 2500]

reads the Points and radius arrays of an ASCII particles_*.vtp (output.vtk_format = "ascii") written by `granite run`
(or a packing.csv[.gz] this script wrote before) and writes into OUTDIR:
  packing.csv       x,y,r         granite's particles generator "file"
  data.lammps       atom_style sphere (id type diameter density x y z), 2D box
  data.liggghts     atom_style granular (same columns), quasi-2D slab (in.liggghts says why)
  packing.env       N, XLO, XHI, YHI: the box the walls must enclose, for the run scripts

--tiles K places K copies of the packing side by side (x shifted by the box width 1 m), so
larger scenes keep the settled contact network of the base one; --half keeps only the left
half (particles whose whole disc lies in x <= 0) for a scene of about half the size. The
walls then sit at XLO and XHI.

Python standard library only, so the benchmark needs no numpy.
"""
import argparse
import gzip
import os
import re
import sys

BOX_LO, BOX_HI = -0.5, 0.5      # the walls AB and CD of studies/belt_vortex/scenarios/belt_vortex.cfg


def read_array(text, name):
    m = re.search(r'<DataArray[^>]*Name="%s"[^>]*format="ascii">(.*?)</DataArray>' % name,
                  text, re.S)
    if not m:
        sys.exit("make_packing: no ASCII DataArray '%s' in the file (output.vtk_format = 'ascii'?)" % name)
    return [float(v) for v in m.group(1).split()]


def load_csv(f):
    parts = []
    for line in f:
        line = line.strip()
        if not line or line[0] in "#xX":
            continue
        x, y, r = (float(v) for v in line.split(",")[:3])
        parts.append((x, y, r))
    return parts


def load(path):
    """A granite VTU, or a CSV x,y,r (plain or .gz) as this script writes it."""
    if path.endswith(".csv") or path.endswith(".csv.gz"):
        opener = gzip.open if path.endswith(".gz") else open
        with opener(path, "rt") as f:
            return load_csv(f)
    with open(path) as f:
        text = f.read()
    pos = read_array(text, "position")
    rad = read_array(text, "radius")
    if len(pos) != 3 * len(rad):
        sys.exit("make_packing: %d positions for %d radii" % (len(pos) // 3, len(rad)))
    return [(pos[3 * i], pos[3 * i + 1], rad[i]) for i in range(len(rad))]


def overlaps(parts):
    """delta / R* of every touching pair (cell list of the largest diameter)."""
    h = 2 * rmax_of(parts)
    cells = {}
    for i, (x, y, _) in enumerate(parts):
        cells.setdefault((int((x + 1e3) / h), int((y + 1e3) / h)), []).append(i)
    out = []
    for (cx, cy), here in cells.items():
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for j in cells.get((cx + dx, cy + dy), ()):
                    for i in here:
                        if i >= j:
                            continue
                        xi, yi, ri = parts[i]
                        xj, yj, rj = parts[j]
                        d = ((xi - xj) ** 2 + (yi - yj) ** 2) ** 0.5
                        if d < ri + rj:
                            out.append((ri + rj - d) * (ri + rj) / (ri * rj))
    return sorted(out)


def stats(path):
    with open(path) as f:
        text = f.read()
    v = read_array(text, "velocity")
    speed = sorted((v[3 * i] ** 2 + v[3 * i + 1] ** 2) ** 0.5 for i in range(len(v) // 3))
    ov = overlaps(load(path))
    n = len(speed)
    q = lambda a, f: a[min(len(a) - 1, int(f * len(a)))] if a else 0.0
    print("speed m/s: median %.3g p99 %.3g max %.3g | contacts/particle %.2f, delta/R*: "
          "median %.3g p99 %.3g max %.3g" % (q(speed, .5), q(speed, .99), speed[-1],
                                            2.0 * len(ov) / n, q(ov, .5), q(ov, .99),
                                            ov[-1] if ov else 0.0))


def arrange(parts, tiles, half):
    width = BOX_HI - BOX_LO
    if half:
        kept = [p for p in parts if p[0] + p[2] <= 0.0]
        return kept, BOX_LO, 0.0
    out = []
    for k in range(tiles):
        out.extend((x + k * width, y, r) for x, y, r in parts)
    return out, BOX_LO, BOX_LO + tiles * width


def rmax_of(parts):
    return max(p[2] for p in parts)


def write_lammps_like(path, parts, xlo, xhi, yhi, density, zlo, zhi, ntypes, comment):
    """One atom type for the grains; LIGGGHTS wants a second (the walls' material)."""
    with open(path, "w") as f:
        f.write("# %s\n\n%d atoms\n%d atom types\n\n" % (comment, len(parts), ntypes))
        f.write("%.9g %.9g xlo xhi\n%.9g %.9g ylo yhi\n%.9g %.9g zlo zhi\n\nAtoms\n\n"
                % (xlo, xhi, -2 * rmax_of(parts), yhi, zlo, zhi))
        for i, (x, y, r) in enumerate(parts, 1):
            f.write("%d 1 %.9g %.9g %.9g %.9g 0\n" % (i, 2 * r, density, x, y))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("vtu")
    ap.add_argument("outdir", nargs="?", help="not needed with --stats")
    ap.add_argument("--tiles", type=int, default=1)
    ap.add_argument("--half", action="store_true")
    ap.add_argument("--density", type=float, default=2500.0)
    ap.add_argument("--csv-only", action="store_true", help="granite's CSV alone")
    ap.add_argument("--stats", action="store_true",
                    help="print speed and overlap statistics of VTU and write nothing")
    a = ap.parse_args()
    if a.stats:
        stats(a.vtu)
        return
    if not a.outdir:
        ap.error("OUTDIR is needed unless --stats")
    parts, xlo, xhi = arrange(load(a.vtu), a.tiles, a.half)
    if not parts:
        sys.exit("make_packing: no particles")
    os.makedirs(a.outdir, exist_ok=True)
    rmax = max(p[2] for p in parts)
    # The walls are open-topped planes; the box top only bounds the peers' bins. Leave a
    # margin so grains thrown up in the first steps stay inside (a fixed box boundary in
    # LAMMPS/LIGGGHTS loses atoms that leave it).
    yhi = max(p[1] + p[2] for p in parts) + 0.2
    with open(os.path.join(a.outdir, "packing.csv"), "w") as f:
        f.write("x,y,r\n")
        for x, y, r in parts:
            f.write("%.9g,%.9g,%.9g\n" % (x, y, r))
    if not a.csv_only:
        src = os.path.basename(a.vtu)
        # LAMMPS 2D: z must be periodic and the box spans z = +-0.5 by convention.
        write_lammps_like(os.path.join(a.outdir, "data.lammps"), parts, xlo - 2 * rmax,
                          xhi + 2 * rmax, yhi, a.density, -0.5, 0.5, 1,
                          "granite packing %s (LAMMPS, dimension 2)" % src)
        # LIGGGHTS: a 3D slab (fixed z bounds, no images) with every grain at z = 0.
        lz = 2.2 * rmax
        write_lammps_like(os.path.join(a.outdir, "data.liggghts"), parts, xlo - 2 * rmax,
                          xhi + 2 * rmax, yhi, a.density, -lz / 2, lz / 2, 2,
                          "granite packing %s (LIGGGHTS, quasi-2D slab)" % src)
    with open(os.path.join(a.outdir, "packing.env"), "w") as f:
        f.write("N=%d\nXLO=%.9g\nXHI=%.9g\nYHI=%.9g\nRMAX=%.9g\n"
                % (len(parts), xlo, xhi, yhi, rmax))
    print("make_packing: %d particles, walls at x = %g and %g -> %s"
          % (len(parts), xlo, xhi, a.outdir))


if __name__ == "__main__":
    main()
