"""OpenFOAM ``forces`` function-object output.

Layouts ``openfoam-force-dat`` and ``openfoam-forces-dat``.

Formats, as written by the function object's source and seen in real output files (stored public
copies, read for this module):

``openfoam-force-dat`` (OpenCFD/ESI releases, ``forces.C`` ``writeIntegratedHeader``: separate
``force.dat`` and ``moment.dat``)::

    # Force
    # CofR                : (2.929541e+00 0.000000e+00 2.000000e-01)
    #
    # Time          total_x total_y total_z  pressure_x pressure_y pressure_z  viscous_x ...
    0.01            -7.014619e+03 -5.073950e+01 ...

  The v1806-v2112 files put each vector in parentheses, in the header
  (``(total_x total_y total_z)``) and in the data (``(1.5e-03 1.1e-06 1.1e-03)``); v2206+ (e.g. a
  v2412 case) write bare columns. An optional ``porous_x porous_y porous_z`` group follows.
  Examples read: OpenFOAM_HMM ``src/functionObjects/forces/forces/forces.C``; force.dat files of
  public cases (a Series 60 catamaran, an airfoil, a v2112 case shown in a README).

``openfoam-forces-dat`` (OpenFOAM Foundation releases and OpenFOAM <= 2.4, one ``forces.dat``)::

    # Forces
    # CofR       : (4.974613e-01 -1.671896e-02 1.250000e-01)
    # Time       forces(pressure viscous porous)  moments(pressure viscous porous)
    10    ((-2.2e+02 1.19e+02 -3.5e-16) (2.09e+00 -1.41e+00 -5.0e-19) (0 0 0)) ((...) (...) (...))

  ``moment(...)`` or ``moments(...)``; two vectors per group (``forces(pressure viscous)``) when the
  case has no porosity (Foundation ``forcesBase.C``, 2024), three otherwise; moving-CofR variants
  put a ``CofR`` vector column before the forces. When a local coordinate system is used, every
  time has a second line with the local-axes values (header ``localForces(...)``); those lines are
  skipped. Examples read: OpenFOAM-dev ``forcesBase.C``/``forces.C``; fluidfoam's sample
  ``postProcessing/forces/{0,100}/forces.dat`` (two start times that overlap, 110-130 s).

A path may be a ``postProcessing/<name>/`` directory (one sub-directory per start time: ``0``,
``12.5`` ...), one start-time directory, or one ``.dat`` file (a ``force.dat`` brings its sibling
``moment.dat``). When a file already exists, OpenFOAM writes the new run to ``force_<time>.dat``
next to it; such files are later segments of the same directory. Restarts are merged with the
rules of :mod:`pmmkit.io.assemble` (a later segment wins where times overlap). For the same
reason a run can leave ``force.dat`` next to ``moment_0.dat``: a force file without the moment
file of its name is paired with the one unpaired moment file of its directory that has identical
time stamps (:func:`_pair_orphans`; refused when none or several match). Binned forces
(``forces_bins.dat``, ``forceBin.dat`` ...) are skipped with a note; forceCoeffs files
(``coefficient.dat``, ``forceCoeffs.dat``, layout ``openfoam-coefficients``, converted by
:mod:`pmmkit.io.foamcoeffs`) are read when the directory holds no forces files, else skipped with
a note. Steady solvers' iteration-count time is detected
(:func:`pmmkit.io.assemble.iteration_time`).

X, Y, Z are the x, y, z components of the force; K, M, N those of the moment, about the CofR of
the header, which becomes the record's ``moment_point`` (the moments are not transferred here).
``force_kind`` picks the ``total`` (default; pressure + viscous (+ porous) summed when the file has
no total), ``pressure`` or ``viscous`` part. Columns can be mapped explicitly by the names
``force.total_x`` ... ``moment.viscous_z`` (new layout) or ``forces.pressure_x`` ...
``moments.porous_z`` (old layout).
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pmmkit.errors import InputError, PmmkitWarning
from pmmkit.io import foamcoeffs
from pmmkit.io.assemble import Segment, build_record
from pmmkit.io.spec import ChannelSpec
from pmmkit.io.text import TextTable, decode, line_classes, read_bytes
from pmmkit.kinds import FORCE_PARTS
from pmmkit.record import ForceRecord
from pmmkit.units import QUANTITY_DIMENSION, parse_unit, unit_factor

__all__ = ["LAYOUT_NEW", "LAYOUT_OLD", "LAYOUT_COEFFS", "load", "sniff_file", "find_segments",
           "parse_dat"]

LAYOUT_NEW = "openfoam-force-dat"
LAYOUT_OLD = "openfoam-forces-dat"
LAYOUT_COEFFS = foamcoeffs.LAYOUT
FORCE_KINDS = FORCE_PARTS  # which part of a CFD force (pmmkit.kinds)
_XYZ = ("x", "y", "z")
_FILE_RE = re.compile(r"^(force|moment|forces|coefficient|forceCoeffs)(?:_(.+))?\.dat$")
# file name -> role; forceCoeffs.dat (Foundation) and coefficient.dat (OpenCFD) are one role
_ROLE = {"force": "force", "moment": "moment", "forces": "forces", "coefficient": "coefficient",
         "forceCoeffs": "coefficient"}
# Binned forces (binData): Foundation forces_bins.dat / forceCoeffs_bins.dat, OpenCFD
# forceBin.dat, momentBin.dat and CdBin.dat ... CmYawBin.dat (and their _<time> reruns).
_BINS_RE = re.compile(r"^(?:forces_bins|forceCoeffs_bins|forceBin|momentBin|"
                      r"(?:Cd|Cs|Cl|CmRoll|CmPitch|CmYaw)Bin)(?:_.+)?\.dat$")
_COFR_RE = re.compile(r"#\s*CofR\s*:?\s*\(([^)]*)\)")
_GROUP_RE = re.compile(r"(localForces|localMoments|forces|moments?|CofR)\s*(?:\(([^)]*)\))?",
                       re.I)
_PAREN = bytes.maketrans(b"()", b"  ")


@dataclass
class DatFile:
    """One parsed .dat file: named float64 columns (SI), CofR, and row line numbers."""

    path: str
    layout: str
    columns: dict[str, np.ndarray]
    cofr: tuple[float, float, float] | None
    lines: object  # callable -> ndarray of line numbers
    segment_rows: list[int] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    header: dict[str, str] = field(default_factory=dict)  # '# key : value' lines


def sniff_file(buf: bytes) -> str | None:
    """Layout of a .dat file from its header/data, or None if it is not a forces file."""
    head = buf[:65536]
    if b"#" not in head and b"((" not in head:
        return None  # cheap exit for ordinary CSV files
    text = decode(head)
    if re.search(r"(?m)^#\s*Time\b.*\bforces\s*\(", text) or \
            re.search(r"(?m)^\s*[-+0-9.eE]+\s+\(\(", text):
        return LAYOUT_OLD
    if re.search(r"(?m)^#\s*Time\b.*\btotal_x\b", text) or \
            re.search(r"(?m)^#\s*Time\b.*\bpressure_x\b", text):
        return LAYOUT_NEW
    if foamcoeffs.sniff(text):
        return LAYOUT_COEFFS
    return None


def _header_names_new(header: str) -> list[str]:
    toks = header.lstrip("#").replace("(", " ").replace(")", " ").split()
    if not toks or toks[0].lower() != "time":
        return []
    return ["time"] + toks[1:]


def _header_names_old(header: str) -> tuple[list[str], bool] | None:
    """Column names of an old-layout header, and whether local-system lines alternate."""
    body = header.lstrip("#").strip()
    if not body.lower().startswith("time"):
        return None
    names = ["time"]
    local = False
    for m in _GROUP_RE.finditer(body[4:]):
        word = m.group(1).lower()
        comps = [c for c in re.split(r"[\s,]+", m.group(2) or "") if c]
        if word == "cofr":
            names += [f"cofr_{a}" for a in _XYZ]
            continue
        if word.startswith("local"):
            local = True
            continue
        group = "forces" if word == "forces" else "moments"
        names += [f"{group}.{c}_{a}" for c in comps for a in _XYZ]
    return names, local


def _names_by_count(n: int) -> list[str] | None:
    """Old-layout names from the number of values on a data line (header missing)."""
    for k, comps in ((3, ("pressure", "viscous", "porous")), (2, ("pressure", "viscous"))):
        if n == 1 + 6 * k:
            return (["time"] + [f"forces.{c}_{a}" for c in comps for a in _XYZ]
                    + [f"moments.{c}_{a}" for c in comps for a in _XYZ])
    return None


def parse_dat(path: Path, *, kind: str) -> DatFile:
    """Parse one OpenFOAM force.dat / moment.dat / forces.dat file.

    Parameters
    ----------
    path : Path
    kind : {"force", "moment", "forces", "coefficient"}
        File role, from its name.

    Raises
    ------
    InputError
        Empty file, no data rows, header and data disagree, non-numeric values.
    """
    file = str(path)
    buf = read_bytes(path)
    if not buf or buf.isspace():
        raise InputError("file is empty (no header and no data rows)", file=file)
    # classify the lines of the header part only (the data rows are found by the parser);
    # the whole file when the head holds no data line
    head = buf[: 1 << 16]
    cut = head.rfind(b"\n") + 1 if len(buf) > len(head) else len(head)
    starts, kinds = line_classes(head[:cut] if cut else buf)
    if not np.any(kinds == 2):
        starts, kinds = line_classes(buf)
    data_idx = np.flatnonzero(kinds == 2)
    if data_idx.size == 0:
        raise InputError("no data rows (only the header)", file=file)
    first = int(data_idx[0])
    body_off = int(starts[first])
    header_lines = [decode(buf[starts[i]:(starts[i + 1] if i + 1 < starts.size else len(buf))])
                    .strip() for i in range(first) if kinds[i] == 1]
    header_text = "\n".join(header_lines)
    m = _COFR_RE.search(header_text)
    cofr = None
    if m:
        try:
            vals = [float(v) for v in m.group(1).replace(",", " ").split()]
        except ValueError:
            vals = []
        if len(vals) != 3:
            raise InputError(f"cannot read the CofR {m.group(0)!r}: expected three numbers",
                             file=file)
        cofr = (vals[0], vals[1], vals[2])
    values = {m.group(1): m.group(2).strip() for h in header_lines
              if (m := re.match(r"#\s*(\w+)\s*:\s*(.*?)\s*$", h))}
    if "bins" in values or re.search(r"(?im)^#\s*(force|force coefficient)s? bins", header_text):
        raise InputError("binned forces (the binData output of a forces/forceCoeffs function "
                         "object: the same forces split along a direction) are not a force "
                         "record; give the forces.dat / force.dat (or coefficient file) of the "
                         "same directory", file=file)
    time_headers = [h for h in header_lines if re.match(r"#\s*Time\b", h, re.I)]
    header = time_headers[-1] if time_headers else ""
    end_first = int(starts[first + 1]) if first + 1 < starts.size else len(buf)
    first_line = buf[body_off:end_first].translate(_PAREN).split()
    nvals = len(first_line)
    layout = {"forces": LAYOUT_OLD, "coefficient": LAYOUT_COEFFS}.get(kind, LAYOUT_NEW)
    notes: list[str] = []
    local = False
    if layout == LAYOUT_COEFFS:
        names = foamcoeffs.header_names(header)
        if not names:
            raise InputError(f"{foamcoeffs.DESCRIPTION}: no '# Time Cd Cl ...' header naming "
                             "the coefficient columns", file=file)
    elif layout == LAYOUT_NEW:
        names = _header_names_new(header)
        if not names:
            raise InputError("no '# Time ...' header naming the columns (expected e.g. '# Time "
                             "total_x total_y total_z pressure_x ...')", file=file)
    else:
        parsed = _header_names_old(header) if header else None
        names, local = parsed if parsed else (None, False)
        if not names or len(names) != nvals:
            guess = _names_by_count(nvals)
            if guess is None:
                raise InputError(f"cannot tell the columns: the header "
                                 f"{header or '(none)'!r} does not match the {nvals} values on "
                                 "the first data line", file=file, line=first + 1)
            if names:
                notes.append(f"{path.name}: header {header!r} does not match the data; "
                             "columns inferred from the number of values")
            names = guess
    if len(names) != nvals:
        raise InputError(f"the header names {len(names)} columns but the first data line has "
                         f"{nvals} values", file=file, line=first + 1)

    table = TextTable(file=file, names=names, units=None, delimiter=None, decimal=".",
                      header_line=first)
    # vectors in parentheses (v1806-v2112): blanked, same length (offsets, lines unchanged)
    table._buf = _paren_blanked(buf, body_off)
    table._body_offset = body_off
    # "# Time" header lines after the data began: files concatenated after a restart.
    later = []
    table._comment_at = buf.find(b"#", body_off)  # (the table need not look again)
    if table._comment_at >= 0:
        starts, kinds = line_classes(buf)
        later = [int(starts[i]) for i in np.flatnonzero(kinds == 1)
                 if starts[i] > body_off
                 and re.match(rb"#\s*Time\b", buf[starts[i]:starts[i] + 64].lstrip(), re.I)]
    cols = table.parse(names)
    if later:
        offs = table._data_line_offsets()
        rows = np.searchsorted(offs, np.asarray(later, np.int64))
        table.segment_rows = sorted(set(int(r) for r in rows if 0 < r < offs.size))
        notes.append(f"{path.name}: the '# Time' header is repeated {len(later)} time(s): "
                     "read as restart segment(s) appended to the file")
    if local:
        # Every time is written twice: global axes, then the local coordinate system.
        cols = {k: v[0::2] for k, v in cols.items()}
        lines_all = table.row_lines
        table_lines = lambda: lines_all()[0::2]  # noqa: E731
        notes.append(f"{path.name}: local-coordinate-system lines skipped (global axes used)")
        if table.segment_rows:
            table.segment_rows = [r // 2 for r in table.segment_rows]
    else:
        # (the file's text is not kept with the record: read again if a line is asked for)
        table_lines = table.lines_later(lambda: _paren_blanked(read_bytes(path), body_off))
    return DatFile(file, layout, cols, cofr, table_lines, table.segment_rows, notes, values)


def _paren_blanked(buf: bytes, body_off: int) -> bytes:
    """The text with the parentheses of vectors blanked when the data hold any."""
    return buf.translate(_PAREN) if buf.find(b"(", body_off) >= 0 else buf


def _as_float(name: str) -> float | None:
    try:
        return float(name)
    except ValueError:
        return None


@dataclass
class SegmentFiles:
    """The files of one start time: ``{"force": Path, "moment": Path}``, ``{"forces": Path}``
    or ``{"coefficient": Path}``; ``ignored`` lists (file, reason) of files of its directory
    that are not read (binned forces, forceCoeffs output next to forces output)."""

    start: float | None
    label: str
    files: dict[str, Path]
    order: tuple = ()
    ignored: list = field(default_factory=list)
    parsed: dict = field(default_factory=dict, repr=False)  # role -> DatFile, once parsed


def _scan_dir(d: Path) -> tuple[dict[str, dict[str, Path]], list[Path]]:
    """Forces files of one directory by suffix (``force_0.dat`` -> "0"), and its bins files."""
    groups: dict[str, dict[str, Path]] = {}
    bins: list[Path] = []
    for f in sorted(d.iterdir()):
        if not f.is_file():
            continue
        if _BINS_RE.match(f.name):
            bins.append(f)
            continue
        m = _FILE_RE.match(f.name)
        if m:
            groups.setdefault(m.group(2) or "", {})[_ROLE[m.group(1)]] = f
    return groups, bins


_BINS_REASON = ("binned forces (binData output: the same forces split along a direction), "
                "not read")


def _group_dir(d: Path, start: float | None) -> list[SegmentFiles]:
    groups, bins = _scan_dir(d)
    out = []
    ignored = [(f, _BINS_REASON) for f in bins]
    for suffix, files in groups.items():
        if "forces" in files and ("force" in files or "moment" in files):
            files = {k: v for k, v in files.items() if k != "forces"}
        if "coefficient" in files and len(files) > 1:
            ignored.append((files.pop("coefficient"), "forceCoeffs output next to the forces "
                            "output, not read (the forces files are)"))
        t_suffix = _as_float(suffix) if suffix else None
        label = f"{d.name}/{'_'.join(filter(None, ['*', suffix]))}" if suffix else d.name
        # An existing file makes OpenFOAM write force_<time>.dat: newer than the plain name.
        order = (start if start is not None else -np.inf, 1 if suffix else 0,
                 t_suffix if t_suffix is not None else 0.0, suffix)
        out.append(SegmentFiles(t_suffix if t_suffix is not None else start, label, files,
                                order))
    if out:
        out[0].ignored = ignored
    return out


def _only_coefficients(segs: list[SegmentFiles]) -> list[SegmentFiles]:
    """Coefficient-only segments are dropped (noted) when forces segments exist."""
    forces = [s for s in segs if "coefficient" not in s.files]
    if not forces or len(forces) == len(segs):
        return segs
    for s in segs:
        if "coefficient" in s.files:
            forces[0].ignored.append((s.files["coefficient"], "forceCoeffs output next to "
                                      "the forces output, not read (the forces files are)"))
    return forces


def find_segments(path: Path) -> list[SegmentFiles]:
    """The start-time segments under an OpenFOAM forces path, in merge order.

    Raises
    ------
    InputError
        Missing path, or no forces files where they are expected.
    """
    if not path.exists():
        raise InputError("no such file or directory", file=path)
    if path.is_file():
        if _BINS_RE.match(path.name):
            raise InputError("binned forces (the binData output of a forces/forceCoeffs "
                             "function object: the same forces split along a direction) are "
                             "not a force record; give the forces.dat / force.dat (or "
                             "coefficient file) of the same directory", file=path)
        m = _FILE_RE.match(path.name)
        files = {"forces": path}
        role = _ROLE[m.group(1)] if m else None
        if role in ("force", "moment"):
            suffix = f"_{m.group(2)}" if m.group(2) else ""
            files = {role: path}
            other = "moment" if role == "force" else "force"
            sib = path.with_name(f"{other}{suffix}.dat")
            if sib.is_file():
                files[other] = sib
        elif role == "coefficient":
            files = {"coefficient": path}
        elif not m:
            # Not an OpenFOAM file name: tell the role from the contents.
            buf = read_bytes(path)
            lay = sniff_file(buf)
            if lay == LAYOUT_NEW:
                role = "moment" if re.match(rb"\s*#\s*Moment", buf) else "force"
                files = {role: path}
            elif lay == LAYOUT_COEFFS:
                files = {"coefficient": path}
        return [SegmentFiles(_as_float(path.parent.name), path.name, files)]
    direct = _group_dir(path, _as_float(path.name))
    if direct:
        return _only_coefficients(sorted(direct, key=lambda s: s.order))
    subdirs = [d for d in sorted(path.iterdir()) if d.is_dir()]
    timed = [(t, d) for d in subdirs if (t := _as_float(d.name)) is not None]
    segs: list[SegmentFiles] = []
    for t, d in sorted(timed, key=lambda x: x[0]):
        segs += _group_dir(d, t)
    if not segs:
        hint = ""
        if subdirs and not timed:
            hint = ("; it has sub-directories " + ", ".join(d.name for d in subdirs[:10])
                    + " (give the forces function object's own directory, e.g. "
                    "postProcessing/forces)")
        bins = [f.name for _, d in timed for f in _scan_dir(d)[1]] + \
            [f.name for f in _scan_dir(path)[1]]
        if bins:
            hint += ("; it holds only binned forces (" + ", ".join(sorted(set(bins))[:4])
                     + "), which are not a force record")
        raise InputError("no OpenFOAM forces output found: expected start-time "
                         "sub-directories (0, 12.5 ...) holding force.dat + moment.dat, "
                         "forces.dat or forceCoeffs output (coefficient.dat, forceCoeffs.dat)"
                         + hint, file=path)
    return _only_coefficients(sorted(segs, key=lambda s: s.order))


def _parsed(sf: SegmentFiles, role: str) -> DatFile:
    if role not in sf.parsed:
        sf.parsed[role] = parse_dat(sf.files[role], kind=role)
    return sf.parsed[role]


def _pair_orphans(segs: list[SegmentFiles], notes: list[str]) -> list[SegmentFiles]:
    """A force file without a moment file of the same name (or the reverse) is paired with
    the one unpaired moment (force) file of its directory that has the same time stamps.

    OpenFOAM writes ``moment_0.dat`` next to ``force.dat`` when an older ``moment.dat``
    existed, so names alone do not pair them; identical time stamps do.

    Raises
    ------
    InputError
        An unpaired force (moment) file whose directory holds unpaired moment (force) files,
        none (or several) with the same time stamps.
    """
    used: set[Path] = set()
    out: list[SegmentFiles] = []
    for sf in segs:
        roles = set(sf.files)
        if roles not in ({"force"}, {"moment"}) or next(iter(sf.files.values())) in used:
            out.append(sf)
            continue
        role = next(iter(roles))
        other = "moment" if role == "force" else "force"
        path = sf.files[role]
        groups, _ = _scan_dir(path.parent)
        cands = [g[other] for g in groups.values()
                 if set(g) == {other} and g[other] not in used]
        if not cands:
            out.append(sf)
            continue
        t = _parsed(sf, role).columns["time"]
        found = []
        for c in cands:
            d = parse_dat(c, kind=other)
            if np.array_equal(d.columns["time"], t):
                found.append((c, d))
        if len(found) != 1:
            names = ", ".join(c.name for c in cands)
            why = ("none has the same time stamps" if not found else
                   "several have the same time stamps: " + ", ".join(c.name for c, _ in found))
            raise InputError(f"{path.name} has no {other}{path.name[len(role):]} and the "
                             f"unpaired {other} file(s) of its directory ({names}): {why}; "
                             f"pmmkit cannot tell which {other}s belong to these {role}s "
                             f"(give the {role} and {other} files of one run)", file=path)
        c, d = found[0]
        used.add(c)
        files = {role: path, other: c}
        merged = SegmentFiles(sf.start, f"{path.parent.name}/{files['force'].name}+"
                              f"{files['moment'].name}", dict(sorted(files.items())), sf.order,
                              sf.ignored, {role: sf.parsed[role], other: d})
        notes.append(f"{files['force'].name} and {files['moment'].name} in {path.parent.name}/ "
                     f"paired: the same {t.size} time stamps (OpenFOAM names a file "
                     "<name>_<start time>.dat when <name>.dat exists)")
        out.append(merged)
    return [s for s in out if not (set(s.files) in ({"force"}, {"moment"})
                                   and next(iter(s.files.values())) in used)]


def _pick(cols: dict[str, np.ndarray], prefix: str, kind: str, axis: str, layout: str
          ) -> tuple[np.ndarray, str] | None:
    """Component ``kind`` of vector group ``prefix`` along ``axis``; total sums the parts."""
    if kind == "total" and f"{prefix}.total_{axis}" in cols:
        return cols[f"{prefix}.total_{axis}"], f"{prefix}.total_{axis}"
    if kind == "total":
        parts = [k for k in (f"{prefix}.{c}_{axis}" for c in ("pressure", "viscous", "porous"))
                 if k in cols]
        if not parts:
            return None
        v = cols[parts[0]].copy()
        for k in parts[1:]:
            v += cols[k]
        return v, "+".join(parts)
    key = f"{prefix}.{kind}_{axis}"
    return (cols[key], key) if key in cols else None


def _segment_columns(sf: SegmentFiles, notes: list[str], *, coefficients=None, rho=None,
                     desc: dict | None = None
                     ) -> tuple[dict[str, np.ndarray], object, str, tuple | None, list[int], str,
                                list[str]]:
    """Named columns of one segment (force+moment joined), its line function and CofR.

    A coefficient segment's columns are already X ... N (mesh axes, N and N m); ``desc`` gets
    the formula of each."""
    parsed = {k: _parsed(sf, k) for k in sf.files}
    for d in parsed.values():
        notes.extend(d.notes)
    cofrs = {str(d.path): d.cofr for d in parsed.values() if d.cofr is not None}
    if "coefficient" in parsed:
        d = parsed["coefficient"]
        cols, formulas, cofr, cnotes = foamcoeffs.to_forces(
            d.columns, d.header, file=d.path, reference=coefficients, rho=rho, label=sf.label)
        notes.extend(cnotes)
        if desc is not None:
            desc.update(formulas)
        return cols, d.lines, d.layout, cofr, d.segment_rows, d.path, [d.path]
    if "forces" in parsed:
        d = parsed["forces"]
        cols = dict(d.columns)
        cofr = _one_cofr(cofrs)
        if "cofr_x" in cols:
            # Moving-CofR variant: the point is written on every line.
            c = np.column_stack([cols.pop(f"cofr_{a}") for a in _XYZ])
            fin = c[np.all(np.isfinite(c), axis=1)]
            if fin.size:
                cofr = tuple(float(v) for v in fin[0])
                if not np.allclose(fin, fin[0], rtol=1e-9, atol=1e-12):
                    msg = (f"{sf.label}: the CofR moves during the run (from {cofr} to "
                           f"{tuple(float(v) for v in fin[-1])}); moments are about the moving "
                           "point, moment_point is its first position")
                    notes.append(msg)
                    warnings.warn(f"{d.path}: {msg}", PmmkitWarning, stacklevel=3)
        return cols, d.lines, d.layout, cofr, d.segment_rows, d.path, [d.path]
    cols: dict[str, np.ndarray] = {}
    main = parsed.get("force") or parsed.get("moment")
    if "force" not in parsed:
        notes.append(f"{sf.label}: no force.dat next to the moment file; forces not loaded")
    if "moment" not in parsed:
        notes.append(f"{sf.label}: no moment.dat next to the force file; moments not loaded")
    t_ref = main.columns["time"]
    n = t_ref.size
    for k in ("force", "moment"):
        if k not in parsed:
            continue
        d = parsed[k]
        t = d.columns["time"]
        m = min(n, t.size)
        if not np.array_equal(t[:m], t_ref[:m]):
            i = int(np.flatnonzero(t[:m] != t_ref[:m])[0])
            raise InputError(f"{Path(main.path).name} and {Path(d.path).name} disagree on the "
                             f"time stamps: row {i + 1} has t = {t_ref[i]:.9g} s and "
                             f"{t[i]:.9g} s", file=d.path, line=int(d.lines()[i]))
        if t.size != n:
            notes.append(f"{sf.label}: force and moment files have {n} and {t.size} rows; "
                         "the extra rows of the longer one are not used")
            n = m
        for name, v in d.columns.items():
            if name != "time":
                cols[f"{k}.{name}"] = v
    cols = {k: v[:n] for k, v in cols.items()}
    cols["time"] = t_ref[:n]
    seg_rows = [r for r in main.segment_rows if r < n]
    return cols, main.lines, main.layout, _one_cofr(cofrs), seg_rows, main.path, \
        [d.path for d in parsed.values()]


def _one_cofr(cofrs: dict[str, tuple]) -> tuple | None:
    vals = list(cofrs.items())
    if not vals:
        return None
    f0, c0 = vals[0]
    for f, c in vals[1:]:
        if not np.allclose(c, c0, rtol=1e-9, atol=1e-12):
            raise InputError(f"the moments are about different points: CofR {c0} in {f0} but "
                             f"{c} in {f}; pmmkit cannot merge them (a file written next to "
                             f"an existing one, {Path(f).name}, can hold another run of a "
                             "changed case: give the file you want as the run's file)", file=f)
    return c0


def load(path: str | Path, *, specs: dict[str, ChannelSpec], frame: str = "body",
         moment_point=(0.0, 0.0, 0.0), force_kind: str = "total",
         layout: str | None = None, coefficients=None, rho: float | None = None) -> ForceRecord:
    """Load OpenFOAM forces output (a postProcessing/<name> directory, a time directory or a file).

    Parameters
    ----------
    path : str or Path
    specs : dict of ChannelSpec
        Explicit columns (``"force.total_x"`` ...) or unit overrides; usually empty.
    frame : {"body", "earth"}
        Axes of the CFD forces (OpenFOAM writes them in the mesh axes).
    moment_point : tuple of float
        Only used when the files have no CofR; a different non-zero point than the CofR is an
        error (the moments in the file are about the CofR), m.
    force_kind : {"total", "pressure", "viscous"}
    layout : str, optional
        Expected layout; an error if the files are of the other OpenFOAM layout.
    coefficients : mapping, optional
        Reference values for forceCoeffs files (:func:`pmmkit.io.foamcoeffs.check_reference`).
    rho : float, optional
        Density (kg/m^3) for forceCoeffs files whose rhoInf is not given otherwise.

    Returns
    -------
    ForceRecord
        X, Y, Z (N) and K, M, N (N m) in SI; time in s, or iterations for a steady solver
        (``provenance.time_unit``).
    """
    p = Path(path)
    file = str(p)
    if force_kind not in FORCE_KINDS:
        raise InputError(f"force_kind must be one of {', '.join(FORCE_KINDS)}, got "
                         f"{force_kind!r}", file=file)
    notes: list[str] = []
    reference = foamcoeffs.check_reference(coefficients, file=file)
    segs = _pair_orphans(find_segments(p), notes)
    for sf in segs:
        notes.extend(f"{f.parent.name}/{f.name}: {why}" for f, why in sf.ignored)
    segments: list[Segment] = []
    columns: dict[str, str] = {}
    units: dict[str, str] = {}
    layouts: list[str] = []
    cofr_all: dict[str, tuple] = {}
    starts: list[float] = []
    for sf in segs:
        desc: dict[str, str] = {}
        cols, lines, lay, cofr, seg_rows, main_file, _ = _segment_columns(
            sf, notes, coefficients=reference, rho=rho, desc=desc)
        _check_layout(lay, layout, force_kind, specs, main_file)
        if lay not in layouts:
            layouts.append(lay)
        if cofr is not None:
            cofr_all[main_file] = cofr
        chans = _segment_channels(cols, desc, lay, specs, force_kind, main_file, columns, units)
        t = _segment_time(cols, specs, main_file, columns, units)
        _split_segment(sf, t, chans, seg_rows, lines, main_file, segments, starts)
    mp = _moment_point(moment_point, cofr_all, columns, notes)
    if len(segs) > 1:
        notes.append(f"{len(segs)} start-time segments merged: "
                     + ", ".join(s.label for s in segs))
    tspec = specs.get("time")
    # Steady solvers (simpleFoam ...) write the iteration count as the time: detected unless
    # the campaign states the time unit.
    time_unit = "detect" if tspec is None or tspec.unit is None else \
        ("iteration" if _is_counter(tspec.unit) else "s")
    return build_record(segments, file=file, layout="+".join(layouts), columns=columns,
                        source_units=units, notes=notes, frame=frame, moment_point=mp,
                        segment_starts=starts, time_unit=time_unit)


def _check_layout(lay: str, layout: str | None, force_kind: str, specs: dict, main_file
                  ) -> None:
    """A segment of the layout asked for; a forceCoeffs segment only with the total force and
    no mapped columns.

    Parameters
    ----------
    lay : str
        The segment's layout.
    layout : str or None
        The layout asked for (None: any).
    force_kind : str
        The force component asked for.
    specs : dict of ChannelSpec
        The channel mapping.
    main_file : str
        The segment's file, for messages.

    Raises
    ------
    InputError
        Another layout than the one asked for; a forceCoeffs file with another force kind or
        mapped columns.
    """
    if layout is not None and layout in (LAYOUT_NEW, LAYOUT_OLD, LAYOUT_COEFFS) and \
            lay != layout:
        raise InputError(f"layout {layout!r} was asked for but the file is {lay!r}",
                         file=main_file)
    if lay == LAYOUT_COEFFS:
        if force_kind != "total":
            raise InputError(f"force_kind={force_kind!r}: a forceCoeffs file holds the "
                             "total force only (use force_kind='total', or the forces "
                             "output of the case)", file=main_file)
        bad = [q for q, sp in specs.items() if q != "time" and sp.column is not None]
        if bad:
            raise InputError(f"channels {', '.join(bad)}: a forceCoeffs file is converted "
                             "to forces and moments by pmmkit (see provenance); map no "
                             "columns (give reference values in coefficients = {...})",
                             file=main_file, key=bad[0])


def _segment_channels(cols: dict[str, np.ndarray], desc: dict[str, str], lay: str,
                      specs: dict, force_kind: str, main_file, columns: dict[str, str],
                      units: dict[str, str]) -> dict[str, np.ndarray]:
    """The channels X, Y, Z (N) and K, M, N (N m) of one segment.

    Parameters
    ----------
    cols : dict of str to ndarray
        The segment's named columns (:func:`_segment_columns`).
    desc : dict of str to str
        The formula of each channel of a forceCoeffs segment.
    lay : str
        The segment's layout.
    specs : dict of ChannelSpec
        Explicit columns or unit overrides.
    force_kind : str
        The force component taken when no column is mapped.
    main_file : str
        The segment's file, for messages.
    columns, units : dict of str to str
        The source column and unit of each channel, filled in (the record's provenance).

    Returns
    -------
    dict of str to ndarray
        The channels found, in SI.

    Raises
    ------
    InputError
        A mapped column not in the file, a force kind the file does not have, no force or
        moment column at all.
    """
    chans: dict[str, np.ndarray] = {}
    fprefix, mprefix = ("forces", "moments") if lay == LAYOUT_OLD else ("force", "moment")
    for q, prefix, axis in (("X", fprefix, "x"), ("Y", fprefix, "y"), ("Z", fprefix, "z"),
                            ("K", mprefix, "x"), ("M", mprefix, "y"), ("N", mprefix, "z")):
        spec = specs.get(q)
        if lay == LAYOUT_COEFFS:
            if q in cols:
                chans[q], columns[q] = cols[q], desc[q]
                units[q] = "N" if q in "XYZ" else "N m"
            continue
        if spec is not None and spec.column is not None:
            if spec.column not in cols:
                raise InputError(f"column {spec.column!r} mapped to {q} is not in the file; "
                                 "columns: " + ", ".join(sorted(cols)), file=main_file,
                                 key=q)
            got = (cols[spec.column], spec.column)
        else:
            got = _pick(cols, prefix, force_kind, axis, lay)
            if got is None and prefix in {k.split(".")[0] for k in cols}:
                avail = sorted({k.split(".")[1].rsplit("_", 1)[0] for k in cols
                                if k.startswith(prefix + ".")})
                raise InputError(f"force_kind={force_kind!r} is not in the file; it has "
                                 f"{', '.join(avail)}", file=main_file)
        if got is None:
            continue
        v, name = got
        if spec is not None and spec.unit is not None:
            factor = unit_factor(spec.unit, QUANTITY_DIMENSION[q], file=main_file,
                                 column=name, quantity=q)
            v = v * factor
            units[q] = spec.unit
        else:
            units[q] = "N" if q in "XYZ" else "N m"
        chans[q] = v
        columns[q] = name
    if not chans:
        raise InputError("no force or moment columns found", file=main_file)
    return chans


def _segment_time(cols: dict[str, np.ndarray], specs: dict, main_file,
                  columns: dict[str, str], units: dict[str, str]) -> np.ndarray:
    """The segment's time in s (a stated unit converted; an iteration count as it is); its
    column and unit go into ``columns`` and ``units``."""
    t = cols["time"]
    tspec = specs.get("time")
    if tspec is not None and tspec.unit is not None and not _is_counter(tspec.unit):
        t = t * unit_factor(tspec.unit, "time", file=main_file, column="time",
                            quantity="time")
    units["time"] = tspec.unit if tspec is not None and tspec.unit else "s"
    columns["time"] = "time"
    return t


def _split_segment(sf: SegmentFiles, t: np.ndarray, chans: dict[str, np.ndarray], seg_rows,
                   lines, main_file, segments: list[Segment], starts: list[float]) -> None:
    """Append the parts of one segment file (split where its time restarts) to ``segments``,
    and their start times (s) to ``starts``."""
    bounds = [0] + list(seg_rows) + [t.size]
    for k in range(len(bounds) - 1):
        a, b = bounds[k], bounds[k + 1]
        label = sf.label if len(bounds) == 2 else f"{sf.label} (part {k + 1})"
        segments.append(Segment(file=main_file, time=t[a:b],
                                channels={q: v[a:b] for q, v in chans.items()},
                                lines=lines, start=sf.start if k == 0 else None,
                                label=label,
                                rows=None if a == 0 else np.arange(a, b)))
        starts.append(sf.start if (k == 0 and sf.start is not None)
                      else (float(t[a]) if b > a else float("nan")))


def _moment_point(moment_point, cofr_all: dict[str, tuple], columns: dict[str, str],
                  notes: list[str]) -> tuple:
    """The record's moment point (m): the one CofR of the segments' headers (file -> CofR)
    when there is one, else ``moment_point``; what was taken goes into ``notes``."""
    mp = tuple(float(x) for x in moment_point)
    cofr = _one_cofr(cofr_all)
    if cofr is not None:
        given = mp
        mp = tuple(float(c) for c in cofr)
        notes.append(f"moments are about the CofR {mp} m of the file header (the case's "
                     "coordinates)")
        if any(given) and not np.allclose(given, cofr, rtol=1e-9, atol=1e-12):
            # the CofR is in the mesh's coordinates, moment_point in the ship's (x forward of
            # midship, y to starboard): they differ when the mesh origin is not midship
            notes.append(f"moment_point {given} m was given for that point in ship axes; the "
                         "analysis transfers the moments from it")
    elif columns.keys() & {"K", "M", "N"}:
        notes.append(f"no CofR in the file header; moments taken as about {mp} m")
    return mp


def _is_counter(unit: str) -> bool:
    u = parse_unit(unit)
    return u is not None and u.dimension == "dimensionless"
