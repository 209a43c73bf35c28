"""Compiled (numba) twins of hot pure-Python code, with the pure-Python path as reference and fallback.

A few per-step functions of the control layer (the UKF step, the controller's inverse
tyre model, the onboard load and friction estimators' steps) have a numba-compiled form.
:func:`compile_kernel` builds one on first use (``@njit(cache=True)``: a later process
loads the machine code from numba's cache instead of compiling again) and returns None,
after one line on standard error, when numba is not installed or the compilation fails;
the caller then runs its pure-Python code, which stays the reference the tests compare
the compiled form with. numba is imported on first use (:class:`core.lazy.LazyModule`),
so importing the package does not pay for it.

The environment variable :data:`KERNEL_ENV` (``AEOTTS_KERNEL=python``) selects the
pure-Python paths everywhere, for comparisons and debugging.
"""

from __future__ import annotations

import os
import sys
from typing import Callable, Sequence

from aeotts_mj.core.errors import UserError
from aeotts_mj.core.lazy import LazyModule

__all__ = ["KERNEL_ENV", "KERNELS", "kernel_choice", "compile_kernel", "compiled_wanted", "numba"]

numba = LazyModule("numba")

KERNEL_ENV = "AEOTTS_KERNEL"
"""Environment variable that selects the implementation of every compiled kernel (the
plant's force laws, the UKF step, the controller's targets, the load and friction
estimators' steps): ``python`` (the pure-Python reference) or ``compiled`` (the default,
where numba is importable)."""

KERNELS = ("python", "compiled")
"""The values :data:`KERNEL_ENV` accepts."""


def kernel_choice(name: str | None = None) -> str:
    """The implementation asked for: ``name``, else ``$AEOTTS_KERNEL``, else ``compiled``.

    Parameters
    ----------
    name : {'python', 'compiled'}, optional
        An explicit choice (default None: the environment's).

    Raises
    ------
    UserError
        An unknown name (one line naming the variable and the choices).
    """
    name = name if name is not None else os.environ.get(KERNEL_ENV, "compiled")
    if name not in KERNELS:
        raise UserError(f"{KERNEL_ENV} must be one of {', '.join(KERNELS)}, got {name!r}")
    return name

_BUILT: dict[str, object] = {}
"""Kernels built in this process, by name; False for one that could not be built."""


def compiled_wanted() -> bool:
    """Whether the compiled code is asked for (:func:`kernel_choice` is ``compiled``)."""
    return kernel_choice() == "compiled"


def compile_kernel(name: str, fn: Callable, warmup: Sequence, jitable: Sequence[Callable] = ()):
    """``numba.njit(cache=True)(fn)``, compiled and called once on ``warmup``; None if that fails.

    Parameters
    ----------
    name : str
        What the kernel is, for the one line on standard error when it cannot be built
        (said once per process and name).
    fn : callable
        A module-level function written in numba's subset of Python (plain loops and
        floats, numpy arrays).
    warmup : sequence
        Arguments of a first call that compiles it (a harmless problem of the right types).
    jitable : sequence of callable
        Module-level plain-Python functions that ``fn`` calls: registered with
        ``numba.extending.register_jitable`` so that the compiled code calls their compiled
        form while Python callers keep the plain function.

    Returns
    -------
    numba dispatcher or None
    """
    if name not in _BUILT:
        try:
            for f in jitable:
                numba.extending.register_jitable(f)
            kernel = numba.njit(cache=True)(fn)
            kernel(*warmup)
            _BUILT[name] = kernel
        except Exception as exc:          # ImportError, or numba's own errors
            print(f"aeotts: the compiled {name} is not available ({type(exc).__name__}: {exc}); "
                  "running the pure-Python code", file=sys.stderr)
            _BUILT[name] = False
    return _BUILT[name] or None
