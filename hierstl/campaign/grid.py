"""Campaign grids: a TOML file → a list of jobs with stable keys.

A grid names a job kind (:mod:`hierstl.campaign.kinds`), the parameters every job shares and
the parameters swept over (their Cartesian product)::

    [campaign]
    kind = "stlpy"                 # a registered kind or "package.module:function"
    timeout = 300                  # seconds per job (default 600); the job is killed after
    out = "random_multitarget.parquet"   # default table (the CLI's --out overrides it)

    [fixed]                        # shared by every job
    scenario = "RandomMultitarget"
    n_runs = 100
    w_bar = 0.01

    [sweep]                        # the Cartesian product of these lists
    backend = ["ttlt", "milp", "gradient"]
    seed = { start = 0, stop = 200 }     # range(start, stop[, step])

``[[sweep]]`` (an array of tables) gives a union of products, e.g. the direct backend on a
few seeds only. A job is identified by its *key*: a hash of the kind and the parameters
(canonical JSON; integers given for a float parameter count as floats), so the same job has
the same key whatever the order of the file, and a restarted campaign recognises the jobs it
has done.

Every key is checked against the kind's signature before anything runs (types from its
annotations, else from the default's type; a kind may add its own check): an unknown table or
key, a missing parameter, a value of the wrong type or an empty sweep is a :class:`GridError`
naming the file, the table and the key.
"""

from __future__ import annotations

import hashlib
import inspect
import itertools
import json
import tomllib
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hierstl.errors import GridError

from .kinds import JobKind, job_kind

__all__ = ["DEFAULT_TIMEOUT", "Campaign", "GridError", "Job", "load_grid", "parse_grid"]

#: Seconds a job may run unless the grid says otherwise.
DEFAULT_TIMEOUT = 600.0

_TOP_LEVEL = ("campaign", "fixed", "sweep")
_CAMPAIGN_KEYS = ("kind", "timeout", "out", "name")



@dataclass(frozen=True)
class Job:
    """One job: a kind name and its parameters.

    Attributes
    ----------
    kind : str
        Name of the job kind (:func:`hierstl.campaign.kinds.job_kind`).
    params : dict
        Parameter name → number, string or boolean, in the kind's signature order.
    """

    kind: str
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def key(self) -> str:
        """Stable identifier: 16 hex digits of SHA-256 over the canonical JSON of the job."""
        text = json.dumps({"kind": self.kind, "params": self.params}, sort_keys=True,
                          separators=(",", ":"), allow_nan=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def label(self) -> str:
        """``kind a=1 b=x`` for progress lines."""
        return " ".join([self.kind, *(f"{k}={v}" for k, v in self.params.items())])


@dataclass(frozen=True)
class Campaign:
    """A parsed grid.

    Attributes
    ----------
    name : str
        ``[campaign] name`` or the file's stem.
    kind : str
        The job kind of every job.
    jobs : tuple of Job
        In grid order (first sweep block first, last swept key fastest), without duplicates.
    timeout : float
        Seconds a job may run before it is killed and recorded as ``timeout``.
    out : pathlib.Path or None
        The table the grid asks for (relative paths are relative to the working directory).
    """

    name: str
    kind: str
    jobs: tuple[Job, ...]
    timeout: float = DEFAULT_TIMEOUT
    out: Path | None = None


def load_grid(path: str | Path) -> Campaign:
    """Read a grid file.

    Parameters
    ----------
    path : str or pathlib.Path
        A TOML file (module docstring).

    Returns
    -------
    Campaign

    Raises
    ------
    GridError
        The file is missing, is not valid TOML (the message has the line and column), or its
        content is refused (see :func:`parse_grid`).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise GridError(f"{path}: cannot read the grid ({exc.strerror or exc})") from None
    return parse_grid(text, source=str(path), name=path.stem)


def parse_grid(text: str | Mapping[str, Any], source: str = "<grid>",
               name: str = "campaign") -> Campaign:
    """Turn a grid (TOML text or the mapping it parses to) into a :class:`Campaign`.

    Parameters
    ----------
    text : str or Mapping
        TOML text, or an already parsed mapping.
    source : str
        What to call the grid in error messages (a file name).
    name : str
        Campaign name unless ``[campaign] name`` gives one.

    Returns
    -------
    Campaign

    Raises
    ------
    GridError
        Invalid TOML, an unknown table or key, an unknown kind, a parameter the kind does not
        take or is missing, a value of the wrong type, a sweep that is not a non-empty list or
        range, or a key both fixed and swept.
    """
    if isinstance(text, str):
        try:
            data: Mapping[str, Any] = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise GridError(f"{source}: invalid TOML: {exc}") from None
    else:
        data = text
    for key in data:
        if key not in _TOP_LEVEL:
            raise GridError(f"{source}: unknown table or key {key!r} at the top level "
                            f"(expected {', '.join(_TOP_LEVEL)})")
    header = _table(data, "campaign", source)
    for key in header:
        if key not in _CAMPAIGN_KEYS:
            raise GridError(f"{source}: [campaign] unknown key {key!r} "
                            f"(expected {', '.join(_CAMPAIGN_KEYS)})")
    if "kind" not in header:
        raise GridError(f"{source}: [campaign] key 'kind' is missing (the job kind)")
    kind_name = header["kind"]
    if not isinstance(kind_name, str):
        raise GridError(f"{source}: [campaign] kind: expected a string, got {kind_name!r}")
    try:
        kind = job_kind(kind_name)
        signature = kind.parameters()
        open_ended = kind.accepts_any_keyword()
    except (KeyError, ImportError) as exc:
        raise GridError(f"{source}: [campaign] kind: {exc.args[0]}") from None
    timeout = header.get("timeout", DEFAULT_TIMEOUT)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not timeout > 0:
        raise GridError(f"{source}: [campaign] timeout: expected a number of seconds > 0, "
                        f"got {timeout!r}")
    out = header.get("out")
    if out is not None and not isinstance(out, str):
        raise GridError(f"{source}: [campaign] out: expected a file name, got {out!r}")
    title = header.get("name", name)
    if not isinstance(title, str):
        raise GridError(f"{source}: [campaign] name: expected a string, got {title!r}")

    fixed = dict(_table(data, "fixed", source))
    raw_sweep = data.get("sweep", {})
    blocks = raw_sweep if isinstance(raw_sweep, list) else [raw_sweep]
    if not all(isinstance(b, Mapping) for b in blocks):
        raise GridError(f"{source}: 'sweep' must be a table [sweep] or an array of tables "
                        "[[sweep]]")
    checker = _ParameterChecker(kind, signature, open_ended, source)
    for key, value in fixed.items():
        fixed[key] = checker.value("[fixed]", key, value)
    jobs: dict[str, Job] = {}
    for index, block in enumerate(blocks):
        where = "[sweep]" if len(blocks) == 1 else f"[[sweep]] #{index + 1}"
        axes: dict[str, list[Any]] = {}
        for key, values in block.items():
            if key in fixed:
                raise GridError(f"{source}: {where} key {key!r} is also in [fixed]; give it "
                                "in one of them")
            axes[key] = [checker.value(where, key, v) for v in _values(where, key, values,
                                                                       source)]
        given = set(fixed) | set(axes)
        for pname, p in signature.items():
            if p.default is inspect.Parameter.empty and pname not in given:
                raise GridError(f"{source}: {where}: the kind {kind.name!r} needs the parameter "
                                f"{pname!r} (in [fixed] or [sweep])")
        order = [k for k in signature if k in given] + [k for k in given if k not in signature]
        for combo in itertools.product(*axes.values()):
            values = {**fixed, **dict(zip(axes, combo, strict=True))}
            job = Job(kind.name, {k: values[k] for k in order})
            if job.key not in jobs:
                try:
                    kind.check_job(job.params)
                except (ValueError, TypeError, ImportError) as exc:
                    raise GridError(f"{source}: {where}: {exc}") from None
            jobs.setdefault(job.key, job)
    if not jobs:
        raise GridError(f"{source}: the grid has no jobs")
    out_path = Path(out) if out is not None else None
    return Campaign(title, kind.name, tuple(jobs.values()), float(timeout), out_path)


def _table(data: Mapping[str, Any], key: str, source: str) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise GridError(f"{source}: {key!r} must be a table [{key}], got {value!r}")
    return value


def _values(where: str, key: str, values: Any, source: str) -> list[Any]:
    """The values a sweep key takes: a non-empty list, or a range table {start, stop, step}."""
    if isinstance(values, Mapping):
        unknown = set(values) - {"start", "stop", "step"}
        if unknown or "stop" not in values:
            raise GridError(f"{source}: {where} {key}: a range is {{start, stop[, step]}} "
                            f"(integers), got keys {sorted(values)}")
        parts = [values.get("start", 0), values["stop"], values.get("step", 1)]
        if not all(isinstance(x, int) and not isinstance(x, bool) for x in parts) or parts[2] == 0:
            raise GridError(f"{source}: {where} {key}: a range needs integer start, stop and a "
                            f"non-zero step, got {dict(values)}")
        values = list(range(*parts))
    if not isinstance(values, list):
        raise GridError(f"{source}: {where} {key}: expected a list of values or a range table "
                        f"{{start, stop[, step]}}, got {values!r} (put a single value in "
                        "[fixed])")
    if not values:
        raise GridError(f"{source}: {where} {key}: the list of values is empty")
    return values


class _ParameterChecker:
    """Checks one grid value against the kind's signature (names, annotated types)."""

    def __init__(self, kind: JobKind, signature: dict[str, inspect.Parameter],
                 open_ended: bool, source: str) -> None:
        self.kind, self.signature, self.open_ended, self.source = (kind, signature, open_ended,
                                                                   source)
        self.hints = kind.type_hints()

    def value(self, where: str, key: str, value: Any) -> Any:
        if key not in self.signature and not self.open_ended:
            raise GridError(f"{self.source}: {where} unknown key {key!r}: not a parameter of "
                            f"the job kind {self.kind.name!r} (its parameters: "
                            f"{', '.join(self.signature) or 'none'})")
        _check_scalar(self.source, where, key, value)
        hint = self.hints.get(key)
        default = self.signature[key].default if key in self.signature else None
        if hint is None and type(default) in (bool, int, float, str):
            hint = type(default)  # unannotated: the default's type
        if typing.get_origin(hint) is typing.Literal:
            choices = typing.get_args(hint)
            if value not in choices or isinstance(value, bool) != any(
                    isinstance(c, bool) for c in choices):
                raise GridError(f"{self.source}: {where} {key}: expected one of "
                                f"{', '.join(map(repr, choices))}, got {value!r}")
            return value
        expected = _scalar_types(hint)
        if expected is None:
            return value
        if float in expected and isinstance(value, int) and not isinstance(value, bool):
            return float(value)  # 0 and 0.0 are the same job
        if isinstance(value, bool) and bool not in expected:
            ok = False
        else:
            ok = isinstance(value, tuple(t for t in expected if t is not type(None))) or (
                value is None and type(None) in expected)
        if not ok:
            names = " or ".join(sorted(t.__name__ for t in expected))
            raise GridError(f"{self.source}: {where} {key}: expected {names}, got {value!r}")
        return value


def _check_scalar(source: str, where: str, key: str, value: Any) -> None:
    if not isinstance(value, (bool, int, float, str)):
        raise GridError(f"{source}: {where} {key}: a parameter is a number, string or boolean "
                        f"(one column of the table), got {value!r}")


def _scalar_types(annotation: Any) -> tuple[type, ...] | None:
    """The scalar types an annotation allows (None: not checked)."""
    if annotation in (bool, int, float, str):
        return (annotation,)
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(annotation)
        if all(a in (bool, int, float, str, type(None)) for a in args):
            return tuple(args)
    return None
