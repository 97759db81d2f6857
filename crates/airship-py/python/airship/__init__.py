"""airship: simulate, control and certify multi-rotor airships under uncertainty.

The Python front of the Rust toolkit: the same scenarios, flights and studies as the
``airship`` command line, with results as NumPy arrays (and pandas / xarray objects when
those are installed). Nothing is computed here twice: every number comes from the Rust
library crates.

    >>> import airship
    >>> f = airship.simulate("paper_nominal")
    >>> f.position_m[-1]                      # final position in G (the inertial frame, z up), m
    >>> s = airship.uq("paper_uq", samples=64, seed=1)
    >>> s.mean()[:, s.variables.index("z_m")]  # mean altitude coordinate over time

Scenarios are built-in names (``airship.builtins()``), paths to JSON files, or dicts
(``airship.scenario(name)`` gives one to edit). Any field can be overridden by JSON Pointer:

    >>> airship.simulate("paper_nominal", **{"/plant/empty_mass_kg": 11.3})
    >>> [airship.simulate("paper_nominal", overrides={"/plant/empty_mass_kg": m}) for m in (10.8, 11.0)]
"""

from __future__ import annotations

import json as _json
import numbers as _numbers
import sys as _sys
from typing import Any, Callable, Dict, Iterable, Mapping, Optional, Sequence, Union

from . import _airship
from ._airship import Flight, ScenarioError, StudyResults

__all__ = [
    "Flight",
    "ScenarioError",
    "Study",
    "builtins",
    "scenario",
    "simulate",
    "uq",
    "validate",
]
__version__ = _airship.__version__

ScenarioLike = Union[str, Mapping[str, Any]]

_U64_MAX = 2**64 - 1


def _whole(name: str, value: Any, most: int = _U64_MAX) -> int:
    """``value`` as a whole number in ``0..=most``, or an error naming the argument (instead of
    the extension's OverflowError, which names none)."""
    if isinstance(value, bool) or not isinstance(value, _numbers.Integral):
        raise TypeError(f"{name}: a whole number, not {type(value).__name__} {value!r}")
    v = int(value)
    if not 0 <= v <= most:
        raise ValueError(f"{name} = {v}: out of range: a whole number in 0..={most}")
    return v


def builtins() -> list:
    """The names of the built-in scenarios (``airship list`` on the command line)."""
    return list(_airship.list_builtins())


def _overrides(overrides: Optional[Mapping[str, Any]], kw: Mapping[str, Any]) -> list:
    merged: Dict[str, Any] = {}
    if overrides:
        merged.update(overrides)
    for k, v in kw.items():
        if not k.startswith("/"):
            raise TypeError(
                f"unexpected keyword argument {k!r}: overrides are JSON Pointers "
                f"such as '/plant/empty_mass_kg' (pass them as **{{'/plant/...': value}} or overrides=)"
            )
        merged[k] = v
    return [(p, _json_text(p, v)) for p, v in merged.items()]


def _json_text(where: str, v: Any) -> str:
    """``v`` as JSON text; a value JSON cannot hold (NaN, an infinity, an object) is a
    :class:`ScenarioError` naming ``where`` (json's own message names neither)."""
    try:
        return _json.dumps(v, allow_nan=False)
    except (ValueError, TypeError) as e:
        allowed = "a JSON value: a finite number, a string, a bool, None, a list or a dict"
        shown = repr(v) if len(repr(v)) <= 80 else repr(v)[:77] + "..."
        err = ScenarioError(f"{where} = {shown}: out of range: {allowed} ({e})")
        err.file, err.field, err.value, err.allowed, err.line, err.column = None, where, shown, allowed, None, None
        raise err from None


def _source(scn: ScenarioLike) -> dict:
    """Keyword arguments naming the scenario for the extension module."""
    if isinstance(scn, str):
        return {"source": scn}
    if isinstance(scn, Mapping):
        return {"text": _json_text("<dict>", scn), "file": "<dict>"}
    raise TypeError(f"a scenario is a built-in's name, a path or a dict, not {type(scn).__name__}")


def scenario(name_or_path: str, overrides: Optional[Mapping[str, Any]] = None, **kw: Any) -> dict:
    """The scenario ``name_or_path`` (a built-in's name or a JSON file) as a dict.

    Every field is present (defaults filled in), so any of them can be edited and the dict
    passed to :func:`simulate`, :func:`uq` or :func:`validate`. Raises :class:`ScenarioError`
    (with the file, the field and the allowed range) if the scenario is not valid.
    """
    text, _file = _airship.load(name_or_path, _overrides(overrides, kw))
    return _json.loads(text)


def validate(scn: ScenarioLike, overrides: Optional[Mapping[str, Any]] = None, **kw: Any) -> dict:
    """Checks a scenario (dict, name or path) as ``airship validate`` does.

    Returns the scenario as a dict with every field present. Raises :class:`ScenarioError`,
    whose message is the command line's (the field, or JSON Pointer, the value and the allowed
    range) and whose attributes ``file``, ``field``, ``value``, ``allowed``, ``line`` and
    ``column`` hold the parts.
    """
    ov = _overrides(overrides, kw)
    if isinstance(scn, str):
        text, _file = _airship.load(scn, ov)
        return _json.loads(text)
    src = _source(scn)
    return _json.loads(_airship.validate(src["text"], src["file"], ov))


def simulate(scn: ScenarioLike, overrides: Optional[Mapping[str, Any]] = None, **kw: Any) -> Flight:
    """Flies a scenario once, exactly as ``airship simulate`` does (the same bits).

    ``scn`` is a built-in's name, a path or a dict; ``overrides`` (or keyword arguments whose
    names are JSON Pointers) set fields first, e.g. ``simulate("paper_nominal",
    **{"/plant/empty_mass_kg": 11.3})``.

    The :class:`Flight` holds every ``timeseries.csv`` column as NumPy arrays
    (``t_s`` (n,), ``position_m`` (n, 3), ``attitude_rad``, ``thrust_cmd_n``,
    ``rotor_speeds_rad_s`` (n, 6), ...), ``summary`` (the ``summary.json`` dict),
    ``requirements`` (each requirement's value, margin and verdict), ``passed``, and
    ``to_pandas()``. The GIL is released while it flies.
    """
    return _airship.simulate(**_source(scn), overrides=_overrides(overrides, kw))


class Study:
    """The results of :func:`uq`: per-time statistics and per-realization samples.

    Arrays have shape (n_t, n_vars): ``times_s`` gives the rows, ``variables`` the columns.
    Methods take ``controller=`` (default: the scenario's driver; ``controllers`` lists those
    of ``uq.compare``).
    """

    def __init__(self, results: StudyResults):
        self._r = results

    # plain attributes
    times_s = property(lambda self: self._r.times_s, doc="Output times, s (n_t,).")
    variables = property(lambda self: list(self._r.variables), doc="The statistics' variables, in column order.")
    controllers = property(lambda self: list(self._r.controllers), doc="The controllers compared.")
    seed = property(lambda self: self._r.seed, doc="The seed used.")
    sampler = property(lambda self: self._r.sampler, doc="The design: mc, lhs, sobol.")
    n = property(lambda self: self._r.n, doc="Realizations in the study.")
    wall_time_s = property(lambda self: self._r.wall_time_s, doc="Seconds the realizations took (as summary.json's wall_time_s).")
    kept = property(lambda self: list(self._r.kept), doc="Realizations whose trajectories were kept.")
    input_names = property(lambda self: list(self._r.input_names), doc="The uq.uncertain inputs' names.")
    requirement_names = property(lambda self: list(self._r.requirement_names), doc="The requirements' names.")

    def mean(self, controller: Optional[str] = None):
        """Per-time mean, (n_t, n_vars)."""
        return self._r.mean(controller)

    def std(self, controller: Optional[str] = None):
        """Per-time standard deviation (n - 1), (n_t, n_vars)."""
        return self._r.std(controller)

    def min(self, controller: Optional[str] = None):
        """Per-time minimum, (n_t, n_vars)."""
        return self._r.min(controller)

    def max(self, controller: Optional[str] = None):
        """Per-time maximum, (n_t, n_vars)."""
        return self._r.max(controller)

    def quantiles(self, levels: Sequence[float] = (0.025, 0.975), controller: Optional[str] = None):
        """Per-time quantiles, (len(levels), n_t, n_vars), by the study's quantile method (as ``stats.csv``)."""
        return self._r.quantiles(list(levels), controller)

    def ok_count(self, controller: Optional[str] = None) -> int:
        """Realizations in the statistics (not failed)."""
        return self._r.ok_count(controller)

    def samples(self, controller: Optional[str] = None) -> dict:
        """Per-realization samples as a dict of columns (the columns of ``samples.csv``)."""
        return self._r.samples(controller)

    def samples_frame(self, controller: Optional[str] = None):
        """Per-realization samples as a pandas DataFrame indexed by realization (needs pandas)."""
        pd = _need("pandas", "Study.samples_frame()")
        return pd.DataFrame(self.samples(controller)).set_index("realization")

    def trajectory(self, index: int, controller: Optional[str] = None):
        """Realization ``index``'s recorded variables over time, (n_t, n_vars): only for those
        passed to ``uq(keep=[...])``."""
        return self._r.trajectory(_whole("index", index), controller)

    def trajectory_frame(self, index: int, controller: Optional[str] = None):
        """:meth:`trajectory` as a pandas DataFrame indexed by time (needs pandas)."""
        pd = _need("pandas", "Study.trajectory_frame()")
        return pd.DataFrame(self.trajectory(index, controller), index=pd.Index(self.times_s, name="t_s"), columns=self.variables)

    def to_xarray(self, levels: Sequence[float] = (0.025, 0.975)):
        """The per-time statistics of every controller as an ``xarray.Dataset`` with dimensions
        (controller, t_s, variable): mean, std, min, max and one ``q<level>`` per quantile level
        (needs xarray)."""
        xr = _need("xarray", "Study.to_xarray()")
        import numpy as np

        dims = ("controller", "t_s", "variable")
        data = {
            k: (dims, np.stack([getattr(self._r, k)(c) for c in self._r.controllers]))
            for k in ("mean", "std", "min", "max")
        }
        for i, q in enumerate(levels):
            data[f"q{q:g}"] = (dims, np.stack([self._r.quantiles(list(levels), c)[i] for c in self._r.controllers]))
        return xr.Dataset(
            data,
            coords={"controller": self.controllers, "t_s": self.times_s, "variable": self.variables},
            attrs={"seed": self.seed, "sampler": self.sampler, "n": self.n},
        )

    def __repr__(self) -> str:
        return repr(self._r)


def _need(name: str, what: str):
    try:
        return __import__(name)
    except ImportError as e:
        raise ImportError(f"{what} needs {name}, which is not installed: pip install {name}") from e


def _bar() -> Callable[[int, int], None]:
    """A progress callback: tqdm's (notebook-aware) bar when tqdm is installed, else a line on stderr."""
    try:
        from tqdm.auto import tqdm  # type: ignore
    except ImportError:
        tqdm = None
    state: Dict[str, Any] = {}

    def update(done: int, total: int) -> None:
        if tqdm is not None:
            bar = state.get("bar")
            if bar is None:
                bar = state["bar"] = tqdm(total=total, unit="realization", desc="airship uq")
            bar.update(done - bar.n)
            if done >= total:
                bar.close()
        else:
            _sys.stderr.write(f"\rairship uq: {done}/{total} realizations")
            if done >= total:
                _sys.stderr.write("\n")
            _sys.stderr.flush()

    return update


def uq(
    scn: ScenarioLike = "paper_uq",
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    sampler: Optional[str] = None,
    threads: int = 0,
    lanes: Optional[int] = None,
    keep: Iterable[int] = (),
    progress: Union[bool, Callable[[int, int], None]] = True,
    overrides: Optional[Mapping[str, Any]] = None,
    **kw: Any,
) -> Study:
    """Runs the scenario's study, exactly as ``airship uq`` does (the same bits for the same
    scenario, seed and design, whatever ``threads`` and ``lanes``).

    samples, seed, sampler ('mc', 'lhs', 'sobol'): as the CLI's flags (default: the scenario's
    ``uq`` section). threads: 0 for every core. keep: realization indices whose trajectories
    to keep (:meth:`Study.trajectory`). progress: True for a bar (tqdm if installed, else a
    line on stderr), False for none, or a callable ``f(done, total)``. Overrides by JSON
    Pointer as in :func:`simulate`.

    The GIL is released while the realizations fly on the Rust thread pool; Ctrl-C (or any
    signal Python turns into an exception) stops the study between chunks of realizations
    and raises KeyboardInterrupt.
    """
    cb = _bar() if progress is True else (progress or None)
    if cb is not None and not callable(cb):
        raise TypeError("progress: True, False or a callable f(done, total)")
    r = _airship.uq(
        **_source(scn),
        overrides=_overrides(overrides, kw),
        samples=None if samples is None else _whole("samples", samples),
        seed=None if seed is None else _whole("seed", seed),
        sampler=sampler,
        threads=_whole("threads", threads),
        lanes=None if lanes is None else _whole("lanes", lanes),
        keep=[_whole(f"keep[{k}]", i) for k, i in enumerate(keep)],
        progress=cb,
    )
    return Study(r)
