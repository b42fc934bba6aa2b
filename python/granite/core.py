"""Runs and simulations through libgranite: build a scenario's run, execute it or step its
simulation, and read the particles as numpy views of the engine's own arrays (no copy: a
write through the view is what the next step sees)."""
import ctypes
import os

import numpy as np

from . import _lib
from ._lib import lib, Diag, GraniteError, check

_registry = None


def _open_registry():
    """One plugin registry per process: it is read-only once open (granite.h)."""
    global _registry
    if _registry is None:
        reg, d = ctypes.c_void_p(), Diag()
        check(lib.gr_registry_open(None, ctypes.byref(reg), ctypes.byref(d)), d)
        _registry = reg
    return _registry


def _studies():
    """The studies the CLI offers (tools/granite/commands.c), from their module beside the
    library, so that a scenario naming one runs from Python as from `granite run`."""
    out = []
    for path in _lib._study_candidates():
        if os.path.exists(path):
            mod = ctypes.CDLL(path)
            out.append(ctypes.cast(ctypes.addressof(
                ctypes.c_char.in_dll(mod, "gr_belt_vortex_study")), ctypes.c_void_p).value)
    return out


def cli_options(threads=None):
    """What `granite run` reads from the environment (tools/granite/commands.c,
    cli_options): GRANITE_THREADS when threads is not given, the packing cache folder
    (GRANITE_CACHE_DIR, else ~/.cache/granite), GRANITE_NO_CACHE, GRANITE_WALL_FULL_SCAN.
    The API and the CLI given the same options give the same results, bit for bit."""
    env = os.environ
    if threads is None and env.get("GRANITE_THREADS", "").strip().isdigit():
        threads = int(env["GRANITE_THREADS"]) or None
    cache = env.get("GRANITE_CACHE_DIR") or os.path.join(env.get("HOME") or "/tmp",
                                                          ".cache", "granite")
    return {"threads": threads or 0, "cache_dir": cache,
            "cache_refresh": "GRANITE_NO_CACHE" in env,
            "wall_full_scan": "GRANITE_WALL_FULL_SCAN" in env}


class Run:
    """A scenario's run (gr_run): Run(path, sets=["key=value", ...], out_dir=None,
    threads=None, cache_dir=..., cache_refresh=..., force=False). Options default to the
    CLI's (cli_options). execute() runs every stage and writes out_dir as `granite run -o`
    does; .sim is its simulation."""

    def __init__(self, scenario, sets=(), out_dir=None, threads=None, text=None,
                 force=False, **options):
        opts = cli_options(threads)
        opts.update(options)
        self._keep = []   # the C side holds these pointers for the run's life
        d = Diag()
        csets = (ctypes.c_char_p * max(1, len(sets)))(*[s.encode() for s in sets])
        self._sc = ctypes.c_void_p()
        check(lib.gr_scenario_load(str(scenario).encode(), text.encode() if text else None,
                                   csets, len(sets), ctypes.byref(self._sc), ctypes.byref(d)),
              d)
        studies = _studies()
        arr = (ctypes.c_void_p * max(1, len(studies)))(*studies)
        o = _lib.RunOptions()
        o.out_dir = os.fspath(out_dir).encode() if out_dir is not None else None
        o.force = int(force)
        o.threads = int(opts["threads"] or 0)
        o.cache_dir = opts["cache_dir"].encode() if opts["cache_dir"] else None
        o.cache_refresh = int(bool(opts["cache_refresh"]))
        o.studies = ctypes.cast(arr, ctypes.POINTER(ctypes.c_void_p))
        o.nstudies = len(studies)
        o.wall_full_scan = int(bool(opts["wall_full_scan"]))
        self._keep += [csets, arr, o]
        self._run = ctypes.c_void_p()
        rc = lib.gr_run_create(self._sc, _open_registry(), ctypes.byref(o),
                               ctypes.byref(self._run), ctypes.byref(d))
        if rc:
            lib.gr_scenario_free(self._sc)
            self._sc = None
            check(rc, d)
        self.sim = Sim(lib.gr_run_sim(self._run), self)

    def execute(self):
        d = Diag()
        check(lib.gr_run_execute(self._run, ctypes.byref(d)), d)
        return self

    def close(self):
        if getattr(self, "_run", None):
            lib.gr_run_destroy(self._run)
            self._run = None
        if getattr(self, "_sc", None):
            lib.gr_scenario_free(self._sc)
            self._sc = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        self.close()


class Sim:
    """The engine of a run (gr_sim). Array accessors return numpy views of the engine's own
    memory, valid until particles are added or removed (a stage's deletions): take them
    again after such a change."""

    def __init__(self, ptr, owner):
        self._p = ctypes.c_void_p(ptr)
        self._owner = owner   # the run owns the memory the views show

    # ---- clocks and sizes
    @property
    def count(self):
        return lib.gr_sim_count(self._p)

    @property
    def dim(self):
        return lib.gr_sim_dim(self._p)

    @property
    def time(self):
        return lib.gr_sim_time(self._p)

    @property
    def dt(self):
        return lib.gr_sim_dt(self._p)

    @property
    def steps(self):
        return lib.gr_sim_steps(self._p)

    @property
    def threads(self):
        return lib.gr_sim_threads(self._p)

    def step(self, n=1):
        d = Diag()
        check(lib.gr_sim_step(self._p, int(n), ctypes.byref(d)), d)
        return self

    # ---- particle arrays, without copies
    def has(self, field):
        return bool(lib.gr_sim_has_field(self._p, _lib.FIELDS[field]))

    def field(self, field, axis=0):
        """One axis of a field ("position", "velocity", "force", "omega", "torque",
        "radius", "mass") as a writable float64 view of n values. omega and torque in 2D:
        axis 2 only."""
        ptr = lib.gr_sim_field_mut(self._p, _lib.FIELDS[field], int(axis))
        if not ptr:
            raise GraniteError(1, f"field {field} axis {axis} is not allocated in this scene")
        return np.ctypeslib.as_array(ptr, shape=(self.count,))

    def vector(self, field):
        """The field's axes as a list of views (None where the scene has no such axis)."""
        axes = range(3) if field in ("omega", "torque") else range(self.dim)
        return [self.field(field, a) if lib.gr_sim_field_mut(self._p, _lib.FIELDS[field], a)
                else None for a in axes]

    def _ints(self, fn):
        ptr = fn(self._p)
        return np.ctypeslib.as_array(ptr, shape=(self.count,))

    @property
    def ids(self):
        return self._ints(lib.gr_sim_ids)

    @property
    def materials(self):
        return self._ints(lib.gr_sim_materials)

    @property
    def layers(self):
        return self._ints(lib.gr_sim_layers)

    # ---- contacts and energies (copies: computed, not stored)
    def contact_counts(self):
        out = np.zeros(self.count, dtype=np.int32)
        lib.gr_sim_contact_counts(self._p, out.ctypes.data_as(ctypes.POINTER(ctypes.c_int32)))
        return out

    def record_pair_forces(self, on=True):
        lib.gr_sim_record_pair_forces(self._p, int(bool(on)))

    def pair_forces(self):
        """The touching pairs: a structured array (i, j, fn_N, ft_N) and whether the
        forces were recorded by the pass that made them (record_pair_forces before the
        step), else they are NaN."""
        ptr, n, rec, d = ctypes.POINTER(_lib.PairForce)(), ctypes.c_size_t(), ctypes.c_int(), Diag()
        check(lib.gr_sim_pair_forces(self._p, ctypes.byref(ptr), ctypes.byref(n),
                                     ctypes.byref(rec), ctypes.byref(d)), d)
        dt = np.dtype([("i", "<i4"), ("j", "<i4"), ("fn_N", "<f8"), ("ft_N", "<f8")])
        if n.value == 0:
            return np.zeros(0, dtype=dt), bool(rec.value)
        raw = np.ctypeslib.as_array(ctypes.cast(ptr, ctypes.POINTER(ctypes.c_byte)),
                                    shape=(n.value * dt.itemsize,))
        return raw.view(dt).copy(), bool(rec.value)

    @property
    def kinetic_energy(self):
        return lib.gr_sim_kinetic_energy(self._p)

    @property
    def potential_energy(self):
        return lib.gr_sim_potential_energy(self._p)

    def wall_stats(self):
        """The walls' totals of the last force evaluation, as walls.csv has them: a
        structured array, one row per wall, units in the field names."""
        dt = np.dtype([("wall", "U64"), ("contacts", "<i4"), ("fn_sum_N", "<f8"),
                       ("ft_sum_N", "<f8"), ("fx_N", "<f8"), ("fy_N", "<f8"), ("fz_N", "<f8"),
                       ("torque_Nm", "<f8"), ("height_m", "<f8"), ("sigma_n_N_per_m", "<f8"),
                       ("tau_N_per_m", "<f8"), ("escaped", "<i8"), ("measure_length_m", "<f8")])
        nw = lib.gr_sim_wall_count(self._p)
        out = np.zeros(nw, dtype=dt)
        for w in range(nw):
            s = _lib.WallStats()
            lib.gr_sim_wall_stats(self._p, w, ctypes.byref(s))
            out[w] = (s.name.decode(), s.contacts, s.fn, s.ft, s.force[0], s.force[1],
                      s.force[2], s.torque, s.height, s.sigma_n, s.tau, s.escaped,
                      lib.gr_sim_wall_measure_length(self._p, w))
        return out
