"""Deterministic stand-ins for a signal that arrives at the worst moment, for subprocess tests.

Each hook makes the process signal itself at one precise point, so the tests wait for nothing
and depend on no timing. Run as ``python -c "import interrupt_hooks as h; h.<hook>(); h.cli(...)"``
with this folder on PYTHONPATH.
"""

import os
import signal
import sys


def cli(*args: str) -> None:
    """Run the ntrailer command line as its console script does."""
    from ntrailer.cli import main

    main(list(args))


def netcdf_lock(signum: int = signal.SIGINT, times: int = 1) -> None:
    """Signal while xarray holds one of the two locks of its netCDF writer's combined lock (the
    moment at which an interrupt used to leave the lock held and the write's close deadlocked);
    ``times = 2``: the impatient user's second Ctrl-C, at the next acquisition."""
    from xarray.backends import locks, netCDF4_

    orig_acquire, orig_set = locks.acquire, netCDF4_.NetCDF4ArrayWrapper.__setitem__
    state = []

    def acquire(lock, blocking=True):
        got = orig_acquire(lock, blocking)
        if state and state[0] == "writing" and len(state) <= times:
            state.append("fired")
            os.kill(os.getpid(), signum)
        return got

    def setitem(self, key, value):
        if not state:
            state.append("writing")
        return orig_set(self, key, value)

    locks.acquire, netCDF4_.NetCDF4ArrayWrapper.__setitem__ = acquire, setitem


def kill_during_write() -> None:
    """SIGKILL (no clean-up possible) once the netCDF file is being written."""
    from xarray.backends import netCDF4_

    orig_set = netCDF4_.NetCDF4ArrayWrapper.__setitem__

    def setitem(self, key, value):
        os.kill(os.getpid(), signal.SIGKILL)
        return orig_set(self, key, value)

    netCDF4_.NetCDF4ArrayWrapper.__setitem__ = setitem


def during_import(module: str, signum: int = signal.SIGINT) -> None:
    """Signal while ``module`` is being imported (from a meta-path finder, inside the import)."""

    class Finder:
        fired = False

        def find_spec(self, name, path=None, target=None):
            if name == module and not Finder.fired:
                Finder.fired = True
                os.kill(os.getpid(), signum)
            return None

    sys.meta_path.insert(0, Finder())


def kill_during_store_creation() -> None:
    """SIGKILL after a sweep store's metadata is written and before its variables are initialised."""
    import xarray as xr

    orig = xr.Dataset.to_zarr

    def to_zarr(self, store, *args, **kwargs):
        out = orig(self, store, *args, **kwargs)
        if kwargs.get("compute") is False:
            os.kill(os.getpid(), signal.SIGKILL)
        return out

    xr.Dataset.to_zarr = to_zarr


def inside_ipopt(signum: int = signal.SIGINT, iteration: int = 2) -> None:
    """Signal from inside IPOPT's iterations: CasADi calls an Opti iteration callback from its C++ loop, and the
    signal's KeyboardInterrupt surfaces there, where CasADi turns it into a failed solve of its own."""
    import casadi

    orig = casadi.Opti.solve

    def solve(self, *args, **kwargs):
        def callback(i):
            if i == iteration:
                os.kill(os.getpid(), signum)

        self.callback(callback)
        return orig(self, *args, **kwargs)

    casadi.Opti.solve = solve


def after_first_chunk(signum: int = signal.SIGINT) -> None:
    """Signal once the sweep's progress shows its first chunk done (the command line's progress callback)."""
    from ntrailer.cli import common

    orig = common.ProgressBar.__call__

    def call(self, t):
        out = orig(self, t)
        if t >= 1 and not getattr(call, "fired", False):
            call.fired = True
            os.kill(os.getpid(), signum)
        return out

    common.ProgressBar.__call__ = call


def inside_xla(signum: int = signal.SIGTERM, piece: int = 1, where: str = "run") -> None:
    """Signal from another thread while the main thread is inside JAX's compiled solve (``where="run"``, at its
    ``piece``-th call) or inside XLA's compile (``where="compile"``): the helper thread waits for the main thread to
    reach the call, then signals at once, so the signal lands inside native code, not between bytecodes."""
    import threading

    from ntrailer.engines import jax_engine

    orig = jax_engine._compiled
    reached = threading.Event()
    calls = [0]

    def fire():
        reached.wait()
        os.kill(os.getpid(), signum)

    threading.Thread(target=fire, daemon=True).start()

    class Exe:
        def __init__(self, exe):
            self.exe = exe

        def __call__(self, *args):
            calls[0] += 1
            if calls[0] == piece:
                reached.set()
            return self.exe(*args)

    def compiled(*args, **kwargs):
        if where == "compile" and not reached.is_set():
            reached.set()
        exe, seconds = orig(*args, **kwargs)
        return Exe(exe), seconds

    jax_engine._compiled = compiled
