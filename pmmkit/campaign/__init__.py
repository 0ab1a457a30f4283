"""Campaign files: one ship in one condition, with its runs and summary tables (TOML).

``file`` parses and checks a campaign (``[ship]``, ``[condition]``, ``[[runs]]``, ``[[tables]]``,
``[analysis]``); ``setup_table`` is its ``[setup]``: what was on the model (bare or appended
hull, rudder, propeller state); ``uncertainty_table`` its ``[uncertainty]``: the type B
standard uncertainties of the instruments, settings and model; ``facility_table`` its
``[facility]``: the tank, its water and instruments; ``report_table`` its ``[report]``: report
number, client, author, sign-off and test dates.
"""

from pmmkit._lazy import lazy_names

#: Name -> the module of the package that defines it (loaded when the name is first used, so
#: that ``import pmmkit.campaign.setup_table`` does not load the campaign reader).
_EXPORTS = {**dict.fromkeys(("Campaign", "Condition", "Waves", "Run", "Table", "RUN_KINDS",
                             "PERIODIC_KINDS", "TABLE_KEYS", "load_campaign", "parse_campaign",
                             "check_label"), "file"),
            **dict.fromkeys(("Setup", "parse_setup"), "setup_table"),
            **dict.fromkeys(("Uncertainty", "parse_uncertainty"), "uncertainty_table"),
            **dict.fromkeys(("Facility", "Instrument", "parse_facility"), "facility_table"),
            **dict.fromkeys(("ReportInfo", "parse_report"), "report_table")}

__all__ = list(_EXPORTS)


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, __all__)
