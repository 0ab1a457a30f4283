"""Force records: time histories of forces, moments and motions, with their provenance.

A :class:`ForceRecord` is what every loader returns and every analysis consumes. Values are SI
(s, N, N m, m, rad, m/s, rad/s); the units the file used are kept in the provenance. Time is
float64 and strictly increasing; non-uniform steps are kept as they are, never resampled.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from pmmkit.errors import InputError
from pmmkit.kinds import FRAMES

__all__ = ["ForceRecord", "Provenance", "FORCE_CHANNELS", "MOTION_CHANNELS", "CHANNELS",
           "SI_UNITS", "time_word"]

FORCE_CHANNELS = ("X", "Y", "N", "Z", "K", "M")
MOTION_CHANNELS = ("x", "y", "psi", "u", "v", "r", "delta", "rpm")
CHANNELS = FORCE_CHANNELS + MOTION_CHANNELS
# SI unit of each channel after loading.
SI_UNITS = {"time": "s", "X": "N", "Y": "N", "Z": "N", "N": "N m", "K": "N m", "M": "N m",
            "x": "m", "y": "m", "psi": "rad", "u": "m/s", "v": "m/s", "r": "rad/s",
            "delta": "rad", "rpm": "1/min"}


def time_word(time_unit: str = "s") -> str:
    """The unit written after times and durations in messages: ``"s"``, or ``"iterations"``
    for a time axis that counts a steady solver's iterations (``Provenance.time_unit``)."""
    return "iterations" if time_unit == "iteration" else "s"


@dataclass(frozen=True)
class Provenance:
    """Where a record came from and what was done to it on loading.

    Attributes
    ----------
    file : str
        File or directory read.
    layout : str
        Layout detected (or forced): ``delimited``, ``openfoam-force-dat``,
        ``openfoam-forces-dat``, ``starccm``, ``dualsphysics`` ...
    columns : dict
        Channel -> source column name in the file.
    source_units : dict
        Channel -> unit as given in the file (before conversion to SI).
    segments : tuple of float
        Start times of the restart segments merged (one entry when there was no restart).
    duplicates_dropped : int
        Rows dropped because a later row (or segment) had the same or an earlier time.
    nan_rows : int
        Rows with a missing/NaN value in a used channel (dropped).
    notes : tuple of str
        Anything else worth telling the user.
    time_unit : str
        ``"s"``, or ``"iteration"`` when the time axis is a steady solver's iteration count
        (time stamps are then iterations, not seconds; see docs/io.md).
    parts : tuple of str
        For a record summed from several files (patches written by separate function
        objects): ``"<name>: <file>"`` of each part, in order; empty otherwise.
    line_at : callable or None
        ``line_at(t)`` -> the 1-based line of the file that holds the sample at time ``t`` (s),
        for messages that point into the file; None when the record has no single file
        (restarts, parts) or its reader does not know the lines.
    """

    file: str = ""
    layout: str = ""
    columns: Mapping[str, str] = field(default_factory=dict)
    source_units: Mapping[str, str] = field(default_factory=dict)
    segments: tuple[float, ...] = ()
    duplicates_dropped: int = 0
    nan_rows: int = 0
    notes: tuple[str, ...] = ()
    time_unit: str = "s"
    parts: tuple[str, ...] = ()
    line_at: object = field(default=None, compare=False, repr=False)


@dataclass(frozen=True, eq=False)
class ForceRecord:
    """Time history of forces/moments (and optionally motions) of one run.

    Parameters
    ----------
    time : ndarray, shape (n,)
        Time, s; float64, strictly increasing.
    channels : mapping of str to ndarray, shape (n,)
        SI values of the channels present, keyed by :data:`CHANNELS` names.
    frame : {"body", "earth"}
        Axes the forces are given in.
    moment_point : tuple of float
        (x, y, z) of the point the moments are about, m, in ``frame`` axes; (0, 0, 0) is O.
    provenance : Provenance
    parts : mapping of str to ForceRecord
        For a record summed from several files (hull, rudder, propeller written by separate
        function objects): each part on the common time base, by name; empty otherwise.
    """

    time: np.ndarray
    channels: Mapping[str, np.ndarray]
    frame: str = "body"
    moment_point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    provenance: Provenance = field(default_factory=Provenance)
    parts: Mapping[str, "ForceRecord"] = field(default_factory=dict)

    def __post_init__(self):
        t = np.ascontiguousarray(self.time, dtype=np.float64)
        object.__setattr__(self, "time", t)
        where = self.provenance.file or None
        if t.ndim != 1:
            raise InputError("time must be one-dimensional", file=where)
        if self.frame not in FRAMES:
            raise InputError(f"frame must be 'body' or 'earth', got {self.frame!r}", file=where)
        chans = {}
        for name, values in self.channels.items():
            if name not in CHANNELS:
                raise InputError(f"unknown channel {name!r}; expected one of {', '.join(CHANNELS)}",
                                 file=where)
            v = np.ascontiguousarray(values, dtype=np.float64)
            if v.shape != t.shape:
                raise InputError(f"channel {name!r} has {v.size} samples but time has {t.size}",
                                 file=where)
            chans[name] = v
        object.__setattr__(self, "channels", chans)
        if t.size and not np.all(np.isfinite(t)):
            raise InputError("time has non-finite values", file=where)
        # (compared, not differenced: no new array of the record's length; t is finite here,
        # so t[i + 1] <= t[i] exactly when t[i + 1] - t[i] <= 0)
        if t.size > 1 and not bool(np.all(t[1:] > t[:-1])):
            bad = np.flatnonzero(t[1:] <= t[:-1])
            if bad.size:
                i = int(bad[0])
                raise InputError(f"time is not strictly increasing at sample {i + 1}: "
                                 f"t = {t[i]:.9g} s then {t[i + 1]:.9g} s", file=where)

    # -- access ----------------------------------------------------------------------
    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self.channels[name]
        except KeyError:
            raise InputError(f"record has no channel {name!r}; channels present: "
                             + ", ".join(self.channels),
                             file=self.provenance.file or None) from None

    def __contains__(self, name: str) -> bool:
        return name == "time" or name in self.channels

    def __len__(self) -> int:
        return int(self.time.size)

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.time.size)

    @property
    def duration(self) -> float:
        """Time span covered, s."""
        return float(self.time[-1] - self.time[0]) if self.time.size > 1 else 0.0

    @property
    def dt_min(self) -> float:
        """Smallest time step, s (nan for fewer than 2 samples)."""
        return float(np.diff(self.time).min()) if self.time.size > 1 else float("nan")

    @property
    def dt_max(self) -> float:
        """Largest time step, s (nan for fewer than 2 samples)."""
        return float(np.diff(self.time).max()) if self.time.size > 1 else float("nan")

    @property
    def is_uniform(self) -> bool:
        """True when all steps agree to 1e-6 relative."""
        if self.time.size < 3:
            return True
        dt = np.diff(self.time)
        return bool(np.ptp(dt) <= 1e-6 * abs(dt.mean()))

    def window(self, t_start: float | None = None, t_end: float | None = None) -> "ForceRecord":
        """The samples with ``t_start <= t <= t_end`` (either bound optional)."""
        mask = np.ones(self.time.shape, dtype=bool)
        if t_start is not None:
            mask &= self.time >= t_start
        if t_end is not None:
            mask &= self.time <= t_end
        return replace(self, time=self.time[mask],
                       channels={k: v[mask] for k, v in self.channels.items()})

    def with_channels(self, **channels: np.ndarray) -> "ForceRecord":
        """A copy with channels added or replaced (SI values)."""
        new = dict(self.channels)
        new.update(channels)
        return replace(self, channels=new)

    def to_frame(self):
        """The record as a pandas DataFrame indexed by time (s)."""
        # deferred: pandas (~0.3 s) only when a record is turned into a frame
        import pandas as pd

        return pd.DataFrame(self.channels, index=pd.Index(self.time, name="time"))

    def require(self, *names: str, minimum_samples: int = 0, purpose: str = "the analysis") -> None:
        """Raise a clear error if channels are missing or there are too few samples."""
        missing = [n for n in names if n not in self.channels]
        where = self.provenance.file or None
        if missing:
            raise InputError(f"{purpose} needs channel(s) {', '.join(missing)}; the record has "
                             + (", ".join(self.channels) or "none"), file=where)
        if self.n_samples < minimum_samples:
            raise InputError(f"{self.n_samples} samples, fewer than the {minimum_samples} that "
                             f"{purpose} needs", file=where)
