"""ctypes declarations of the public C API (include/granite/granite.h) that the package uses.

The library is found, in order, at $GRANITE_LIB, where the build or the install put it
(_paths.py, written by CMake), beside this package's install prefix, or on the loader's
path. Structures mirror the C ones field for field; ctypes lays them out as the C compiler
does.
"""
import ctypes
import ctypes.util
import os

try:
    from . import _paths
except ImportError:  # a source tree that CMake has not configured
    _paths = None

GR_DIAG_MSG = 1024
FIELDS = {"position": 0, "velocity": 1, "force": 2, "omega": 3, "torque": 4,
          "history": 5, "radius": 6, "mass": 7}
STATUS = {0: "ok", 1: "invalid input", 2: "I/O error", 3: "plugin error",
          4: "numerical failure", 5: "out of memory", 6: "interrupted"}


class Diag(ctypes.Structure):
    _fields_ = [("status", ctypes.c_int), ("msg", ctypes.c_char * GR_DIAG_MSG)]


class WallStats(ctypes.Structure):
    _fields_ = [("name", ctypes.c_char_p), ("contacts", ctypes.c_int),
                ("force", ctypes.c_double * 3), ("fn", ctypes.c_double),
                ("ft", ctypes.c_double), ("torque", ctypes.c_double),
                ("height", ctypes.c_double), ("sigma_n", ctypes.c_double),
                ("tau", ctypes.c_double), ("escaped", ctypes.c_long)]


class PairForce(ctypes.Structure):
    _fields_ = [("i", ctypes.c_int32), ("j", ctypes.c_int32), ("fn", ctypes.c_double),
                ("ft", ctypes.c_double)]


class RunOptions(ctypes.Structure):
    _fields_ = [("out_dir", ctypes.c_char_p), ("progress", ctypes.c_int),
                ("force", ctypes.c_int), ("log", ctypes.c_void_p),
                ("threads", ctypes.c_int), ("on_step", ctypes.c_void_p),
                ("user", ctypes.c_void_p), ("stop", ctypes.c_void_p),
                ("cache_dir", ctypes.c_char_p), ("cache_refresh", ctypes.c_int),
                ("studies", ctypes.POINTER(ctypes.c_void_p)), ("nstudies", ctypes.c_int),
                ("wall_full_scan", ctypes.c_int)]


def _candidates():
    env = os.environ.get("GRANITE_LIB")
    if env:
        yield env
    here = os.path.dirname(os.path.abspath(__file__))
    if _paths is not None:
        for p in (_paths.LIB,):
            yield p if os.path.isabs(p) else os.path.normpath(os.path.join(here, p))
    found = ctypes.util.find_library("granite")
    if found:
        yield found


def _study_candidates():
    here = os.path.dirname(os.path.abspath(__file__))
    if _paths is not None:
        for p in _paths.STUDIES:
            yield p if os.path.isabs(p) else os.path.normpath(os.path.join(here, p))


def _load():
    tried = []
    for path in _candidates():
        try:
            return ctypes.CDLL(path), path
        except OSError as e:
            tried.append(f"{path}: {e}")
    raise ImportError("granite: cannot load libgranite (set GRANITE_LIB to its path); tried "
                      + ("; ".join(tried) or "nothing: no _paths.py and not on the loader's path"))


lib, LIB_PATH = _load()


def _sig(name, res, *args):
    f = getattr(lib, name)
    f.restype = res
    f.argtypes = list(args)


P = ctypes.c_void_p
_sig("gr_registry_open", ctypes.c_int, ctypes.c_char_p, ctypes.POINTER(P), ctypes.POINTER(Diag))
_sig("gr_registry_close", None, P)
_sig("gr_scenario_load", ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
     ctypes.POINTER(ctypes.c_char_p), ctypes.c_int, ctypes.POINTER(P), ctypes.POINTER(Diag))
_sig("gr_scenario_free", None, P)
_sig("gr_run_create", ctypes.c_int, P, P, ctypes.POINTER(RunOptions), ctypes.POINTER(P),
     ctypes.POINTER(Diag))
_sig("gr_run_destroy", None, P)
_sig("gr_run_sim", P, P)
_sig("gr_run_execute", ctypes.c_int, P, ctypes.POINTER(Diag))
_sig("gr_sim_step", ctypes.c_int, P, ctypes.c_long, ctypes.POINTER(Diag))
_sig("gr_sim_has_field", ctypes.c_int, P, ctypes.c_int)
_sig("gr_sim_count", ctypes.c_size_t, P)
_sig("gr_sim_dim", ctypes.c_int, P)
_sig("gr_sim_time", ctypes.c_double, P)
_sig("gr_sim_dt", ctypes.c_double, P)
_sig("gr_sim_steps", ctypes.c_long, P)
_sig("gr_sim_threads", ctypes.c_int, P)
_sig("gr_sim_field_mut", ctypes.POINTER(ctypes.c_double), P, ctypes.c_int, ctypes.c_int)
_sig("gr_sim_ids", ctypes.POINTER(ctypes.c_int32), P)
_sig("gr_sim_materials", ctypes.POINTER(ctypes.c_int32), P)
_sig("gr_sim_layers", ctypes.POINTER(ctypes.c_int32), P)
_sig("gr_sim_kinetic_energy", ctypes.c_double, P)
_sig("gr_sim_potential_energy", ctypes.c_double, P)
_sig("gr_sim_contact_count", ctypes.c_size_t, P)
_sig("gr_sim_contact_counts", None, P, ctypes.POINTER(ctypes.c_int32))
_sig("gr_sim_record_pair_forces", None, P, ctypes.c_int)
_sig("gr_sim_pair_forces", ctypes.c_int, P, ctypes.POINTER(ctypes.POINTER(PairForce)),
     ctypes.POINTER(ctypes.c_size_t), ctypes.POINTER(ctypes.c_int), ctypes.POINTER(Diag))
_sig("gr_sim_wall_count", ctypes.c_int, P)
_sig("gr_sim_wall_stats", ctypes.c_int, P, ctypes.c_int, ctypes.POINTER(WallStats))
_sig("gr_sim_wall_measure_length", ctypes.c_double, P, ctypes.c_int)


class GraniteError(RuntimeError):
    """A failed call: status (the C gr_status) and the library's message."""

    def __init__(self, status, message):
        super().__init__(f"{message} ({STATUS.get(status, status)})")
        self.status = status


def check(rc, diag):
    if rc:
        raise GraniteError(rc, diag.msg.decode(errors="replace") or "unknown error")
