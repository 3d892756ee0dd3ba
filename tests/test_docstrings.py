"""Every public parameter is documented (in the style of python-control's docstring checks).

For every function and class that ``hierstl`` or one of its subpackages exports (``__all__``),
and every public method a class defines in hierstl, each parameter of the signature must appear in the
numpydoc ``Parameters`` section of its docstring (parsed with :mod:`numpydoc.docscrape`; entries
such as ``lo, hi : float`` document both names, ``*args``/``**kwargs`` may be written with or
without their stars). A class documents its constructor in the class docstring; a dataclass
field may be documented under ``Attributes`` instead, as numpydoc does for fields. Parameters
named ``self``/``cls`` or starting with an underscore are not public; an enumeration's
signature is the enum machinery's, not its own.
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import inspect
import pkgutil
import warnings

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc, NumpyDocString

import hierstl


def _packages() -> list:
    out = [hierstl]
    for info in pkgutil.walk_packages(hierstl.__path__, "hierstl."):
        if info.ispkg:
            out.append(importlib.import_module(info.name))
    return out


def _documented(doc: NumpyDocString, section: str) -> set[str]:
    names: set[str] = set()
    for entry in doc[section]:
        for name in entry.name.split(","):
            name = name.strip()
            if name:
                names.update({name, name.lstrip("*")})
    return names


def _parse(obj) -> NumpyDocString:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpydoc warns about unknown sections
        if inspect.isclass(obj):
            return ClassDoc(obj, config={"show_class_members": False})
        return FunctionDoc(obj)


def _public_parameters(obj) -> list[str]:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):  # builtins, compiled functions without a signature
        return []
    return [name for name in sig.parameters
            if name not in ("self", "cls") and not name.startswith("_")]


def _targets() -> list[tuple[str, object]]:
    seen: set[int] = set()
    out: list[tuple[str, object]] = []
    for package in _packages():
        for name in getattr(package, "__all__", ()):
            obj = getattr(package, name, None)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)) or id(obj) in seen:
                continue
            if not getattr(obj, "__module__", "").startswith("hierstl"):
                continue
            seen.add(id(obj))
            qual = f"{obj.__module__}.{obj.__qualname__}"
            out.append((qual, obj))
            if inspect.isclass(obj):
                for attr, member in vars(obj).items():
                    if attr.startswith("_"):
                        continue
                    if isinstance(member, (staticmethod, classmethod)):
                        member = member.__func__
                    # only methods written in hierstl: matplotlib, e.g., generates a ``set``
                    # method on every Artist subclass (``Artist.__init_subclass__``)
                    if inspect.isfunction(member) and member.__module__.startswith("hierstl"):
                        out.append((f"{qual}.{attr}", member))
    return sorted(out, key=lambda t: t[0])


TARGETS = _targets()


@pytest.mark.parametrize("obj", [t[1] for t in TARGETS], ids=[t[0] for t in TARGETS])
def test_public_parameters_are_documented(obj):
    if inspect.isclass(obj) and issubclass(obj, enum.Enum):
        return  # members are listed, not constructed: the signature is the enum machinery's
    params = _public_parameters(obj)
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        params = [p for p in params if p not in ("args", "kwargs")]
    if not params:
        return
    name = f"{obj.__module__}.{obj.__qualname__}"
    assert inspect.getdoc(obj), f"{name} has parameters {params} but no docstring"
    doc = _parse(obj)
    documented = _documented(doc, "Parameters")
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        documented |= _documented(doc, "Attributes")
    missing = [p for p in params if p not in documented]
    assert not missing, f"{name}: parameters missing from its numpydoc Parameters: {missing}"


def test_the_check_sees_the_package():
    """The walk finds the subpackages and a known undocumented-parameter case fails."""
    names = {t[0] for t in TARGETS}
    assert "hierstl.sets.polytope.Polytope" in names
    assert "hierstl.milp.program.StlMilp" in names

    def f(a, b):
        """Summary.

        Parameters
        ----------
        a : int
            The first.
        """

    assert _documented(FunctionDoc(f), "Parameters") == {"a"}
