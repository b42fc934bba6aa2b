"""granite from Python: build and run a scenario, step its simulation, read the particles as
numpy views of the engine's arrays (no copy), read the wall statistics, and read every file
a run writes (docs/outputs.md) into numpy arrays with units in the field names.

    import granite
    run = granite.Run("studies/belt_vortex/scenarios/belt_vortex_small.cfg",
                      sets=["stages.[1].duration=0.1"], out_dir="out")
    run.execute()
    vx = run.sim.field("velocity", 0)     # the engine's own array
    walls = granite.read_walls("out/walls.csv")
"""
from ._lib import GraniteError, LIB_PATH
from .core import Run, Sim, cli_options
from .readers import (read_contacts, read_pvd, read_run, read_snapshot, read_tracks,
                      read_vtp, read_walls, read_walls_geometry, read_walls_meta)

__all__ = ["Run", "Sim", "GraniteError", "cli_options", "read_walls", "read_walls_meta",
           "read_tracks", "read_pvd", "read_vtp", "read_snapshot", "read_contacts",
           "read_walls_geometry", "read_run", "LIB_PATH"]
