"""A run's snapshots read with VTK itself (Debian's python3-vtk9): the surface filter of a
snapshot keeps one point per particle, and every array VTK reads is what granite wrote:
the engine's own values at that instant (binary: exactly; ASCII: to its 17 digits) and
what granite's reader gives."""
import numpy as np
import pytest

import granite
from conftest import SHORT, SMALL

vtk = pytest.importorskip("vtk")
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402


def vtk_read(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    return r.GetOutput()


def engine_arrays(sim):
    """What the run's last frame holds, straight from the engine."""
    n, z = sim.count, np.zeros(sim.count)
    vec = lambda f: np.column_stack([a if a is not None else z for a in sim.vector(f)][:3]
                                    + [z] * (3 - min(3, len(sim.vector(f)))))
    views = {"id": sim.ids, "radius": sim.field("radius"), "mass": sim.field("mass"),
             "material": sim.materials, "layer": sim.layers, "contacts": sim.contact_counts(),
             "velocity": vec("velocity"), "force": vec("force"), "spin": vec("omega"),
             "torque": vec("torque"), "points": vec("position")}
    return {k: np.array(v) for k, v in views.items()}   # views die with the run: copies


@pytest.mark.parametrize("fmt", ["binary", "ascii"])
def test_surface_filter_and_arrays(tmp_path, cache, fmt):
    out = tmp_path / fmt
    with granite.Run(SMALL, sets=SHORT + [f"output.vtk_format={fmt}"], out_dir=out) as run:
        run.execute()
        want = engine_arrays(run.sim)
    last = granite.read_pvd(out / "particles.pvd")["file"][-1]
    data = vtk_read(last)
    n = len(want["id"])
    for f in (vtk.vtkDataSetSurfaceFilter(), vtk.vtkGeometryFilter()):
        f.SetInputData(data)
        f.Update()
        assert f.GetOutput().GetNumberOfPoints() == n, type(f).__name__
    assert data.GetNumberOfVerts() == n
    mine = granite.read_vtp(last)["PointData"]
    pd = data.GetPointData()
    names = {pd.GetArrayName(k) for k in range(pd.GetNumberOfArrays())}
    assert names == set(want) - {"points"}
    for name in names:
        got = vtk_to_numpy(pd.GetArray(name))
        assert np.array_equal(got, mine[name]), name          # VTK == granite's reader
        assert np.array_equal(got, want[name]), (name, got[:8], want[name][:8])   # the engine
    assert np.array_equal(vtk_to_numpy(data.GetPoints().GetData()), want["points"])
    c = vtk_read(granite.read_pvd(out / "contacts.pvd")["file"][-1])
    assert c.GetNumberOfLines() == want["contacts"].sum() // 2
    fn = vtk_to_numpy(c.GetCellData().GetArray("fn"))
    assert np.array_equal(fn, granite.read_contacts(
        granite.read_pvd(out / "contacts.pvd")["file"][-1])["fn_N"])
    w = vtk_read(out / "walls.vtp")
    assert w.GetNumberOfLines() == 3


def test_paraview_script_renders(short_run, tmp_path):
    """open_in_paraview.py runs in ParaView (pvbatch, Debian's paraview and
    python3-paraview, under xvfb-run) and renders the run's last frame."""
    import shutil
    import subprocess
    if not (shutil.which("pvbatch") and shutil.which("xvfb-run")):
        pytest.skip("pvbatch or xvfb-run not installed (paraview, python3-paraview, xvfb)")
    import random
    png = tmp_path / "pv.png"
    # A loaded machine sometimes hands pvbatch an X server that is not ready ("bad X server
    # connection", from Xvfb, not from the script); such a start is tried again, on another
    # display number, up to three times. Any other failure fails at once.
    for _ in range(3):
        r = subprocess.run(["xvfb-run", "-n", str(random.randint(100, 30000)), "-s",
                            "-screen 0 1280x1024x24", "pvbatch",
                            str(short_run / "open_in_paraview.py"), str(png)],
                           capture_output=True, text=True, timeout=300)
        if "bad X server connection" not in r.stderr:
            break
    if "No module named 'paraview'" in r.stderr:
        pytest.skip("ParaView's Python modules are not installed (python3-paraview)")
    assert r.returncode == 0 and png.exists() and png.stat().st_size > 10000, r.stderr[-3000:]
