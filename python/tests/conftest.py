"""Shared set-up of the granite Python tests: the CLI and the source tree (from the
environment ctest gives), temporary folders, a short run of the small belt scene."""
import os
import subprocess

import pytest

SOURCE = os.environ.get("GRANITE_SOURCE_DIR",
                        os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
CLI = os.environ.get("GRANITE_CLI", os.path.join(SOURCE, "build", "granite"))
SMALL = os.path.join(SOURCE, "studies", "belt_vortex", "scenarios", "belt_vortex_small.cfg")
# a short version of the small belt scene: 1200 grains packed for 0.05 s, belts for 0.05 s
SHORT = ["stages.[0].duration=0.05", "stages.[0].min_time=0.05", "stages.[1].duration=0.05",
         "output.every=0.01"]


def cli(*args, env=None):
    e = dict(os.environ)
    e.update(env or {})
    r = subprocess.run([CLI, *args], capture_output=True, text=True, env=e)
    assert r.returncode == 0, f"granite {' '.join(args)} failed ({r.returncode}):\n{r.stderr}"
    return r


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A packing cache of the test's own, for the CLI and the API alike."""
    d = tmp_path / "cache"
    monkeypatch.setenv("GRANITE_CACHE_DIR", str(d))
    monkeypatch.delenv("GRANITE_NO_CACHE", raising=False)
    monkeypatch.delenv("GRANITE_THREADS", raising=False)
    return d


@pytest.fixture
def short_run(tmp_path, cache):
    """The CLI's output folder of the short small belt run."""
    out = tmp_path / "cli"
    sets = [x for s in SHORT for x in ("--set", s)]
    cli("run", SMALL, "-o", str(out), "-q", *sets)
    return out
