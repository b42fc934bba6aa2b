"""The Python package over libgranite: a run from Python writes the same walls.csv as the
CLI, byte for byte (same options: the packing cache's semantics included); the particle
arrays are the engine's own memory (a write through numpy is what the next step sees)."""
import os

import numpy as np

import granite
from conftest import SHORT, SMALL, cli


def test_walls_csv_same_as_cli_byte_for_byte(tmp_path, cache, monkeypatch):
    sets = [x for s in SHORT for x in ("--set", s)]
    # first both pack afresh (GRANITE_NO_CACHE, which both read), then both load the
    # packing the last of them saved
    for attempt in ("packs", "loads the cached packing"):
        if attempt == "packs":
            monkeypatch.setenv("GRANITE_NO_CACHE", "1")
        else:
            monkeypatch.delenv("GRANITE_NO_CACHE")
        a, b = tmp_path / f"cli-{len(attempt)}", tmp_path / f"py-{len(attempt)}"
        cli("run", SMALL, "-o", str(a), "-q", *sets)
        with granite.Run(SMALL, sets=SHORT, out_dir=b) as run:
            run.execute()
            steps = run.sim.steps
        csv_a, csv_b = (p / "walls.csv" for p in (a, b))
        assert csv_a.read_bytes() == csv_b.read_bytes(), attempt
        assert (a / "walls.json").exists() and (b / "walls.json").exists()
        print(f"{attempt}: {steps} steps, walls.csv {len(csv_a.read_bytes())} bytes, identical")
    assert len(list(cache.iterdir())) == 1   # one packing, saved and then loaded
    packed = (tmp_path / "cli-5" / "walls.csv").read_text().count("packing")
    assert packed > 0 and (tmp_path / "cli-24" / "walls.csv").read_text().count("packing") == 0


def test_run_n_steps_and_wall_stats(tmp_path, cache):
    with granite.Run(SMALL, sets=SHORT) as run:
        sim = run.sim
        n0 = sim.steps
        sim.step(25)
        assert sim.steps == n0 + 25
        assert sim.count == 1200 and sim.dim == 2 and sim.threads == 1
        walls = sim.wall_stats()
        assert list(walls["wall"]) == ["AB", "BC", "CD"]
        assert walls["measure_length_m"][1] == 0.2
        assert np.all(np.isfinite(walls["sigma_n_N_per_m"]))


def test_arrays_are_zero_copy(cache):
    with granite.Run(SMALL, sets=SHORT) as run:
        sim = run.sim
        sim.step(1)
        x, vx = sim.field("position", 0), sim.field("velocity", 0)
        assert not x.flags.owndata and x.flags.writeable
        assert x.ctypes.data == sim.field("position", 0).ctypes.data   # the same memory
        k = int(np.argmax(sim.field("position", 1)))   # the top particle: free of contacts
        x0 = float(x[k])
        vx[k] = 0.5   # through numpy, into the engine
        sim.step(1)
        moved = x[k] - x0   # the view sees the engine's new position without asking again
        assert abs(moved - 0.5 * sim.dt) < 1e-3 * 0.5 * sim.dt, (moved, 0.5 * sim.dt)
        ids = sim.ids
        assert ids.dtype == np.int32 and len(set(ids.tolist())) == sim.count
        assert sim.has("omega") and sim.field("omega", 2).shape == (sim.count,)


def test_pair_forces_and_counts(cache):
    with granite.Run(SMALL, sets=SHORT) as run:
        sim = run.sim
        sim.record_pair_forces(True)
        sim.step(3000)   # the grains have landed
        pairs, recorded = sim.pair_forces()
        assert recorded and len(pairs) > 0
        counts = sim.contact_counts()
        assert counts.sum() == 2 * len(pairs)
        assert np.all(pairs["fn_N"] == pairs["fn_N"]) and np.all(pairs["ft_N"] >= 0)
