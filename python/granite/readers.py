"""Readers for every file `granite run` writes (docs/outputs.md), returning numpy arrays
whose field names carry their units. Only numpy and the standard library: the VTK files
are parsed here (XML header, then the appended raw block, zlib-compressed or not, or ASCII
values), so reading needs no VTK."""
import json
import os
import struct
import xml.etree.ElementTree as ET
import zlib

import numpy as np

# VTK array names -> the names (with units) the readers give them
UNITS = {"position": "position_m", "radius": "radius_m", "mass": "mass_kg",
         "velocity": "velocity_m_per_s", "force": "force_N", "spin": "spin_rad_per_s",
         "torque": "torque_Nm", "fn": "fn_N", "ft": "ft_N", "TIME": "time_s"}
_TYPES = {"Float64": "f8", "Float32": "f4", "Int32": "i4", "Int64": "i8", "UInt8": "u1",
          "UInt32": "u4", "UInt64": "u8"}


def read_walls(path):
    """walls.csv as a structured array: time_s, stage, wall, contacts, fn_sum_N, ..."""
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")


def read_walls_meta(path):
    """walls.json (the sidecar of walls.csv) as a dict."""
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def read_tracks(path):
    """tracks.csv (belt-vortex study) as a structured array: time_s, id, x_m, y_m."""
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")


def read_pvd(path):
    """A .pvd collection: a structured array of (time_s, file) with paths made absolute."""
    root = ET.parse(path).getroot()
    base = os.path.dirname(os.path.abspath(path))
    rows = [(float(e.get("timestep")), os.path.join(base, e.get("file")))
            for e in root.iter("DataSet")]
    return np.array(rows, dtype=[("time_s", "f8"), ("file", "U4096")])


def _split(data):
    """The XML part of a .vtp and its appended raw block (b'' when none)."""
    at = data.find(b"<AppendedData")
    if at < 0:
        return data, b""
    start = data.index(b"_", data.index(b">", at)) + 1
    end = data.rindex(b"</AppendedData>")
    return data[:at] + b"</VTKFile>", data[start:end].rstrip(b"\n")


def _decode(arr, raw, header, compressed, byte_order):
    dt = np.dtype(_TYPES[arr.get("type")]).newbyteorder("<" if byte_order == "LittleEndian"
                                                         else ">")
    ncomp = int(arr.get("NumberOfComponents", "1"))
    if arr.get("format") == "ascii":
        values = np.array((arr.text or "").split(), dtype=dt.str)
    else:
        hs, hfmt = (8, "Q") if header == "UInt64" else (4, "I")
        end = "<" if byte_order == "LittleEndian" else ">"
        off = int(arr.get("offset"))
        if compressed:
            nb, _, _ = struct.unpack_from(end + 3 * hfmt, raw, off)
            sizes = struct.unpack_from(end + nb * hfmt, raw, off + 3 * hs)
            at, parts = off + (3 + nb) * hs, []
            for s in sizes:
                parts.append(zlib.decompress(raw[at:at + s]))
                at += s
            buf = b"".join(parts)
        else:
            (n,) = struct.unpack_from(end + hfmt, raw, off)
            buf = raw[off + hs:off + hs + n]
        values = np.frombuffer(buf, dtype=dt)
    values = values.astype(dt.newbyteorder("="))
    return values.reshape(-1, ncomp) if ncomp > 1 else values


def read_vtp(path):
    """Every array of a granite .vtp: {section: {name: array}} for the sections
    FieldData, PointData, CellData, Points, Verts, Lines, Polys."""
    with open(path, "rb") as f:
        xml, raw = _split(f.read())
    root = ET.fromstring(xml)
    header = root.get("header_type", "UInt32")
    compressed = root.get("compressor") is not None
    order = root.get("byte_order", "LittleEndian")
    out = {}
    for sec in ("FieldData", "PointData", "CellData", "Points", "Verts", "Lines", "Polys"):
        for node in root.iter(sec):
            d = out.setdefault(sec, {})
            for arr in node.findall("DataArray"):
                d[arr.get("Name")] = _decode(arr, raw, header, compressed, order)
    return out


def _with_units(arrays):
    return {UNITS.get(k, k): v for k, v in arrays.items()}


def read_snapshot(path):
    """A particles_NNNNN.vtp: a dict of arrays, units in the names: time_s, position_m
    (n x 3), id, radius_m, mass_kg, material, layer, contacts, velocity_m_per_s, force_N,
    and where the scene has spin, spin_rad_per_s and torque_Nm (n x 3)."""
    v = read_vtp(path)
    out = {"time_s": float(v["FieldData"]["TIME"][0]),
           "position_m": v["Points"]["position"]}
    out.update(_with_units(v.get("PointData", {})))
    return out


def read_contacts(path):
    """A contacts_NNNNN.vtp: the touching pairs as point indices i, j (into the points of
    the particle frame of the same instant), the particles' ids id_i, id_j, the forces
    fn_N, ft_N (NaN where not recorded), and time_s and position_m (n x 3)."""
    v = read_vtp(path)
    conn = v.get("Lines", {}).get("connectivity", np.zeros(0, dtype=np.int32)).reshape(-1, 2)
    ids = v["PointData"]["id"]
    cells = v.get("CellData", {})
    return {"time_s": float(v["FieldData"]["TIME"][0]), "position_m": v["Points"]["position"],
            "i": conn[:, 0], "j": conn[:, 1], "id_i": ids[conn[:, 0]], "id_j": ids[conn[:, 1]],
            "fn_N": cells.get("fn", np.zeros(0)), "ft_N": cells.get("ft", np.zeros(0))}


def read_walls_geometry(path):
    """walls.vtp: points (position_m, k x 3), the cells' point lists and each cell's wall
    index (into walls.json's walls)."""
    v = read_vtp(path)
    cells = v.get("Lines") or v.get("Polys") or {"connectivity": np.zeros(0, np.int32),
                                                 "offsets": np.zeros(0, np.int32)}
    starts = np.concatenate([[0], cells["offsets"][:-1]]) if len(cells["offsets"]) else []
    polys = [cells["connectivity"][a:b] for a, b in zip(starts, cells["offsets"])]
    return {"position_m": v["Points"]["position"], "cells": polys,
            "wall": v.get("CellData", {}).get("wall", np.zeros(0, np.int32))}


def read_run(out_dir):
    """What a run folder holds, by file name: walls (read_walls), walls_meta, tracks (if
    the study wrote them), frames (read_pvd of particles.pvd) and contact_frames."""
    j = lambda name: os.path.join(out_dir, name)
    out = {}
    if os.path.exists(j("walls.csv")):
        out["walls"] = read_walls(j("walls.csv"))
    if os.path.exists(j("walls.json")):
        out["walls_meta"] = read_walls_meta(j("walls.json"))
    if os.path.exists(j("tracks.csv")):
        out["tracks"] = read_tracks(j("tracks.csv"))
    if os.path.exists(j("particles.pvd")):
        out["frames"] = read_pvd(j("particles.pvd"))
    if os.path.exists(j("contacts.pvd")):
        out["contact_frames"] = read_pvd(j("contacts.pvd"))
    return out
