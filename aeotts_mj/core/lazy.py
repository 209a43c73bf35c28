"""A module imported on its first use: heavy third-party imports off the start-up path.

scikit-fuzzy (0.9 s to import) is needed only when a fuzzy controller is built, and
rerun (1.0 s) only when a recording is written or read; the modules that use them
import them at their top through :class:`LazyModule`, so that importing those modules,
and everything above them, stays cheap and the package's own imports stay at the top of
every file.
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["LazyModule"]


class LazyModule:
    """A stand-in for the module ``name`` that imports it on the first attribute access.

    Parameters
    ----------
    name : str
        The module's absolute name, for example ``"rerun.blueprint"``.

    Examples
    --------
    >>> json = LazyModule("json")
    >>> json.dumps([1])
    '[1]'
    """

    __slots__ = ("_name", "_module")

    def __init__(self, name: str):
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_module", None)

    def _load(self) -> ModuleType:
        if self._module is None:
            object.__setattr__(self, "_module", importlib.import_module(self._name))
        return self._module

    def __getattr__(self, attr: str):
        return getattr(self._load(), attr)

    def __setattr__(self, attr: str, value) -> None:   # patches the module itself (tests do)
        setattr(self._load(), attr, value)

    def __delattr__(self, attr: str) -> None:
        delattr(self._load(), attr)

    def __repr__(self) -> str:
        state = "imported" if self._module is not None else "not yet imported"
        return f"<LazyModule {self._name!r} ({state})>"
