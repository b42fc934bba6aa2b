"""The readers of every output file return numpy arrays with units in the field names, and
walls.csv reads as it is with numpy.genfromtxt(names=True) and pandas.read_csv."""
import numpy as np
import pytest

import granite


def test_walls_csv_as_it_is(short_run):
    w = np.genfromtxt(short_run / "walls.csv", delimiter=",", names=True, dtype=None,
                      encoding="utf-8")
    assert w.dtype.names[:5] == ("time_s", "stage", "wall", "contacts", "fn_sum_N")
    assert set(w["wall"]) == {"AB", "BC", "CD"}
    meta = granite.read_walls_meta(short_run / "walls.json")
    assert [c["name"] for c in meta["columns"]] == list(w.dtype.names)
    assert meta["time_base"].startswith("run time")


def test_walls_csv_pandas(short_run):
    pd = pytest.importorskip("pandas")
    df = pd.read_csv(short_run / "walls.csv")
    assert list(df.columns[:3]) == ["time_s", "stage", "wall"] and len(df) > 10


def test_readers(short_run):
    run = granite.read_run(short_run)
    walls, frames = run["walls"], run["frames"]
    assert "sigma_n_N_per_m" in walls.dtype.names
    tracks = run["tracks"]
    assert tracks.dtype.names == ("time_s", "id", "x_m", "y_m")
    # one time base: tracks (the loading stage) lie inside walls.csv's run time, at its instants
    assert tracks["time_s"].min() > 0.04 and set(tracks["time_s"]) <= set(walls["time_s"])
    # the last sample is there once, not twice
    assert len(tracks) == len(set(tracks["time_s"])) * len(set(tracks["id"]))
    assert np.allclose(frames["time_s"], sorted(set(walls["time_s"])))
    s = granite.read_snapshot(frames["file"][-1])
    n = len(s["id"])
    assert s["position_m"].shape == (n, 3) and s["velocity_m_per_s"].shape == (n, 3)
    for key in ("radius_m", "mass_kg", "material", "layer", "contacts", "force_N",
                "spin_rad_per_s", "torque_Nm"):
        assert len(s[key]) == n, key
    assert s["time_s"] == frames["time_s"][-1]
    c = granite.read_contacts(run["contact_frames"]["file"][-1])
    assert len(c["i"]) > 0 and np.all(c["fn_N"] == c["fn_N"]) and np.all(c["i"] < c["j"])
    # every particle's contact count is its number of lines in the network
    per = np.bincount(np.concatenate([c["i"], c["j"]]), minlength=n)
    assert np.array_equal(per, s["contacts"])
    g = granite.read_walls_geometry(short_run / "walls.vtp")
    assert list(g["wall"]) == [0, 1, 2] and all(len(p) == 2 for p in g["cells"])
