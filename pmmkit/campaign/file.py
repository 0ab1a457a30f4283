"""Campaign files: one ship in one condition, with its runs (TOML).

A campaign file is the user-facing contract of pmmkit (documented in the README)::

    [ship]          particulars (see pmmkit.ship.Ship.from_mapping)
    [condition]     name, U (m/s, default carriage speed), depth (m, omit for deep water),
                    waves = {height (m), length (m) | period (s) | omega (rad/s), heading (deg)}
    [channels]      quantity -> file column, or quantity -> {column = "...", unit = "..."}
    [format]        layout, delimiter, decimal, force_kind: defaults for every run's loader
    [[runs]]        kind, file (sheet, for a workbook) and the keys of that kind (below)
    [[tables]]      summary tables instead of (or besides) records: type = "static" |
                    "harmonics", file, sheet, values, phase_convention | displacement_phase,
                    kind, label, channels, delimiter, decimal, yaw_mechanism, forces
                    (docs/summary_tables.md)
    [setup]         optional: what was on the model (hull, rudder, rudder_angle, propeller,
                    rps, tow_force; pmmkit.campaign.setup_table)
    [uncertainty]   optional: type B standard uncertainties of the load cells, carriage speed,
                    settings and model particulars (pmmkit.campaign.uncertainty_table)
    [facility]      optional: the tank (name, length, breadth, depth), its water (water,
                    temperature), carriage, PMM, sampling rate, filter, instruments
                    (pmmkit.campaign.facility_table)
    [report]        optional: report number, client, author, checked_by, approved_by,
                    test_dates, issued, notes (pmmkit.campaign.report_table)

Every key is checked: an unknown key is an error naming the key, the run and the valid keys, so
a typo is never ignored silently; a missing key is an error too. Paths are relative to the
campaign file. Angles are in degrees in the file and radians nowhere in this module's output
except where stated (``Run.drift`` and ``Run.rudder`` stay in degrees, as in the file).
"""

from __future__ import annotations

import math
import stat
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

from pmmkit import _validate
from pmmkit.campaign.facility_table import Facility, parse_facility
from pmmkit.campaign.report_table import ReportInfo, parse_report
from pmmkit.campaign.setup_table import Setup, parse_setup
from pmmkit.campaign.uncertainty_table import Uncertainty, parse_uncertainty
from pmmkit.constants import STEADY_MAX_ORDER, STEADY_MAX_SPEED_ORDER
from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.io.workbook import is_workbook
from pmmkit.io.foamcoeffs import check_reference
from pmmkit.io.spec import normalise_channels
from pmmkit.kinds import (FORCE_ORIGINS, FRAMES, PERIODIC_KINDS, STATIC_KINDS, TEST_KINDS,
                          YAW_MECHANISMS)
from pmmkit.limits import read_input_toml
from pmmkit.record import ForceRecord
from pmmkit.ship import Ship
from pmmkit.waves import RegularWave

__all__ = ["Campaign", "Condition", "Waves", "Run", "Table", "RUN_KINDS", "PERIODIC_KINDS",
           "TABLE_KEYS", "load_campaign", "parse_campaign", "check_label"]

RUN_KINDS = TEST_KINDS  # the campaign's name of pmmkit.kinds.TEST_KINDS

# Keys every run may have, and the keys of each kind: (required, optional).
_COMMON_KEYS = ("kind", "file", "label", "U", "t_start", "t_end", "forces", "frame",
                "moment_point", "format", "channels", "sheet")
_PERIODIC_KEYS = ("skip_periods", "t0")
_KIND_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "static_drift": (("drift",), ("rudder",)),
    "pure_sway": (("amplitude", "omega|period"), _PERIODIC_KEYS),
    "pure_yaw": (("amplitude", "omega|period"), _PERIODIC_KEYS),
    "yaw_drift": (("amplitude", "omega|period", "drift"), _PERIODIC_KEYS),
    "static_rudder": (("rudder",), ("drift",)),
    "circular_motion": (("radius",), ("drift", "rudder")),
}
_TOP_KEYS = ("ship", "condition", "channels", "format", "analysis", "runs", "tables", "setup",
             "uncertainty", "facility", "report")
# [[tables]] keys: summary tables (pmmkit.io.tables)
TABLE_KEYS = ("type", "file", "values", "phase_convention", "displacement_phase", "kind", "label",
              "channels", "delimiter", "decimal", "yaw_mechanism", "forces", "sheet")
# [analysis] key -> (type, choices) ; values become keyword arguments of analyse_runs.
ANALYSIS_KEYS = {"harmonics": (int, None), "method": (str, ("auto", "fourier", "time_domain")),
                 "prefer_measured": (bool, None), "yaw_mechanism": (str, YAW_MECHANISMS),
                 "symmetric": (bool, None), "wave_harmonics": (int, None),
                 "third_harmonic": (str, ("auto", "on", "off")),
                 # ranges of the static fits: |beta|, |delta| in deg, |r'| = L/|R|
                 "drift_max": (float, None), "rudder_max": (float, None),
                 "yaw_rate_max": (float, None),
                 # steady-state regression of all static and circular-motion runs
                 "steady_order": (int, None), "steady_speed_order": (int, None)}
_CONDITION_KEYS = ("name", "U", "depth", "waves")
_WAVE_KEYS = ("height", "length", "period", "omega", "heading")
_FORMAT_KEYS = ("layout", "delimiter", "decimal", "force_kind", "coefficients")
_FORCE_KINDS = FORCE_ORIGINS  # old name
# Drift angles from this size on are warned about (manoeuvring tests stay well below it).
LARGE_DRIFT_DEG = 45.0
_FRAMES = FRAMES  # old name


@dataclass(frozen=True)
class Waves:
    """Regular waves of a condition, as given in the campaign.

    Attributes
    ----------
    height : float
        Wave height H (crest to trough), m.
    length, period, omega : float or None
        Exactly one is given: wavelength (m), period (s) or circular frequency (rad/s).
    heading : float
        Wave heading chi, deg; 180 = head seas (ship meets waves bow-on), 0 = following.
    """

    height: float
    length: float | None = None
    period: float | None = None
    omega: float | None = None
    heading: float = 180.0

    def regular(self, depth: float | None, g: float = 9.80665):
        """The wave as a :class:`pmmkit.waves.RegularWave` (k, omega, lambda all derived)."""
        return RegularWave(length=self.length, period=self.period, omega=self.omega,
                           height=self.height, depth=depth, heading=math.radians(self.heading),
                           g=g)


@dataclass(frozen=True)
class Condition:
    """Water and speed condition shared by the runs of a campaign.

    Attributes
    ----------
    name : str
    U : float or None
        Default carriage (towing) speed of the runs, m/s.
    depth : float or None
        Water depth h, m; None for deep water.
    waves : Waves or None
        None for calm water.
    g : float
        Gravitational acceleration, m/s^2 (from the ship table).
    """

    name: str
    U: float | None = None
    depth: float | None = None
    waves: Waves | None = None
    g: float = 9.80665


@dataclass(frozen=True)
class Run:
    """One captive test run, resolved against the campaign defaults.

    Attributes
    ----------
    index : int
        0-based position in the campaign's ``[[runs]]``.
    label : str
        Unique label (``label`` key, else :func:`_default_labels`: the case directory of an
        OpenFOAM path, else the file stem, made unique with the path components that differ).
    kind : str
        One of :data:`RUN_KINDS`.
    file : Path
        Record file or OpenFOAM ``postProcessing/<name>`` directory (absolute); the first of
        ``files`` when the run names several.
    U : float
        Carriage speed, m/s.
    drift : float
        Drift angle beta, deg (v = -U sin beta).
    amplitude : float or None
        y0a in m (pure sway) or psi_a in deg (pure yaw, yaw with drift).
    omega : float or None
        PMM circular frequency, rad/s (from ``period`` when that was given).
    skip_periods : float
        Ramp-up periods discarded (PMM runs), default 1.
    t_start, t_end : float or None
        Analysis window, s. ``t_start`` replaces ``skip_periods``.
    t0 : float
        Phase offset of the nominal motion, s (the motion uses t - t0).
    forces : str
        ``"hydrodynamic"`` (CFD, inertia-compensated) or ``"total"`` (dynamometer).
    frame : str
        ``"body"`` or ``"earth"``.
    moment_point : tuple of float or None
        Point the moments are about, m: ship axes for body frame, earth axes for earth frame;
        None when the run does not say (the moments are then taken as about O, unless the
        file states another point, which is an error: its coordinates are the case's).
    rudder : float
        Rudder angle delta, deg (> 0 turns to starboard): the absolute angle the run was made
        at, as the rudder's scale (or a measured ``delta`` channel) reads it. 0 for a run
        without a ``rudder`` key (see ``rudder_given``).
    radius : float or None
        Circular-motion radius, m; > 0 turns to starboard (r = U / R).
    loader : dict
        Keyword arguments for :func:`pmmkit.io.load_record` (layout, channels, ...).
    files : tuple of Path
        Every file of the run (``file = [...]``: patches written by separate function objects,
        summed on their common time base; :mod:`pmmkit.io.parts`); ``(file,)`` otherwise.
    rudder_given : bool
        True when the run states a ``rudder`` key. A run without one is a hull run: with a
        fitted rudder it sat at ``[setup] rudder_angle`` (the analysis fits it as it is, at
        delta = 0 of its own fits; model building takes the rudder out at that angle).
    """

    index: int
    label: str
    kind: str
    file: Path
    U: float
    drift: float = 0.0
    amplitude: float | None = None
    omega: float | None = None
    skip_periods: float = 1.0
    t_start: float | None = None
    t_end: float | None = None
    t0: float = 0.0
    forces: str = "hydrodynamic"
    frame: str = "body"
    moment_point: tuple[float, float, float] | None = None
    rudder: float = 0.0
    radius: float | None = None
    loader: Mapping = field(default_factory=dict, compare=False)
    files: tuple = ()
    rudder_given: bool = False

    @property
    def key(self) -> str:
        """Campaign key of this run, e.g. ``runs[3]`` (1-based, as a user counts)."""
        return f"runs[{self.index + 1}]"

    @property
    def is_periodic(self) -> bool:
        """True for PMM runs (pure sway, pure yaw, yaw with drift)."""
        return self.kind in PERIODIC_KINDS

    @property
    def period(self) -> float | None:
        """PMM period 2 pi / omega, s."""
        return None if self.omega is None else 2.0 * math.pi / self.omega

    def load(self) -> ForceRecord:
        """Read the run's record with its loader options (frame and moment point attached)."""
        # deferred: the readers of every layout (~30 ms of imports); a campaign read for its
        # ship and condition (a derivative table's) loads no record
        from pmmkit.io import load_record

        path = list(self.files) if len(self.files) > 1 else self.file
        return load_record(path, frame=self.frame,
                           moment_point=self.moment_point or (0.0, 0.0, 0.0), **self.loader)


@dataclass(frozen=True)
class Table:
    """A summary table of a campaign (``[[tables]]``): per-run results instead of records.

    Attributes
    ----------
    index : int
        0-based position in the campaign's ``[[tables]]``.
    type : str
        ``"static"`` (run means of static drift, static rudder, circular motion) or
        ``"harmonics"`` (PMM harmonic coefficients).
    file : Path
        The table file (absolute).
    values : str or None
        ``"dimensional"`` or ``"prime"``; None: the file states it.
    phase_convention : str or None
        ``"pmmkit"``, ``"sin"`` or ``"cos"`` (harmonics tables).
    displacement_phase : float or None
        deg: displacement = amplitude sin(w t + displacement_phase) (harmonics tables).
    kind : str or None
        Kind of the rows without a ``kind`` column.
    label : str or None
        Prefix of the labels of rows without a ``label`` (default: the file stem).
    channels : dict
        Canonical column -> file column (or {column, unit, scale}).
    delimiter : str or None
    decimal : str
    default_U : float or None
        Speed of rows without U, m/s (the condition's U).
    yaw_mechanism : str or None
        ``"ideal"`` or ``"tangent"``: the yaw drive of the table's yaw rows (harmonics
        tables); None: the ``[analysis]`` yaw_mechanism (default ideal).
    forces : str or None
        ``"hydrodynamic"`` or ``"total"`` (dynamometer forces: the rigid-body inertia of the
        nominal motion is added back); None: the file states it, else hydrodynamic.
    sheet : str or int or None
        The sheet of a workbook file (name or 0-based index); None: the first sheet.
    """

    index: int
    type: str
    file: Path
    values: str | None = None
    phase_convention: str | None = None
    displacement_phase: float | None = None
    kind: str | None = None
    label: str | None = None
    channels: Mapping = field(default_factory=dict, compare=False)
    delimiter: str | None = None
    decimal: str = "."
    default_U: float | None = None
    yaw_mechanism: str | None = None
    forces: str | None = None
    sheet: str | int | None = None

    @property
    def key(self) -> str:
        """Campaign key of this table, e.g. ``tables[1]``."""
        return f"tables[{self.index + 1}]"

    def load(self):
        """Read and check the table: a :class:`pmmkit.io.tables.SummaryTable`."""
        # deferred: the summary-table reader pulls scipy.stats and pandas (records need neither)
        from pmmkit.io.tables import read_summary_table

        return read_summary_table(self.file, self.type, values=self.values,
                                  phase_convention=self.phase_convention,
                                  displacement_phase=self.displacement_phase, kind=self.kind,
                                  channels=self.channels, label=self.label,
                                  delimiter=self.delimiter, decimal=self.decimal,
                                  default_U=self.default_U, key=self.key,
                                  where=f"the campaign ({self.key})", forces=self.forces,
                                  sheet=self.sheet)


@dataclass(frozen=True)
class Campaign:
    """A parsed campaign file: one ship in one condition, with its runs and summary tables."""

    path: Path
    ship: Ship
    condition: Condition
    runs: tuple[Run, ...]
    analysis: Mapping = field(default_factory=dict)
    tables: tuple[Table, ...] = ()
    #: The declared test set-up (``[setup]``), None when the campaign does not state it.
    setup: Setup | None = None
    #: The type B uncertainties (``[uncertainty]``), None when the campaign states none.
    uncertainty: Uncertainty | None = None
    #: The tank, its water and instruments (``[facility]``), None when not stated.
    facility: Facility | None = None
    #: Report number, client, author, sign-off, test dates (``[report]``), None when not stated.
    report: ReportInfo | None = None

    def runs_of(self, kind: str) -> tuple[Run, ...]:
        """The runs of one kind, in file order."""
        return tuple(r for r in self.runs if r.kind == kind)

    @property
    def wave(self):
        """The condition's :class:`pmmkit.waves.RegularWave`, or None in calm water."""
        c = self.condition
        return None if c.waves is None else c.waves.regular(c.depth, c.g)

    @property
    def base_dir(self) -> Path:
        """Directory the run paths are relative to."""
        return self.path.parent


# ---------------------------------------------------------------------------------------
def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign TOML file.

    Parameters
    ----------
    path : str or Path
        Campaign file.

    Returns
    -------
    Campaign

    Raises
    ------
    InputError
        Unreadable file, TOML syntax error (with line and column), unknown or missing keys,
        values of the wrong type or out of range, missing run files.
    """
    path = Path(path)

    data = read_input_toml(path, "campaign file")
    return parse_campaign(data, path)


def parse_campaign(data: Mapping, path: str | Path) -> Campaign:
    """Validate a campaign already parsed from TOML (``path`` locates the run files).

    Every section and every run and table is checked before anything is raised, so that one
    :class:`InputError` lists all the problems (one per section, run or table; the runs are
    not checked when [ship] or [condition] is wrong, since they depend on them).
    """
    path = Path(path).resolve()
    problems: list[InputError] = []

    def attempt(fn, *args):
        try:
            return fn(*args)
        except InputError as exc:
            problems.append(exc)
            return None

    attempt(lambda: _validate.check_keys(data, _TOP_KEYS, file=path,
                                         where="the campaign's top level"))
    for key in ("ship", "condition"):
        if key not in data:
            problems.append(InputError(f"missing [{key}] table", file=path, key=key))
    if "runs" not in data and "tables" not in data:
        problems.append(InputError("missing [[runs]]: a campaign needs at least one run (or a "
                                   "summary table in [[tables]])", file=path, key="runs"))
    ship = condition = None
    if "ship" in data:
        ship_table = attempt(_validate.as_table, data["ship"], "ship", path)
        if ship_table is not None:
            ship = attempt(lambda: Ship.from_mapping(ship_table, where="ship", file=path))
    if "condition" in data and ship is not None:
        cond_table = attempt(_validate.as_table, data["condition"], "condition", path)
        if cond_table is not None:
            condition = attempt(_parse_condition, cond_table, ship, path)
    channels = attempt(_parse_channels, data.get("channels", {}), "channels", path)
    fmt = attempt(_parse_format, data.get("format", {}), "format", path)
    runs_data = data.get("runs", [])
    if not isinstance(runs_data, list) or ("runs" in data and not runs_data):
        problems.append(InputError("[[runs]] must be an array of tables with at least one run",
                                   file=path, key="runs"))
        runs_data = []
    tables_data = data.get("tables", [])
    if not isinstance(tables_data, list) or ("tables" in data and not tables_data):
        problems.append(InputError("[[tables]] must be an array of tables with at least one "
                                   "table", file=path, key="tables"))
        tables_data = []
    analysis = attempt(_parse_analysis, data.get("analysis", {}), path)
    runs, tables = [], []
    if condition is not None and channels is not None and fmt is not None:
        # the density of forceCoeffs files whose rhoInf is given nowhere else
        fmt_runs = {**fmt, "rho": ship.rho}
        parsed = [attempt(_parse_run, i, r, condition, channels, fmt_runs, path)
                  for i, r in enumerate(runs_data)]
        if all(r is not None for r in parsed):
            runs = parsed
            auto = [i for i, r in enumerate(runs) if not r.label]
            for i, lab in zip(auto, _default_labels([runs_data[i]["file"] for i in auto])):
                sheet = runs[i].loader.get("sheet")
                if sheet is not None:  # a sheet per run: the sheet names the run
                    lab = sheet if isinstance(sheet, str) else f"{lab} sheet {sheet}"
                runs[i] = replace(runs[i], label=lab or runs[i].key)
            for r in runs:  # the final labels, given or derived
                attempt(check_label, r.label, path, f"{r.key}.label")
            labels = [r.label for r in runs]
            for i, lab in enumerate(labels):
                if labels.index(lab) != i:
                    problems.append(InputError(
                        f"label {lab!r} is used by runs[{labels.index(lab) + 1}] and "
                        f"runs[{i + 1}]; labels must be unique (give 'label = ...')",
                        file=path, key=f"runs[{i + 1}].label"))
        tables = [attempt(_parse_table, i, t, condition, path) for i, t in enumerate(tables_data)]
    setup = attempt(parse_setup, data["setup"], path) if "setup" in data else None
    uncertainty = (attempt(parse_uncertainty, data["uncertainty"], path)
                   if "uncertainty" in data else None)
    facility = attempt(parse_facility, data["facility"], path) if "facility" in data else None
    report = attempt(parse_report, data["report"], path) if "report" in data else None
    if facility is not None and condition is not None:
        attempt(_depth_in_tank, condition, facility, path)
    if problems:
        raise _combined(problems, path)
    return Campaign(path=path, ship=ship, condition=condition, runs=tuple(runs),
                    analysis=analysis, tables=tuple(tables), setup=setup,
                    uncertainty=uncertainty, facility=facility, report=report)


def _depth_in_tank(condition: Condition, facility: Facility, path) -> None:
    """A condition's water depth cannot exceed the tank's (a false bottom or lowered water
    makes it shallower, nothing makes it deeper)."""
    if condition.depth is not None and facility.depth is not None \
            and condition.depth > facility.depth * (1 + 1e-9):
        raise InputError(f"depth {condition.depth:g} m is deeper than the tank's water depth "
                         f"{facility.depth:g} m ([facility] depth)", file=path,
                         key="condition.depth")


def _combined(problems: list[InputError], path: Path) -> InputError:
    """One InputError for all the problems of a campaign file (the first one as it is)."""
    if len(problems) == 1:
        return problems[0]
    where = str(path)
    parts = []
    for i, exc in enumerate(problems, start=1):
        text = str(exc)
        if text.startswith(where + ": "):  # the file is named once, in front
            text = text[len(where) + 2:]
        parts.append(f"({i}) {text}")
    err = InputError(f"{len(problems)} problems: " + "; ".join(parts), file=path)
    err.problems = list(problems)
    return err


# -- helpers ----------------------------------------------------------------------------
def _default_labels(files: list) -> list[str]:
    """Default labels of runs without ``label``, from their ``file`` values (as written).

    The name of a path is the case directory of an OpenFOAM path (the component before
    ``postProcessing``; the function object's directory when there is none), else the file
    name without extension. Runs whose names collide get the components of their paths that
    differ within the group, root to leaf, joined by ``-``: ``case_01/postProcessing/forces``
    -> ``case_01``; ``c1/postProcessing/hull`` and ``c1/postProcessing/rudder`` -> ``c1-hull``,
    ``c1-rudder``; ``sway/run.csv`` and ``yaw/run.csv`` -> ``sway-run``, ``yaw-run``. The same
    path twice keeps one name (and the uniqueness check asks for ``label``). Labels are names,
    never used as paths here.
    """
    comps = []
    for f in files:
        first = f[0] if isinstance(f, list) else f
        c = [x for x in Path(str(first).replace("\\", "/")).parts if x not in ("/", ".", "..")]
        comps.append(c[:-1] + [Path(c[-1]).stem] if c else c)
    pos = []
    for c in comps:
        k = c.index("postProcessing") if "postProcessing" in c else -1
        pos.append(k - 1 if k > 0 else min(k + 1, len(c) - 1) if k == 0 else len(c) - 1)
    labels = [c[k] if c else "" for c, k in zip(comps, pos)]
    groups: dict[str, list[int]] = {}
    for i, lab in enumerate(labels):
        groups.setdefault(lab, []).append(i)
    for idx in groups.values():
        if len(idx) < 2:
            continue
        depth = max(len(comps[i]) for i in idx)
        differ = [k for k in range(1, depth + 1)
                  if len({comps[i][-k] if k <= len(comps[i]) else None for i in idx}) > 1]
        for i in idx:
            c = comps[i]
            keep = sorted({len(c) - k for k in differ if k <= len(c)} | {pos[i]})
            labels[i] = "-".join(c[j] for j in keep)
    return labels


def _number(table: Mapping, key: str, path, where: str, *, default=None,
            **rules) -> float | None:
    """``table[key]`` checked by :func:`pmmkit._validate.number` (``rules``: its bounds and
    unit), or ``default`` when the key is absent."""
    if key not in table:
        return default
    return _validate.number(table[key], f"{where}.{key}", path, **rules)


def _string(table: Mapping, key: str, path, where: str, choices=None, default=None):
    """``table[key]``: a string (one of ``choices`` when given), or ``default`` when absent."""
    if key not in table:
        return default
    if choices is not None:
        return _validate.choice(table[key], f"{where}.{key}", path, choices=choices)
    return _validate.string(table[key], f"{where}.{key}", path)


def _sheet(table: Mapping, files, path, where: str) -> str | int | None:
    """The ``sheet`` key of a run or table: a sheet name or a 0-based index, for workbooks."""
    if "sheet" not in table:
        return None
    val = table["sheet"]
    key = f"{where}.sheet"
    if isinstance(val, bool) or not isinstance(val, (str, int)) or \
            (isinstance(val, str) and not val.strip()) or (isinstance(val, int) and val < 0):
        raise InputError(f"sheet must be a sheet name or a 0-based sheet index, got {val!r}",
                         file=path, key=key)
    text = [f for f in files if f.is_dir() or not is_workbook(f)]
    if text:
        raise InputError(f"sheet is for workbooks (.xlsx, .xls, .ods), but {text[0].name!r} is "
                         "not one", file=path, key=key)
    return val


def _input_path(rel: str, path: Path, key: str, what: str, directory: bool = True) -> Path:
    """The absolute path of a file named in the campaign: it must exist and be a regular file
    (or, where ``directory``, a directory: an OpenFOAM postProcessing/<name>)."""
    if not rel or any(ord(c) < 32 for c in rel):
        raise InputError(f"{what} name {rel!r} is empty or holds control characters", file=path,
                         key=key)
    try:
        file = (path.parent / rel).resolve()
        st = file.stat()
    except FileNotFoundError:
        raise InputError(f"{what} {rel!r} not found (looked for {path.parent / rel})",
                         file=path, key=key) from None
    except RuntimeError as exc:  # Python 3.11: a symlink loop
        raise InputError(f"{what} {rel!r}: {exc}", file=path, key=key) from None
    except OSError as exc:
        raise InputError(f"{what} {rel!r}: {exc.strerror or exc}", file=path, key=key) from None
    if not (stat.S_ISREG(st.st_mode) or (directory and stat.S_ISDIR(st.st_mode))):
        kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a pipe (FIFO)"
                if stat.S_ISFIFO(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode)
                or stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode)
                else "not a regular file")
        raise InputError(f"{what} {rel!r} is {kind} ({file}); expected a regular file"
                         + (" or an OpenFOAM postProcessing/<name> directory" if directory
                            else ""), file=path, key=key)
    return file


def check_label(label: str, path=None, key: str | None = None) -> str:
    """Return a run label if it can be one: text without control characters or ``;``.

    A label is free text in tables and plots; it becomes a file name only through
    :func:`pmmkit.outputs.safe_filename`, so separators and ``..`` are harmless. Control
    characters (a NUL, a line break) cannot be written to the tables, and ``;`` separates the
    run labels in derivatives.csv.

    Raises
    ------
    InputError
        Naming the file and key.
    """
    bad = sorted({c for c in label if ord(c) < 32 or ord(c) == 127 or c == ";"})
    if bad or not label.strip():
        what = ("is empty" if not label.strip() else
                "contains " + ", ".join(repr(c) for c in bad))
        raise InputError(f"run label {label!r} {what}: a label is one line of text without "
                         "';' (give label = \"...\")", file=path, key=key)
    return label


def _parse_condition(table: Mapping, ship: Ship, path) -> Condition:
    _validate.check_keys(table, _CONDITION_KEYS, file=path, prefix="condition.",
                         where="[condition]")
    U = _number(table, "U", path, "condition", positive=True, unit="m/s")
    depth = _number(table, "depth", path, "condition", positive=True, unit="m")
    if depth is not None and depth <= ship.T:
        raise InputError(f"depth {depth:g} m is not larger than the draught T = {ship.T:g} m",
                         file=path, key="condition.depth")
    waves = None
    if "waves" in table:
        w = _validate.as_table(table["waves"], "condition.waves", path)
        _validate.check_keys(w, _WAVE_KEYS, file=path, prefix="condition.waves.",
                             where="condition.waves")
        if "height" not in w:
            raise InputError("missing key 'height' (m) in condition.waves", file=path,
                             key="condition.waves.height")
        given = [k for k in ("length", "period", "omega") if k in w]
        if len(given) != 1:
            raise InputError("give exactly one of length (m), period (s) or omega (rad/s) in "
                             f"condition.waves (got {', '.join(given) or 'none'})", file=path,
                             key="condition.waves")
        where = "condition.waves"
        waves = Waves(height=_number(w, "height", path, where, positive=True, unit="m"),
                      length=_number(w, "length", path, where, positive=True, unit="m"),
                      period=_number(w, "period", path, where, positive=True, unit="s"),
                      omega=_number(w, "omega", path, where, positive=True, unit="rad/s"),
                      heading=_number(w, "heading", path, where, default=180.0, at_most=360.0,
                                      unit="deg"))
        # Breaking (H/h > 0.78) or too steep (Miche) waves are refused, not analysed quietly.
        verdict = waves.regular(depth, ship.g).verdict(U)
        if verdict.errors:
            raise InputError("non-physical waves: " + "; ".join(verdict.errors), file=path,
                             key="condition.waves")
        for msg in verdict.warnings:
            warnings.warn(f"{path}: condition.waves: {msg}", PmmkitWarning, stacklevel=3)
    name = table.get("name", "unnamed condition")
    if not isinstance(name, str):
        raise InputError(f"expected a string, got {name!r}", file=path, key="condition.name")
    return Condition(name=name, U=U, depth=depth, waves=waves, g=ship.g)


def _parse_channels(value, where: str, path) -> dict:
    return normalise_channels(_validate.as_table(value, where, path), file=path, key=where)


def _parse_analysis(value, path) -> dict:
    table = _validate.as_table(value, "analysis", path)
    _validate.check_keys(table, tuple(ANALYSIS_KEYS), file=path, prefix="analysis.",
                         where="[analysis]")
    out = {}
    for key, val in table.items():
        typ, choices = ANALYSIS_KEYS[key]
        full = f"analysis.{key}"
        if typ is int:
            top = {"steady_order": STEADY_MAX_ORDER,
                   "steady_speed_order": STEADY_MAX_SPEED_ORDER}.get(key)
            out[key] = _validate.integer(val, full, path, minimum=0, maximum=top)
        elif typ is bool:
            out[key] = _validate.boolean(val, full, path)
        elif typ is float:  # a range: |beta|, |delta| in deg, |r'| = L/|R|
            if not (_validate.is_number(val) and val > 0):
                unit = "r' = L/R" if key == "yaw_rate_max" else "deg"
                raise InputError(f"expected a positive number ({unit}), got {val!r}", file=path,
                                 key=full)
            out[key] = float(val)
        else:
            out[key] = _validate.choice(val, full, path, choices=choices)
    if "harmonics" in out and out["harmonics"] < 3:
        raise InputError(f"harmonics must be at least 3, got {out['harmonics']}", file=path,
                         key="analysis.harmonics")
    return out


def _parse_format(value, where: str, path) -> dict:
    if isinstance(value, str):
        return {"layout": value}
    table = _validate.as_table(value, where, path)
    _validate.check_keys(table, _FORMAT_KEYS, file=path, prefix=f"{where}.", where=f"[{where}]")
    out = {}
    for k in _FORMAT_KEYS:
        if k == "coefficients" and k in table:
            out[k] = check_reference(table[k], file=path, key=f"{where}.coefficients")
        elif k in table:
            out[k] = _string(table, k, path, where)
    if "decimal" in out and out["decimal"] not in (".", ","):
        raise InputError(f"decimal must be '.' or ',', got {out['decimal']!r}", file=path,
                         key=f"{where}.decimal")
    return out


def check_kind_keys(table: Mapping, kind: str, common, required, optional, where: str,
                    path) -> list[str]:
    """Check the keys of a run (or a plan's test) of a test kind; return the keys present.

    ``required`` holds keys or ``"a|b"`` alternatives (exactly one of them); unknown keys,
    a missing requirement or two alternatives are an InputError naming ``where.key``.
    """
    valid = list(common) + [k for r in required for k in r.split("|")] + list(optional)
    _validate.check_keys(table, valid, file=path, prefix=f"{where}.",
                         where=f"{where} (kind {kind})")
    keys = []
    for req in required:
        alts = req.split("|")
        present = [a for a in alts if a in table]
        if not present:
            raise InputError(f"{where} (kind {kind}) needs {' or '.join(repr(a) for a in alts)}",
                             file=path, key=f"{where}.{alts[0]}")
        if len(present) > 1:
            many = "not both" if len(alts) == 2 else "not several"
            raise InputError(f"{where}: give {' or '.join(alts)}, {many}", file=path,
                             key=f"{where}.{present[1]}")
        keys.append(present[0])
    return keys + [k for k in optional if k in table]


def _parse_run(i: int, value, condition: Condition, channels: dict, fmt: dict, path) -> Run:
    where = f"runs[{i + 1}]"
    table = _validate.as_table(value, where, path)
    kind = _string(table, "kind", path, where, choices=RUN_KINDS)
    if kind is None:
        raise InputError(f"missing key 'kind' in {where}; expected one of {', '.join(RUN_KINDS)}",
                         file=path, key=f"{where}.kind")
    required, optional = _KIND_KEYS[kind]
    check_kind_keys(table, kind, _COMMON_KEYS, required, optional, where, path)
    if "file" not in table:
        raise InputError(f"missing key 'file' in {where} (a record file or an OpenFOAM "
                         "postProcessing/<name> directory)", file=path, key=f"{where}.file")
    rels = table["file"]
    if isinstance(rels, list):
        if not rels or not all(isinstance(r, str) and r for r in rels):
            raise InputError(f"expected a file name or a non-empty list of file names (the "
                             f"patches of one run), got {rels!r}", file=path,
                             key=f"{where}.file")
        if len(set(rels)) != len(rels):
            raise InputError(f"the same file is named twice in {rels!r}", file=path,
                             key=f"{where}.file")
    else:
        rels = [_string(table, "file", path, where)]
    # each a regular file or a directory (never a pipe or device), resolvable
    files = [_input_path(rel, path, f"{where}.file", "run file") for rel in rels]
    file = files[0]
    sheet = _sheet(table, files, path, where)

    U = _number(table, "U", path, where, positive=True, unit="m/s", default=condition.U)
    if U is None:
        raise InputError(f"{where} has no speed: give U in the run or in [condition]", file=path,
                         key=f"{where}.U")
    omega = _number(table, "omega", path, where, positive=True, unit="rad/s")
    period = _number(table, "period", path, where, positive=True, unit="s")
    if period is not None:
        omega = 2.0 * math.pi / period
    sway = kind == "pure_sway"  # a yaw drive cannot reach psia = 90 deg (broadside)
    amplitude = _number(table, "amplitude", path, where, positive=True,
                        below=None if sway else 90.0, unit="m" if sway else "deg")
    if "t_start" in table and "skip_periods" in table:
        raise InputError(f"{where}: give skip_periods or t_start, not both", file=path,
                         key=f"{where}.t_start")
    t_start = _number(table, "t_start", path, where, unit="s")
    t_end = _number(table, "t_end", path, where, unit="s")
    if t_start is not None and t_end is not None and t_end <= t_start:
        raise InputError(f"t_end ({t_end:g} s) must be after t_start ({t_start:g} s)", file=path,
                         key=f"{where}.t_end")
    skip = _number(table, "skip_periods", path, where, default=1.0)
    if skip < 0:
        raise InputError(f"skip_periods must be >= 0, got {skip:g}", file=path,
                         key=f"{where}.skip_periods")
    moment_point = None
    if "moment_point" in table:
        mp = table["moment_point"]
        if (not isinstance(mp, list) or len(mp) not in (2, 3)
                or not all(_validate.is_number(c) for c in mp)):
            raise InputError(f"expected [x, y] or [x, y, z] of finite numbers in m, got {mp!r}",
                             file=path,
                             key=f"{where}.moment_point")
        moment_point = tuple(float(c) for c in mp) + (0.0,) * (3 - len(mp))
    label = _string(table, "label", path, where, default=None) or ""  # "": _default_labels

    run_channels = dict(channels)
    if "channels" in table:
        run_channels.update(_parse_channels(table["channels"], f"{where}.channels", path))
    loader = dict(fmt)
    if "format" in table:
        own = _parse_format(table["format"], f"{where}.format", path)
        if "coefficients" in own and "coefficients" in loader:
            own["coefficients"] = {**loader["coefficients"], **own["coefficients"]}
        loader.update(own)
    if run_channels:
        loader["channels"] = run_channels
    if sheet is not None:
        loader["sheet"] = sheet

    drift = _number(table, "drift", path, where, default=0.0, at_most=90.0, unit="deg")
    if abs(drift) >= LARGE_DRIFT_DEG:
        warnings.warn(f"{path}: {where}.drift = {drift:g} deg: at |beta| >= {LARGE_DRIFT_DEG:g} "
                      "deg the flow is cross-flow dominated (at 90 deg the model moves sideways, "
                      "u = 0); the polynomial manoeuvring terms fitted here are not meant for "
                      "such angles (a sign or unit error? the drift is in deg)", PmmkitWarning,
                      stacklevel=3)
    return Run(
        index=i, label=label, kind=kind, file=file, U=U,
        drift=drift,
        amplitude=amplitude, omega=omega, skip_periods=skip, t_start=t_start, t_end=t_end,
        t0=_number(table, "t0", path, where, default=0.0, unit="s"),
        forces=_string(table, "forces", path, where, choices=FORCE_ORIGINS, default="hydrodynamic"),
        frame=_string(table, "frame", path, where, choices=FRAMES, default="body"),
        moment_point=moment_point,
        rudder=_number(table, "rudder", path, where, default=0.0, at_most=90.0, unit="deg"),
        radius=_number(table, "radius", path, where, nonzero=True, unit="m"),
        loader=loader, files=tuple(files), rudder_given="rudder" in table,
    )


def _parse_table(i: int, value, condition: Condition, path) -> Table:
    # deferred: the summary-table reader pulls scipy.stats and pandas (records need neither)
    from pmmkit.io.tables import PHASE_CONVENTIONS, TABLE_TYPES, VALUES, normalise_table_channels

    where = f"tables[{i + 1}]"
    table = _validate.as_table(value, where, path)
    _validate.check_keys(table, TABLE_KEYS, file=path, prefix=f"{where}.", where=where)
    typ = _string(table, "type", path, where, choices=TABLE_TYPES)
    if typ is None:
        raise InputError(f"missing key 'type' in {where}; expected one of "
                         f"{', '.join(TABLE_TYPES)}", file=path, key=f"{where}.type")
    if "file" not in table:
        raise InputError(f"missing key 'file' in {where} (the table file)", file=path,
                         key=f"{where}.file")
    rel = _string(table, "file", path, where)
    file = _input_path(rel, path, f"{where}.file", "table file", directory=False)
    sheet = _sheet(table, [file], path, where)
    kinds = STATIC_KINDS if typ == "static" else PERIODIC_KINDS
    if typ == "static":
        for k in ("phase_convention", "displacement_phase", "yaw_mechanism"):
            if k in table:
                raise InputError(f"{k} is for harmonics tables; a static table has no "
                                 "harmonics", file=path, key=f"{where}.{k}")
    if "phase_convention" in table and "displacement_phase" in table:
        raise InputError(f"{where}: give phase_convention or displacement_phase, not both",
                         file=path, key=f"{where}.displacement_phase")
    channels = normalise_table_channels(_validate.as_table(table.get("channels", {}),
                                                          f"{where}.channels", path),
                                       file=path, key=f"{where}.channels")
    decimal = _string(table, "decimal", path, where, choices=(".", ","), default=".")
    return Table(index=i, type=typ, file=file,
                 values=_string(table, "values", path, where, choices=VALUES),
                 phase_convention=_string(table, "phase_convention", path, where,
                                          choices=tuple(PHASE_CONVENTIONS)),
                 displacement_phase=_number(table, "displacement_phase", path, where,
                                            at_most=360.0, unit="deg"),
                 kind=_string(table, "kind", path, where, choices=kinds),
                 label=_string(table, "label", path, where),
                 channels=channels, delimiter=_string(table, "delimiter", path, where),
                 decimal=decimal, default_U=condition.U,
                 yaw_mechanism=_string(table, "yaw_mechanism", path, where,
                                       choices=YAW_MECHANISMS),
                 forces=_string(table, "forces", path, where, choices=FORCE_ORIGINS),
                 sheet=sheet)
