"""The one entry point: :func:`load_record`."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from pmmkit.errors import InputError
from pmmkit.io import delimited, dualsphysics, openfoam, starccm
from pmmkit.io.detect import ALIASES, LAYOUTS, detect_from_bytes, detect_from_names
from pmmkit.io.parts import sum_parts
from pmmkit.io.spec import normalise_channels
from pmmkit.io.text import read_mapped
from pmmkit.io.workbook import SheetTable, is_workbook
from pmmkit.kinds import FORCE_PARTS, FRAMES
from pmmkit.record import ForceRecord

__all__ = ["load_record"]

# FORCE_KINDS: which part of a CFD force to read (pmmkit.kinds.FORCE_PARTS)
FORCE_KINDS = FORCE_PARTS


def load_record(path, *, layout: str | None = None, channels=None, delimiter: str | None = None,
                decimal: str = ".", frame: str = "body", moment_point=(0.0, 0.0, 0.0),
                force_kind: str = "total", coefficients=None,
                rho: float | None = None, sheet: str | int | None = None) -> ForceRecord:
    """Load a force record (forces, moments, motions) from a file or OpenFOAM directory.

    Parameters
    ----------
    path : str or Path, or a list of them
        A delimited/STAR-CCM+/DualSPHysics/OpenFOAM ``.dat`` file, a workbook (.xlsx, .xlsm,
        .xlsb, .xls, .ods: one sheet, read as a text table, :mod:`pmmkit.io.workbook`), or an
        OpenFOAM ``postProcessing/<name>/`` directory (one sub-directory per start time). A
        list of paths (the hull, rudder and propeller patches written by separate function
        objects) loads each with the same options and sums them on their common time base
        (:func:`pmmkit.io.parts.sum_parts`); the record keeps each in ``record.parts``.
    layout : str, optional
        One of :data:`pmmkit.io.LAYOUTS` (or ``"openfoam"``); None detects it from the header.
    channels : mapping, optional
        Quantity (``"time"``, ``"X"`` ... ``"rpm"``) -> column name or :class:`ChannelSpec`
        (column and/or unit). Quantities not given use the layout's default columns.
    delimiter : str, optional
        Column delimiter of delimited files (``","``, ``";"``, ``"\\t"``, ``"whitespace"``);
        sniffed when None.
    decimal : {".", ","}
        Decimal mark of the numbers.
    frame : {"body", "earth"}
        Axes the forces in the file are given in (recorded; not transformed here).
    moment_point : tuple of float
        (x, y, z) the moments in the file are about, m; an OpenFOAM CofR overrides the default.
    force_kind : {"total", "pressure", "viscous"}
        For CFD layouts that split forces: which part becomes X, Y, Z, K, M, N.
    coefficients : mapping, optional
        Reference values of OpenFOAM forceCoeffs files the header does not state: rhoInf
        (kg/m^3), magUInf (m/s), lRef (m), Aref (m^2), CofR (m), the directions dragDir,
        sideDir, liftDir, rollAxis, pitchAxis, yawAxis (see :mod:`pmmkit.io.foamcoeffs`).
    rho : float, optional
        Density for forceCoeffs files when rhoInf is given nowhere else (a campaign passes
        its ``[ship] rho``), kg/m^3.
    sheet : str or int, optional
        The sheet of a workbook: its name or 0-based index (default the first sheet).

    Returns
    -------
    ForceRecord
        SI values: time s, forces N, moments N m, positions m, angles rad, velocities m/s,
        rates rad/s, rpm 1/min; provenance with layout, columns, source units, restart
        segments, duplicates and NaN rows dropped.

    Raises
    ------
    InputError
        Unreadable path, unknown layout or unit, missing mapped column, non-numeric cell,
        time going backwards, empty file (each naming the file, and line/column where known).
    """
    if isinstance(path, (list, tuple)):
        if not path:
            raise InputError("an empty list of files was given")
        kw = dict(layout=layout, channels=channels, delimiter=delimiter, decimal=decimal,
                  frame=frame, moment_point=moment_point, force_kind=force_kind,
                  coefficients=coefficients, rho=rho, sheet=sheet)
        if len(path) == 1:
            return load_record(path[0], **kw)
        return sum_parts([(Path(q), load_record(q, **kw)) for q in path])
    p = Path(path)
    file = str(p)
    if force_kind not in FORCE_KINDS:
        raise InputError(f"force_kind must be one of {', '.join(FORCE_KINDS)}, got "
                         f"{force_kind!r}", file=file)
    if frame not in FRAMES:
        raise InputError(f"frame must be 'body' or 'earth', got {frame!r}", file=file)
    try:
        mp = tuple(float(v) for v in moment_point)
    except (TypeError, ValueError):
        mp = ()
    if len(mp) != 3:
        raise InputError(f"moment_point must be three numbers (x, y, z) in m, got "
                         f"{moment_point!r}", file=file)
    specs = normalise_channels(channels, file=file)
    lay = None
    if layout is not None:
        lay = ALIASES.get(str(layout).lower(), str(layout).lower())
        if lay not in LAYOUTS and lay != "openfoam":
            raise InputError(f"unknown layout {layout!r}; expected one of "
                             f"{', '.join(LAYOUTS)}", file=file)
    if not p.exists():
        raise InputError("no such file or directory", file=p)
    kw = dict(specs=specs, frame=frame, moment_point=mp, force_kind=force_kind)
    if not p.is_dir() and is_workbook(p):
        return _load_sheet(p, sheet, lay, layout, decimal, specs, kw)
    if sheet is not None:
        raise InputError(f"sheet {sheet!r} is for workbooks (.xlsx, .xls, .ods); this is not "
                         "one", file=p)
    if p.is_dir():
        if lay is not None and not lay.startswith("openfoam"):
            raise InputError(f"layout {layout!r} needs a file, but this is a directory", file=p)
        record = openfoam.load(p, **kw, layout=None if lay in (None, "openfoam") else lay,
                               coefficients=coefficients, rho=rho)
    else:
        # mapped, not copied (the parser reads it in place); unmapped when the table goes
        buf = read_mapped(p)
        table = None
        if lay is None:
            lay, table = detect_from_bytes(p, buf, delimiter=delimiter, decimal=decimal)
        if lay.startswith("openfoam"):
            record = openfoam.load(p, **kw, layout=None if lay == "openfoam" else lay,
                                   coefficients=coefficients, rho=rho)
        else:
            mod = {"delimited": delimited, "starccm": starccm, "dualsphysics": dualsphysics}[lay]
            record = mod.load(p, delimiter=delimiter, decimal=decimal, buf=buf, table=table, **kw)
    return _apply_scales(record, specs)


def _load_sheet(p: Path, sheet, lay, layout, decimal, specs, kw) -> ForceRecord:
    """A record in one sheet of a workbook, read as the text layouts read a file; errors name
    the sheet and the cell."""
    table = SheetTable.from_file(p, sheet=sheet, decimal=decimal)
    with table.located():
        if lay is None:
            lay = detect_from_names(table.names)
        if lay.startswith("openfoam"):
            raise InputError(f"layout {layout!r} is a directory or .dat file of OpenFOAM, not a "
                             "sheet of a workbook", file=p, sheet=table.sheet)
        mod = {"delimited": delimited, "starccm": starccm, "dualsphysics": dualsphysics}[lay]
        return _apply_scales(mod.load(p, decimal=decimal, table=table, **kw), specs)


def _apply_scales(record: ForceRecord, specs) -> ForceRecord:
    """Multiply channels by their ChannelSpec.scale (axis flips of z-up solvers), noted."""
    scaled = {q: s.scale for q, s in specs.items() if s.scale != 1.0 and q in record.channels}
    if not scaled:
        return record
    notes = tuple(f"{q} multiplied by {f:g} (channels scale)" for q, f in scaled.items())
    prov = replace(record.provenance, notes=record.provenance.notes + notes)
    return replace(record.with_channels(**{q: record.channels[q] * f for q, f in scaled.items()}),
                   provenance=prov)
