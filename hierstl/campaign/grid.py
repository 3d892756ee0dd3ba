"""Campaign grids: a TOML file → a list of jobs with stable keys.

A grid names a job kind (:mod:`hierstl.campaign.kinds`), the parameters every job shares and
the parameters swept over (their Cartesian product)::

    [campaign]
    kind = "stlpy"                 # a registered kind (or "package.module:function", see below)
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
annotations, else from the default's type; a kind may add its own check, run on one job per
swept value): an unknown table or key, a missing parameter, a value of the wrong type, an
empty sweep or a time limit that is not a finite number of seconds below 2**31 ms is a
:class:`GridError` naming the file, the table and the key.

Large grids
-----------
A grid is never expanded: :meth:`Campaign.iter_jobs` draws its jobs one at a time (a range
stays a ``range``), so reading a grid costs what its file costs, whatever the number of jobs.
A grid with more than ``max_jobs`` jobs (default :data:`DEFAULT_MAX_JOBS`) is refused before
anything starts; raise the limit (``--max-jobs``) for a large sweep on a real cluster.

Grids are code
--------------
A grid says which function every job calls, so it is as trusted as code: run only grids you
would run as a script. The registered kinds (:data:`~hierstl.campaign.kinds.JOB_KINDS`) are
hierstl's own; a kind named ``"package.module:function"`` imports that module and calls that
function, and is refused (before anything is imported, also by ``--dry-run``) unless the caller
allows it (``allow_imports=True``, ``--allow-imported-kinds``).
"""

from __future__ import annotations

import hashlib
import inspect
import json
import math
import tomllib
import types
import typing
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hierstl.errors import GridError
from hierstl.isolation import check_timeout

from .kinds import JOB_KINDS, JobKind, job_kind
from .table import RESERVED

__all__ = ["DEFAULT_MAX_JOBS", "DEFAULT_TIMEOUT", "Axis", "Campaign", "Job",
           "SweepBlock", "load_grid", "parse_grid"]

#: Seconds a job may run unless the grid says otherwise.
DEFAULT_TIMEOUT = 600.0
#: The most jobs a grid may have unless the caller raises the limit (``--max-jobs``): a typo in
#: a range (``stop = 10000000000``) is refused before anything starts.
DEFAULT_MAX_JOBS = 100_000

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
class Axis:
    """One swept key of a sweep block: its values, never expanded.

    Attributes
    ----------
    name : str
        The parameter.
    values : list or range
        The values (a ``range`` table stays a ``range``: a sweep over 10⁹ seeds costs nothing
        until its jobs are drawn); duplicates removed.
    as_float : bool
        Integers stand for floats (a float parameter swept by a range).
    """

    name: str
    values: Sequence[Any]
    as_float: bool = False
    _tokens: frozenset[str] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        tokens = frozenset() if isinstance(self.values, range) else frozenset(map(_token, self))
        object.__setattr__(self, "_tokens", tokens)  # a set: membership in O(1)

    def __len__(self) -> int:
        return len(self.values)

    def value(self, index: int) -> Any:
        """The ``index``-th value, as the job's parameter.

        Parameters
        ----------
        index : int
            Position in :attr:`values` (negative counts from the end).

        Returns
        -------
        bool, int, float or str
        """
        v = self.values[index]
        return float(v) if self.as_float else v

    def __iter__(self) -> Iterator[Any]:
        return (float(v) for v in self.values) if self.as_float else iter(self.values)

    def __contains__(self, value: Any) -> bool:
        if isinstance(self.values, range):
            if isinstance(value, bool):
                return False
            if self.as_float and isinstance(value, float) and value.is_integer():
                value = int(value)
            return isinstance(value, int) and value in self.values
        return _token(value) in self._tokens


def _product(axes: Sequence[Axis]) -> Iterator[tuple[Any, ...]]:
    if not axes:
        yield ()
        return
    for value in axes[0]:
        for rest in _product(axes[1:]):
            yield (value, *rest)


def _token(value: Any) -> str:
    """Canonical JSON of one value: ``1``, ``1.0`` and ``true`` are three values."""
    return json.dumps(value, allow_nan=True)


@dataclass(frozen=True)
class SweepBlock:
    """One ``[sweep]`` table: the Cartesian product of its axes with the fixed parameters.

    Attributes
    ----------
    fixed : dict
        The ``[fixed]`` parameters.
    axes : tuple of Axis
        The swept keys (the last one fastest).
    order : tuple of str
        The parameters in the kind's signature order (the job's column order).
    """

    fixed: dict[str, Any]
    axes: tuple[Axis, ...]
    order: tuple[str, ...]

    @property
    def size(self) -> int:
        """The number of value combinations (Python integers: no overflow)."""
        return math.prod(len(axis) for axis in self.axes)

    def params(self, combo: Sequence[Any]) -> dict[str, Any]:
        """The job's parameters for one combination of axis values.

        Parameters
        ----------
        combo : sequence
            One value per axis, in the order of :attr:`axes`.

        Returns
        -------
        dict
            Parameter name → value, in :attr:`order`.
        """
        values = {**self.fixed, **{a.name: v for a, v in zip(self.axes, combo, strict=True)}}
        return {k: values[k] for k in self.order}

    def combos(self) -> Iterator[tuple[Any, ...]]:
        """The combinations in grid order, drawn one at a time (unlike ``itertools.product``,
        which holds every axis in memory)."""
        return _product(self.axes)

    def contains(self, params: Mapping[str, Any]) -> bool:
        """Whether a job with these parameters is one of this block's (without drawing them).

        Parameters
        ----------
        params : Mapping
            A job's parameters.

        Returns
        -------
        bool
        """
        if set(params) != set(self.order):
            return False
        if any(_token(params[k]) != _token(v) for k, v in self.fixed.items()):
            return False
        return all(params[a.name] in a for a in self.axes)


@dataclass(frozen=True)
class Campaign:
    """A parsed grid; its jobs are drawn lazily (:meth:`iter_jobs`), never all held at once.

    Attributes
    ----------
    name : str
        ``[campaign] name`` or the file's stem.
    kind : str
        The job kind of every job.
    blocks : tuple of SweepBlock
        The sweep blocks (one product each).
    timeout : float
        Seconds a job may run before it is killed and recorded as ``timeout``.
    out : pathlib.Path or None
        The table the grid asks for (relative paths are relative to the working directory).
    """

    name: str
    kind: str
    blocks: tuple[SweepBlock, ...]
    timeout: float = DEFAULT_TIMEOUT
    out: Path | None = None

    def iter_jobs(self) -> Iterator[Job]:
        """The jobs in grid order (first sweep block first, last swept key fastest), each
        once: a job of a later block that an earlier block already has is skipped.

        Yields
        ------
        Job
        """
        for index, block in enumerate(self.blocks):
            earlier = self.blocks[:index]
            for combo in block.combos():
                params = block.params(combo)
                if not any(b.contains(params) for b in earlier):
                    yield Job(self.kind, params)

    @property
    def size_bound(self) -> int:
        """The number of jobs counting those shared by several blocks once per block (the
        size that ``max_jobs`` limits; computed without drawing a job)."""
        return sum(block.size for block in self.blocks)

    @property
    def n_jobs(self) -> int:
        """The number of distinct jobs (counted by drawing them, without keeping them)."""
        if len(self.blocks) == 1:
            return self.blocks[0].size
        return sum(1 for _ in self.iter_jobs())

    @property
    def jobs(self) -> tuple[Job, ...]:
        """Every job, in memory (for small grids; a campaign itself draws them lazily)."""
        return tuple(self.iter_jobs())


def load_grid(path: str | Path, *, max_jobs: int = DEFAULT_MAX_JOBS,
              allow_imports: bool = False) -> Campaign:
    """Read a grid file.

    A grid is as trusted as code: it names the function each job calls. Only hierstl's own
    kinds run unless ``allow_imports`` is set.

    Parameters
    ----------
    path : str or pathlib.Path
        A TOML file (module docstring).
    max_jobs, allow_imports
        As for :func:`parse_grid`, which reads the file's text.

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
    return parse_grid(text, source=str(path), name=path.stem, max_jobs=max_jobs,
                      allow_imports=allow_imports)


def parse_grid(text: str | Mapping[str, Any], source: str = "<grid>",
               name: str = "campaign", *, max_jobs: int = DEFAULT_MAX_JOBS,
               allow_imports: bool = False) -> Campaign:
    """Turn a grid (TOML text or the mapping it parses to) into a :class:`Campaign`.

    The jobs are not expanded: every value is checked against the kind's signature, the
    kind's own check runs on one job per swept value (each value with the other keys at their
    first), and the number of jobs is computed, not counted.

    Parameters
    ----------
    text : str or Mapping
        TOML text, or an already parsed mapping.
    source : str
        What to call the grid in error messages (a file name).
    name : str
        Campaign name unless ``[campaign] name`` gives one.
    max_jobs : int
        Refuse a grid with more jobs than this (default :data:`DEFAULT_MAX_JOBS`).
    allow_imports : bool
        Accept a kind named ``"package.module:function"``; without it such a grid is refused
        before the module is imported.

    Returns
    -------
    Campaign

    Raises
    ------
    GridError
        Invalid TOML, an unknown table or key, an unknown kind, an import-path kind without
        ``allow_imports``, a kind that is not a function, a parameter the kind does not take or
        is missing, a value of the wrong type, a sweep that is not a non-empty list or range, a
        key both fixed and swept, a timeout that is not a finite number of seconds in
        (0, :data:`hierstl.isolation.MAX_TIMEOUT`], or more jobs than ``max_jobs``.
    """
    data = _toml(text, source)
    kind_name, timeout, out, title = _header(data, source, name)
    kind, signature, open_ended = _resolve_kind(kind_name, source, allow_imports)
    checker = _ParameterChecker(kind, signature, open_ended, source)
    fixed = {key: checker.value("[fixed]", key, value)
             for key, value in _table(data, "fixed", source).items()}
    raw = data.get("sweep", {})
    tables = raw if isinstance(raw, list) else [raw]
    if not all(isinstance(b, Mapping) for b in tables):
        raise GridError(f"{source}: 'sweep' must be a table [sweep] or an array of tables "
                        "[[sweep]]")
    blocks = []
    for index, table in enumerate(tables):
        where = "[sweep]" if len(tables) == 1 else f"[[sweep]] #{index + 1}"
        blocks.append(_block(table, fixed, checker, where))
    campaign = Campaign(title, kind.name, tuple(blocks), timeout,
                        Path(out) if out is not None else None)
    if campaign.size_bound > max_jobs:
        raise GridError(f"{source}: the grid has {campaign.size_bound} jobs, more than the "
                        f"limit of {max_jobs} (max_jobs; raise it with --max-jobs)")
    for block, where in zip(blocks, _block_names(len(blocks)), strict=True):
        _check_representatives(kind, block, f"{source}: {where}")
    return campaign


def _block_names(n: int) -> list[str]:
    return ["[sweep]"] if n == 1 else [f"[[sweep]] #{i + 1}" for i in range(n)]


def _toml(text: str | Mapping[str, Any], source: str) -> Mapping[str, Any]:
    if not isinstance(text, str):
        data = text
    else:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise GridError(f"{source}: invalid TOML: {exc}") from None
    for key in data:
        if key not in _TOP_LEVEL:
            raise GridError(f"{source}: unknown table or key {key!r} at the top level "
                            f"(expected {', '.join(_TOP_LEVEL)})")
    return data


def _header(data: Mapping[str, Any], source: str,
            name: str) -> tuple[str, float, str | None, str]:
    """(kind name, timeout, out, title) from ``[campaign]``."""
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
        timeout = check_timeout(header.get("timeout", DEFAULT_TIMEOUT), "timeout")
    except ValueError as exc:
        raise GridError(f"{source}: [campaign] timeout: {exc}") from None
    out = header.get("out")
    if out is not None and not isinstance(out, str):
        raise GridError(f"{source}: [campaign] out: expected a file name, got {out!r}")
    title = header.get("name", name)
    if not isinstance(title, str):
        raise GridError(f"{source}: [campaign] name: expected a string, got {title!r}")
    return kind_name, timeout, out, title


def _resolve_kind(kind_name: str, source: str,
                  allow_imports: bool) -> tuple[JobKind, dict[str, inspect.Parameter], bool]:
    """The kind, its parameters and whether it takes ``**options``; refused unless it is a
    registered kind or imports are allowed, and unless it is a function."""
    if kind_name not in JOB_KINDS and ":" in kind_name and not allow_imports:
        raise GridError(f"{source}: [campaign] kind: {kind_name!r} names a function to import "
                        "and call; a grid is as trusted as code, so only hierstl's kinds "
                        f"({', '.join(sorted(JOB_KINDS))}) run unless you allow imported kinds "
                        "(--allow-imported-kinds, or allow_imports=True)")
    try:
        kind = job_kind(kind_name)
        function = kind.function()
        if not callable(function):
            raise TypeError(f"the job kind {kind_name!r} is a {type(function).__name__}, not "
                            "a function")
        return kind, kind.parameters(), kind.accepts_any_keyword()
    except (KeyError, ImportError) as exc:
        raise GridError(f"{source}: [campaign] kind: {exc.args[0]}") from None
    except (TypeError, ValueError) as exc:  # not callable, or no signature to read
        raise GridError(f"{source}: [campaign] kind: {exc}") from None


def _block(table: Mapping[str, Any], fixed: dict[str, Any], checker: _ParameterChecker,
           where: str) -> SweepBlock:
    """One sweep block, checked key by key (its values are never expanded)."""
    source, signature, kind = checker.source, checker.signature, checker.kind
    axes = []
    for key, values in table.items():
        if key in fixed:
            raise GridError(f"{source}: {where} key {key!r} is also in [fixed]; give it "
                            "in one of them")
        axes.append(_axis(where, key, values, checker))
    given = set(fixed) | {a.name for a in axes}
    for pname, p in signature.items():
        if p.default is inspect.Parameter.empty and pname not in given:
            raise GridError(f"{source}: {where}: the kind {kind.name!r} needs the parameter "
                            f"{pname!r} (in [fixed] or [sweep])")
    order = [k for k in signature if k in given] + [k for k in given if k not in signature]
    return SweepBlock(dict(fixed), tuple(axes), tuple(order))


def _axis(where: str, key: str, values: Any, checker: _ParameterChecker) -> Axis:
    """A swept key: a list (each value checked, duplicates dropped) or a range (its first
    value checked: they are all integers)."""
    values = _values(where, key, values, checker.source)
    if isinstance(values, range):
        first = checker.value(where, key, values[0])
        checker.value(where, key, values[-1])
        return Axis(key, values, as_float=isinstance(first, float))
    checked: dict[str, Any] = {}
    for v in values:
        v = checker.value(where, key, v)
        checked.setdefault(_token(v), v)
    return Axis(key, list(checked.values()))


def _check_representatives(kind: JobKind, block: SweepBlock, where: str) -> None:
    """The kind's own check on one job per swept value (the others at their first value):
    what a value alone makes impossible is refused before anything runs."""
    if not kind.check:
        return
    first = [axis.value(0) for axis in block.axes]
    combos = [tuple(first)]
    for i, axis in enumerate(block.axes):
        indices = (range(len(axis)) if not isinstance(axis.values, range)
                   else (0, len(axis) - 1))
        for j in indices:
            combo = list(first)
            combo[i] = axis.value(j)
            combos.append(tuple(combo))
    for representative in dict.fromkeys(combos):
        try:
            kind.check_job(block.params(representative))
        except (ValueError, TypeError, ImportError) as exc:
            raise GridError(f"{where}: {exc}") from None


def _table(data: Mapping[str, Any], key: str, source: str) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise GridError(f"{source}: {key!r} must be a table [{key}], got {value!r}")
    return value


def _values(where: str, key: str, values: Any, source: str) -> list[Any] | range:
    """The values a sweep key takes: a non-empty list, or a range table {start, stop, step}
    (kept a ``range``)."""
    if isinstance(values, Mapping):
        unknown = set(values) - {"start", "stop", "step"}
        if unknown or "stop" not in values:
            raise GridError(f"{source}: {where} {key}: a range is {{start, stop[, step]}} "
                            f"(integers), got keys {sorted(values)}")
        parts = [values.get("start", 0), values["stop"], values.get("step", 1)]
        if not all(isinstance(x, int) and not isinstance(x, bool) for x in parts) or parts[2] == 0:
            raise GridError(f"{source}: {where} {key}: a range needs integer start, stop and a "
                            f"non-zero step, got {dict(values)}")
        values = range(*parts)
    elif not isinstance(values, list):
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
        if key in RESERVED:
            raise GridError(f"{self.source}: {where} key {key!r}: a parameter may not be "
                            "called like a column the campaign writes itself "
                            f"({', '.join(RESERVED)})")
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
