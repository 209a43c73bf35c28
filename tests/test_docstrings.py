"""The public API is documented (issue 17, part B.5), in the manner of python-control's
docstring test.

Every module of ``aeotts_mj`` names its public API in ``__all__``. For every function and
class in it that the module defines, and every public method of those classes:

* there is a docstring;
* every argument of the signature is described in the numpydoc ``Parameters`` (or
  ``Other Parameters``) section, parsed with numpydoc's own parser; a class documents its
  constructor's arguments in the class docstring (numpydoc's convention);
* every name the ``Parameters`` section describes is an argument (no stale entries).

The fields of a parameter dataclass (``core/params.py``) are documented by the metadata
every field carries (unit, source, description), which ``aeotts info`` and the docs
print; a dataclass whose fields have none describes them in the class docstring, under
Parameters or Attributes (numpydoc's section for a class's attributes, which a
dataclass's fields are as well as its constructor's arguments).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import typing
from pathlib import Path

import pytest
from numpydoc.docscrape import NumpyDocString

PKG = Path(__file__).resolve().parents[1] / "aeotts_mj"
MODULES = sorted(
    ".".join(p.relative_to(PKG.parent).with_suffix("").parts)
    for p in PKG.rglob("*.py") if p.name not in ("__init__.py", "__main__.py"))


def _documented(doc: str | None, sections: tuple[str, ...] = ("Parameters", "Other Parameters")) -> set[str]:
    """The argument names a numpydoc docstring's Parameters sections describe."""
    if not doc:
        return set()
    parsed = NumpyDocString(inspect.cleandoc(doc))
    names: set[str] = set()
    for section in sections:
        for p in parsed[section]:
            for n in p.name.split(","):
                n = n.strip().lstrip("*")
                if n:
                    names.add(n)
    return names


def _arguments(fn) -> list[str]:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return []
    return [n for n, p in sig.parameters.items() if n not in ("self", "cls")]


def _field_documented(cls) -> set[str]:
    """The fields of a dataclass that carry metadata or that its docstring's Attributes
    section describes: a dataclass's constructor arguments are its fields, and numpydoc
    documents a class's attributes under Attributes, so either section covers them."""
    if not dataclasses.is_dataclass(cls):
        return set()
    described = _documented(cls.__doc__, ("Attributes",))
    return {f.name for f in dataclasses.fields(cls) if f.metadata or f.name in described}


def _is_protocol_placeholder(init) -> bool:
    """Whether ``init`` is the ``__init__`` that ``typing.Protocol`` puts on a protocol class
    that defines none (``(*args, **kwargs)``, raising on instantiation), not a constructor."""
    return getattr(init, "__module__", None) == "typing"


def _problems(module: str) -> list[str]:
    mod = importlib.import_module(module)
    if not hasattr(mod, "__all__"):
        return [f"{module} has no __all__"]
    out = []
    for name in mod.__all__:
        if not hasattr(mod, name):
            out.append(f"{module}.__all__ names {name!r}, which does not exist")
            continue
        obj = getattr(mod, name)
        if not (inspect.isfunction(obj) or inspect.isclass(obj)) or getattr(obj, "__module__", None) != module:
            continue
        where = f"{module}.{name}"
        if not inspect.getdoc(obj) or obj.__doc__ is None:
            out.append(f"{where}: no docstring")
            continue
        if inspect.isfunction(obj):
            args, doc = _arguments(obj), _documented(obj.__doc__)
        else:
            init = obj.__dict__.get("__init__")
            if init is not None and _is_protocol_placeholder(init):
                init = None       # a Protocol is not constructed: typing's stand-in, no arguments of ours
            if init is None and dataclasses.is_dataclass(obj):
                init = obj.__init__
            args = _arguments(init) if init is not None else []
            doc = _documented(obj.__doc__) | _field_documented(obj)
            if init is not None and init.__doc__ and not dataclasses.is_dataclass(obj):
                doc |= _documented(init.__doc__)
        missing = [a for a in args if a not in doc]
        if missing:
            out.append(f"{where}: arguments not in its Parameters section: {', '.join(missing)}")
        stale = sorted(doc - set(args) - _field_documented(obj)) if inspect.isfunction(obj) else []
        if stale and args:
            out.append(f"{where}: Parameters describes no such argument: {', '.join(stale)}")
        if inspect.isclass(obj):
            for mname, meth in vars(obj).items():
                if mname.startswith("_") or not inspect.isfunction(meth):
                    continue
                mwhere = f"{where}.{mname}"
                margs = _arguments(meth)
                if meth.__doc__ is None:
                    out.append(f"{mwhere}: no docstring")
                    continue
                mdoc = _documented(meth.__doc__)
                missing = [a for a in margs if a not in mdoc]
                if missing:
                    out.append(f"{mwhere}: arguments not in its Parameters section: {', '.join(missing)}")
    return out


@pytest.mark.parametrize("module", MODULES)
def test_every_public_argument_is_documented(module):
    problems = _problems(module)
    assert not problems, "\n".join(problems)


def test_the_checker_sees_a_missing_argument():
    # the check is only as good as the parser: a docstring that forgets an argument fails
    def f(a, b):
        """Add.

        Parameters
        ----------
        a : float
            First [m].
        """
    assert _documented(f.__doc__) == {"a"} and _arguments(f) == ["a", "b"]
    def g(t, t_onset):
        """Parameters
        ----------
        t, t_onset : float
            Times [s].
        """
    assert _documented(g.__doc__) == {"t", "t_onset"}

    @dataclasses.dataclass
    class D:
        """A pair.

        Attributes
        ----------
        a : float
            First [m].
        """
        a: float
        b: float
    # a field the Attributes section leaves out is still missing
    assert _field_documented(D) == {"a"}

    # a protocol without an __init__ of its own gets typing's stand-in (skipped), while one
    # that defines __init__ keeps it (checked)
    class P(typing.Protocol):
        def m(self) -> None: ...

    class Q(typing.Protocol):
        def __init__(self, a: float) -> None: ...
    assert _is_protocol_placeholder(P.__dict__["__init__"])
    assert not _is_protocol_placeholder(Q.__dict__["__init__"])
