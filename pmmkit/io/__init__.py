"""Force-record loaders: delimited text, OpenFOAM forces, STAR-CCM+ exports, DualSPHysics CSV.

>>> from pmmkit.io import load_record, ChannelSpec
>>> rec = load_record("drift.csv", channels={"Y": ChannelSpec("Fy", unit="kN")})  # doctest: +SKIP

One module per layout (:mod:`~pmmkit.io.delimited`, :mod:`~pmmkit.io.openfoam`,
:mod:`~pmmkit.io.foamcoeffs` (OpenFOAM forceCoeffs back to forces), :mod:`~pmmkit.io.starccm`,
:mod:`~pmmkit.io.dualsphysics`); the shared rules for units, duplicate and NaN rows, time order
and restart merging are in :mod:`~pmmkit.io.assemble`, the sum of several patches' records in
:mod:`~pmmkit.io.parts`.
"""

from pmmkit._lazy import lazy_names

#: Name -> the module of the package that defines it, loaded when the name is first used: a
#: module that needs one reader's helper (``pmmkit.io.workbook``, ``pmmkit.io.spec``) does not
#: load every layout's reader.
_EXPORTS = {"LAYOUTS": "detect", "detect_layout": "detect", "load_record": "load",
            "ChannelSpec": "spec", "QUANTITIES": "spec"}

__all__ = ["load_record", "ChannelSpec", "detect_layout", "LAYOUTS", "QUANTITIES"]


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, __all__)
