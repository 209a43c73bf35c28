"""The one place that installs and removes MuJoCo's process-global callbacks.

``mujoco.set_mjcb_passive`` and ``mujoco.set_mjcb_control`` are global to the
process (docs/stack.md). :func:`installed` is the only code that touches them: it installs
a simulation's pair, refuses to nest (two simulations stepping at once in one
process would silently use each other's forces), and always restores the previous
(empty) callbacks on exit, also when the body raised.

A callback is a Python callable or a C function pointer (a ``ctypes`` function object,
such as a numba ``cfunc``'s ``.ctypes``: ``plant_jit.native``), which MuJoCo then calls
with no Python frame; the caller keeps that object alive while it is installed.
"""

from __future__ import annotations

import contextlib
import threading
from typing import Callable, Iterator

import mujoco

from aeotts_mj.core.errors import SimulationError

__all__ = [
    "Callback", "CallbackConflict", "installed", "current_owner",
]

Callback = Callable[[mujoco.MjModel, mujoco.MjData], None]
"""The signature of a MuJoCo callback: ``callback(model, data)``, returning nothing (or
a ctypes function pointer ``void(const mjModel*, mjData*)``)."""

_lock = threading.Lock()
_owner: object | None = None


class CallbackConflict(SimulationError, RuntimeError):
    """Another simulation's callbacks are installed in this process."""


@contextlib.contextmanager
def installed(owner: object, passive: Callback | None, control: Callback | None) -> Iterator[None]:
    """Install ``passive`` and ``control`` for the duration of the ``with`` block.

    Parameters
    ----------
    owner : object
        The simulation the callbacks belong to (for the conflict message).
    passive, control : callable(model, data), ctypes function pointer, or None
        The mjcb_passive and mjcb_control callbacks.
    """
    global _owner
    with _lock:
        if _owner is not None:
            raise CallbackConflict(f"MuJoCo callbacks already installed by {_owner!r}; "
                                   f"finish that simulation before stepping {owner!r}")
        _owner = owner
        mujoco.set_mjcb_passive(passive)
        mujoco.set_mjcb_control(control)
    try:
        yield
    finally:
        with _lock:
            mujoco.set_mjcb_passive(None)
            mujoco.set_mjcb_control(None)
            _owner = None


def current_owner() -> object | None:
    """The simulation whose callbacks are installed, or None."""
    return _owner
