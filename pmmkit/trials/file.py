"""Trials files: free-running manoeuvre records of one ship (TOML), ``docs/trials.md``.

::

    [ship]          name, L (m, the record's scale), B (m, for the outlines), scale
    [format]        layout, delimiter, decimal, rudder_sign, heading_sign, y_sign: defaults
    [channels]      quantity -> column (name or 0-based index) or {column, unit, scale}
    [analysis]      rudder_threshold, approach_window, cutoff, steady_at, point_x: defaults
    [condition]     depth (m, the water depth at the records' scale), waves (the sea state,
                    as ``pmmkit simulate --waves`` takes it, ``from`` in the record's own
                    axes: :func:`sea_words`): defaults; absent: deep, calm
    [[trials]]      file, label, kind, rudder, heading, side and any key of the tables above

Every key is checked (an unknown key is an error naming it and the valid keys); paths are
relative to the trials file; angles are in degrees.
"""

from __future__ import annotations

import stat
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from pmmkit import _validate
from pmmkit.errors import InputError
from pmmkit.io.motion import MOTION_LAYOUTS
from pmmkit.limits import read_input_toml
from pmmkit.seakeeping.sea import parse_waves, wave_table
from pmmkit.units import unit_factor

__all__ = ["TrialShip", "TrialSpec", "TrialsFile", "ChannelMap", "KINDS", "CHANNELS",
           "CHANNEL_DIMENSION", "SIGNS", "load_trials", "parse_trials", "sea_words"]

KINDS = ("turning", "zigzag", "pullout", "spiral", "course_keeping")
#: The quantities a trial record may hold; x_dot, y_dot are velocities in the earth axes.
CHANNELS = ("time", "x", "y", "psi", "u", "v", "r", "delta", "U", "drift", "x_dot", "y_dot")
CHANNEL_DIMENSION = {"time": "time", "x": "length", "y": "length", "psi": "angle",
                     "u": "velocity", "v": "velocity", "r": "angular velocity",
                     "delta": "angle", "U": "velocity", "drift": "angle",
                     "x_dot": "velocity", "y_dot": "velocity"}
_ALIASES = {"t": "time"}
#: sign declarations: key -> (pmmkit's convention, the other), docs/conventions.md
SIGNS = {"rudder_sign": ("starboard_positive", "port_positive"),
         "heading_sign": ("starboard_positive", "port_positive"),
         "y_sign": ("starboard_positive", "port_positive")}
_SHIP_KEYS = ("name", "L", "B", "scale")
_FORMAT_KEYS = ("layout", "delimiter", "decimal") + tuple(SIGNS)
_ANALYSIS_KEYS = ("rudder_threshold", "approach_window", "cutoff", "steady_at", "point_x")
_CONDITION_KEYS = ("depth", "waves")
_TRIAL_KEYS = (("file", "label", "kind", "rudder", "heading", "side", "channels", "format",
                "rudder_file", "rudder_channels") + _FORMAT_KEYS + _ANALYSIS_KEYS
               + _CONDITION_KEYS)
_TOP_KEYS = ("ship", "format", "channels", "analysis", "condition", "trials")
_SPEC_KEYS = ("column", "unit", "scale")


@dataclass(frozen=True)
class TrialShip:
    """The ship of a trials file.

    Attributes
    ----------
    name : str
    L : float
        Reference length at the scale of the records, m.
    B : float or None
        Beam at that scale, m (ship outlines on the track plots; L/7 when not given).
    scale : float or None
        L_ship / L_model of model-scale records; None at full scale.
    """

    name: str
    L: float
    B: float | None = None
    scale: float | None = None


@dataclass(frozen=True)
class ChannelMap:
    """Where one quantity is in a record file: a column name or 0-based index, its unit
    (None: the file's, else SI) and a factor applied after the conversion to SI."""

    column: str | int | None = None
    unit: str | None = None
    scale: float = 1.0


@dataclass(frozen=True)
class TrialSpec:
    """One ``[[trials]]`` entry, resolved against the file's defaults.

    Attributes
    ----------
    index : int
        0-based position in ``[[trials]]``.
    file : Path
        The record (absolute).
    label : str
    kind : str
        One of :data:`KINDS`.
    rudder : float or None
        Rudder angle of the manoeuvre, deg (a magnitude: the side is the record's).
    heading : float or None
        Zig-zag: switching heading change, deg; course keeping: ordered heading change, deg
        (> 0 to starboard).
    side : str or None
        ``"starboard"`` or ``"port"`` when stated: checked against the record.
    channels : dict
        Quantity -> :class:`ChannelMap`.
    layout, delimiter, decimal
        How the file is read (:func:`pmmkit.io.motion.read_motion`).
    rudder_sign, heading_sign, y_sign : str
        ``"starboard_positive"`` (pmmkit's convention) or ``"port_positive"``: the sense of
        the file's rudder angle, of its heading and yaw rate, of its y and sway.
    rudder_threshold : float
        Rudder movement that marks an execute, deg.
    approach_window : float or None
        Length of the approach before the execute, s (None: 5 L/U0, at most the record
        before the execute).
    cutoff : float or None
        Low-pass cut-off, Hz (None: U0/L).
    steady_at : float
        Heading change at which the steady turning values are read, deg.
    point_x : float
        Where the recorded position is, m forward of midship (at the record's scale).
    declared : tuple of str
        The sign keys the file states (the others are pmmkit's default).
    rudder_file : Path or None
        A separate record of the rudder angle (a CFD motion output holds none), read as text
        and interpolated onto the motion record's time.
    rudder_channels : dict
        Its ``time`` and ``delta`` columns (:class:`ChannelMap`).
    depth : float or None
        Water depth of the trial, m at the records' scale (None: deep water, not stated).
    waves : str or None
        The sea state of the trial in words (None: calm water, :func:`sea_words`); given as
        ``pmmkit simulate --waves`` takes it (``H=0.1,T=1.2,from=0`` or a table of those keys)
        and checked by :func:`pmmkit.seakeeping.sea.parse_waves`, except that ``from`` is the
        direction the waves come from in the record's own axes (:func:`sea_words`).
    wave_keys : dict or None
        The keys of the sea state as given (numbers; at the records' scale, ``from`` in the
        record's axes), from which :func:`pmmkit.trials.model.model_sea` makes the sea of
        the model's run.
    """

    index: int
    file: Path
    label: str
    kind: str
    rudder: float | None = None
    heading: float | None = None
    side: str | None = None
    channels: Mapping = field(default_factory=dict, compare=False)
    layout: str | None = None
    delimiter: str | None = None
    decimal: str = "."
    rudder_sign: str = "starboard_positive"
    heading_sign: str = "starboard_positive"
    y_sign: str = "starboard_positive"
    rudder_threshold: float = 1.0
    approach_window: float | None = None
    cutoff: float | None = None
    steady_at: float = 540.0
    point_x: float = 0.0
    declared: tuple = ()
    rudder_file: Path | None = None
    rudder_channels: Mapping = field(default_factory=dict, compare=False)
    depth: float | None = None
    waves: str | None = None
    wave_keys: Mapping | None = field(default=None, compare=False)

    @property
    def key(self) -> str:
        """Key of this trial in the file, e.g. ``trials[2]`` (1-based)."""
        return f"trials[{self.index + 1}]"


@dataclass(frozen=True)
class TrialsFile:
    """A parsed trials file."""

    path: Path
    ship: TrialShip
    trials: tuple


def load_trials(path) -> TrialsFile:
    """Read and check a trials TOML file.

    Raises
    ------
    InputError
        TOML syntax, unknown or missing keys, values of the wrong type or range, a record
        file that does not exist; naming the file and key.
    """
    path = Path(path)
    return parse_trials(read_input_toml(path, "trials file"), path)


def _table(data: Mapping, key: str, path) -> Mapping:
    return _validate.as_table(data.get(key, {}), key, path)


def parse_trials(data: Mapping, path) -> TrialsFile:
    """Check a trials file already parsed from TOML (``path`` locates the records)."""
    path = Path(path).resolve()
    _validate.check_keys(data, _TOP_KEYS, file=path, where="the trials file's top level")
    if "ship" not in data:
        raise InputError("missing [ship] table (L at least)", file=path, key="ship")
    ship = _parse_ship(_table(data, "ship", path), path)
    fmt = _parse_format(_table(data, "format", path), "format", path)
    channels = _parse_channels(_table(data, "channels", path), "channels", path)
    analysis = _parse_analysis(_table(data, "analysis", path), "analysis", path)
    condition = _table(data, "condition", path)
    _validate.check_keys(condition, _CONDITION_KEYS, file=path, prefix="condition.",
                         where="[condition]")
    analysis.update(_condition_values(condition, "condition", path, ship))
    runs = data.get("trials")
    if not isinstance(runs, list) or not runs:
        raise InputError("missing [[trials]]: give at least one trial (file, kind, rudder ...)",
                         file=path, key="trials")
    trials = [_parse_trial(i, t, fmt, channels, analysis, path, ship)
              for i, t in enumerate(runs)]
    labels = [t.label for t in trials]
    for i, lab in enumerate(labels):
        if labels.index(lab) != i:
            raise InputError(f"label {lab!r} is used by trials[{labels.index(lab) + 1}] and "
                             f"trials[{i + 1}]; labels must be unique", file=path,
                             key=f"trials[{i + 1}].label")
    return TrialsFile(path=path, ship=ship, trials=tuple(trials))


def _parse_ship(table: Mapping, path) -> TrialShip:
    _validate.check_keys(table, _SHIP_KEYS, file=path, prefix="ship.", where="[ship]")
    if "L" not in table:
        raise InputError("missing key 'L' (m, the reference length at the records' scale) in "
                         "[ship]", file=path, key="ship.L")

    def num(k):
        return (_validate.number(table[k], f"ship.{k}", path, positive=True,
                                 unit="" if k == "scale" else "m") if k in table else None)
    name = table.get("name", "unnamed ship")
    _validate.string(name, "ship.name", path)
    return TrialShip(name=name, L=num("L"), B=num("B"), scale=num("scale"))


def _parse_format(table: Mapping, where: str, path) -> dict:
    _validate.check_keys(table, _FORMAT_KEYS, file=path, prefix=f"{where}.", where=f"[{where}]")
    out = {}
    for k in _FORMAT_KEYS:
        if k not in table:
            continue
        full = f"{where}.{k}"
        if k == "layout":
            out[k] = _validate.choice(table[k], full, path, choices=tuple(MOTION_LAYOUTS))
        elif k == "decimal":
            out[k] = _validate.choice(table[k], full, path, choices=(".", ","))
        elif k == "delimiter":
            out[k] = _validate.string(table[k], full, path)
        else:
            out[k] = _validate.choice(table[k], full, path, choices=SIGNS[k])
    return out


def _parse_channels(table: Mapping, where: str, path) -> dict:
    out = {}
    for q, value in table.items():
        key = f"{where}.{q}"
        name = _ALIASES.get(q, q)
        if name not in CHANNELS:
            raise InputError(f"unknown quantity {q!r}; expected one of {', '.join(CHANNELS)} "
                             "(x_dot, y_dot: velocities in the earth axes)", file=path, key=key)
        if isinstance(value, Mapping):
            _validate.check_keys(value, _SPEC_KEYS, file=path, prefix=f"{key}.",
                                 where=f"channel {q!r}")
            column = value.get("column")
            unit = value.get("unit")
            scale = value.get("scale", 1.0)
        else:
            column, unit, scale = value, None, 1.0
        if column is not None and not (isinstance(column, str) and column or (
                isinstance(column, int) and not isinstance(column, bool) and column >= 0)):
            raise InputError(f"channel {q!r}: expected a column name or a 0-based column "
                             f"index, got {column!r}", file=path, key=key)
        if unit is not None:
            _validate.string(unit, f"{key}.unit", path)
            unit_factor(unit, CHANNEL_DIMENSION[name], file=path, quantity=name)
        scale = _validate.number(scale, f"{key}.scale", path, nonzero=True)
        if name == "time" and scale != 1.0:
            raise InputError("the time channel takes no scale (give its unit)", file=path,
                             key=f"{key}.scale")
        out[name] = ChannelMap(column=column, unit=unit, scale=scale)
    return out


def _parse_analysis(table: Mapping, where: str, path) -> dict:
    _validate.check_keys(table, _ANALYSIS_KEYS, file=path, prefix=f"{where}.",
                         where=f"[{where}]")
    return _analysis_values(table, where, path)


def _analysis_values(table: Mapping, where: str, path) -> dict:
    out = {}
    rules = {"rudder_threshold": dict(positive=True, unit="deg", at_most=20.0),
             "approach_window": dict(positive=True, unit="s"),
             "cutoff": dict(positive=True, unit="Hz"),
             "steady_at": dict(positive=True, unit="deg"),
             "point_x": dict(unit="m")}
    for k, rule in rules.items():
        if k in table:
            out[k] = _validate.number(table[k], f"{where}.{k}", path, **rule)
    if "steady_at" in out and out["steady_at"] < 360:
        raise InputError(f"steady_at must be at least 360 deg (a whole turn), got "
                         f"{out['steady_at']:g}", file=path, key=f"{where}.steady_at")
    return out


def _condition_values(table: Mapping, where: str, path, ship: TrialShip) -> dict:
    """``depth`` (m, > 0) and ``waves`` (a sea state, described in words) of a trial or of
    ``[condition]``."""
    out = {}
    if "depth" in table:
        out["depth"] = _validate.number(table["depth"], f"{where}.depth", path, positive=True,
                                        unit="m")
    if "waves" in table:
        w = table["waves"]
        if not isinstance(w, (str, Mapping)):
            raise InputError(f"expected the sea state as a string (H=0.1,T=1.2,from=0) or a "
                             f"table of those keys, got {w!r}", file=path, key=f"{where}.waves")
        sea = parse_waves(w, key=f"{where}.waves", file=path)
        keys = wave_table(w, key=f"{where}.waves", file=path)
        out["waves"] = sea_words(sea, keys, ship.L)
        out["wave_keys"] = keys
    return out


def sea_words(sea, keys: Mapping, L: float | None = None) -> str:
    """A trial's sea state in words.

    A trial gives the waves' direction one of two ways: ``heading`` (deg), the encounter angle
    at the trial's approach in pmmkit's convention (180 = head seas, 90 = waves from
    starboard), as ``pmmkit simulate --waves`` takes it; or ``from`` (deg), the direction the
    waves come **from** in the record's own earth axes: what the record's heading channel,
    with its declared ``heading_sign``, would read (in degrees, whatever the channel's unit)
    for a ship sailing straight into them (a compass heading channel: from = 270 is a sea
    from the west). Unlike
    ``pmmkit simulate``'s ``from``, it is not relative to the approach course: a head sea at
    the approach has ``from`` equal to the approach heading as the channel reads it. The
    words of the first are :meth:`pmmkit.seakeeping.sea.RegularSea.describe`'s; of the second,
    the same words with the direction as given (the encounter angle at the approach needs the
    record's approach heading: :func:`pmmkit.trials.model.model_sea`).

    Parameters
    ----------
    sea : RegularSea or IrregularSea
        The sea as :func:`pmmkit.seakeeping.sea.parse_waves` reads the keys.
    keys : mapping
        The keys as given (:func:`pmmkit.seakeeping.sea.wave_table`).
    L : float, optional
        The ship's length, m (for lambda / L).
    """
    text = sea.describe(L)
    if "from" not in keys:
        return text
    # the height, period and wavelength of the words; the direction as the trial gives it
    head = text[:text.rindex(" at the approach")].rsplit(", ", 1)[0]
    return (f"{head}, coming from {float(keys['from']):g} deg in the record's axes (the "
            "heading its heading channel reads for a ship sailing into them)")


def _record_path(rel, path: Path, key: str) -> Path:
    """The absolute path of a record named in the trials file: it must be a regular file."""
    if not isinstance(rel, str) or not rel or any(ord(c) < 32 for c in rel):
        raise InputError(f"expected a file name, got {rel!r}", file=path, key=key)
    file = (path.parent / rel).resolve()
    try:
        st = file.stat()
    except FileNotFoundError:
        raise InputError(f"record file {rel!r} not found (looked for {file})", file=path,
                         key=key) from None
    except OSError as exc:
        raise InputError(f"record file {rel!r}: {exc.strerror or exc}", file=path,
                         key=key) from None
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"record file {rel!r} is not a regular file ({file})", file=path,
                         key=key)
    return file


def _parse_trial(i: int, value, fmt: dict, channels: dict, analysis: dict, path,
                 ship: TrialShip) -> TrialSpec:
    where = f"trials[{i + 1}]"
    table = _validate.as_table(value, where, path)
    _validate.check_keys(table, _TRIAL_KEYS, file=path, prefix=f"{where}.", where=where)
    for k in ("file", "kind"):
        if k not in table:
            raise InputError(f"missing key {k!r} in {where}" + (
                f"; expected one of {', '.join(KINDS)}" if k == "kind" else ""),
                file=path, key=f"{where}.{k}")
    kind = _validate.choice(table["kind"], f"{where}.kind", path, choices=KINDS)
    file = _record_path(table["file"], path, f"{where}.file")
    label = table.get("label", file.stem)
    _validate.string(label, f"{where}.label", path)
    if not label.strip() or any(ord(c) < 32 for c in label):
        raise InputError(f"label {label!r} is empty or holds control characters", file=path,
                         key=f"{where}.label")
    rudder = heading = None
    if "rudder" in table:
        rudder = _validate.number(table["rudder"], f"{where}.rudder", path, positive=True,
                                  at_most=90.0, unit="deg")
    elif kind in ("turning", "zigzag", "pullout"):
        raise InputError(f"{where} (kind {kind}) needs 'rudder' (deg, the magnitude; the side "
                         "is read from the record)", file=path, key=f"{where}.rudder")
    if "heading" in table:
        heading = _validate.number(table["heading"], f"{where}.heading", path, nonzero=True,
                                   at_most=180.0, unit="deg")
        if kind == "zigzag" and heading < 0:
            raise InputError("the switching heading of a zig-zag is a magnitude (> 0)",
                             file=path, key=f"{where}.heading")
    elif kind in ("zigzag", "course_keeping"):
        what = ("the switching heading change" if kind == "zigzag" else
                "the ordered heading change, > 0 to starboard")
        raise InputError(f"{where} (kind {kind}) needs 'heading' (deg, {what})", file=path,
                         key=f"{where}.heading")
    side = None
    if "side" in table:
        side = _validate.choice(table["side"], f"{where}.side", path,
                                choices=("starboard", "port"))
    own_fmt = dict(fmt)
    if "format" in table:
        own = table["format"]
        own_fmt.update({"layout": _validate.choice(own, f"{where}.format", path,
                                                   choices=tuple(MOTION_LAYOUTS))}
                       if isinstance(own, str) else
                       _parse_format(_validate.as_table(own, f"{where}.format", path),
                                     f"{where}.format", path))
    own_fmt.update(_parse_format({k: table[k] for k in _FORMAT_KEYS if k in table}, where,
                                 path))
    chans = dict(channels)
    if "channels" in table:
        chans.update(_parse_channels(_validate.as_table(table["channels"],
                                                        f"{where}.channels", path),
                                     f"{where}.channels", path))
    opts = dict(analysis)
    opts.update(_analysis_values({k: table[k] for k in _ANALYSIS_KEYS if k in table}, where,
                                 path))
    opts.update(_condition_values(table, where, path, ship))
    declared = tuple(k for k in SIGNS if k in own_fmt)
    rudder_file, rudder_chans = None, {}
    if "rudder_file" in table:
        rudder_file = _record_path(table["rudder_file"], path, f"{where}.rudder_file")
        rudder_chans = _parse_channels(_validate.as_table(
            table.get("rudder_channels", {}), f"{where}.rudder_channels", path),
            f"{where}.rudder_channels", path)
        bad = [q for q in rudder_chans if q not in ("time", "delta")]
        if bad:
            raise InputError(f"rudder_channels maps time and delta only, not {bad[0]!r}",
                             file=path, key=f"{where}.rudder_channels.{bad[0]}")
    elif "rudder_channels" in table:
        raise InputError("rudder_channels without rudder_file", file=path,
                         key=f"{where}.rudder_channels")
    return TrialSpec(index=i, file=file, label=label, kind=kind, rudder=rudder,
                     heading=heading, side=side, channels=chans, declared=declared,
                     rudder_file=rudder_file, rudder_channels=rudder_chans, **own_fmt, **opts)
