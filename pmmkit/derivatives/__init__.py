"""Hydrodynamic derivatives from captive tests: static drift, PMM, static rudder, circular motion.

Entry points: :func:`analyse_campaign` (a campaign file -> its records -> a
:class:`~pmmkit.derivatives.driver.CampaignAnalysis` holding the :class:`DerivativeTable`),
:func:`analyse_runs` (runs and records -> a :class:`DerivativeTable`) and :func:`analyse_run`
(one run -> :class:`RunResult`); :meth:`DerivativeTable.read` reads a results directory back.
Modules, in the order a run goes through them: ``runs`` (window, motion, frames, inertia,
waves), ``pmm`` (pure sway, pure yaw, yaw with drift), ``timedomain`` (the joint yaw-with-drift
fit), ``static`` (static drift, static rudder, circular motion), ``steady`` (the steady-state
regression), ``regression`` (across runs, identifiability), ``speed_scaling`` and
``total_speed`` (the models' total-speed normalisation), ``summary_tables`` (rows of summary
tables as run results), ``covariance`` (the joint covariance), ``results`` (rows, refusals,
per-run results), ``table`` (the derivative table), ``files`` (its CSV/JSON/Markdown/LaTeX),
``analysis`` (runs -> table), ``plausibility`` (the results against empirical estimates from the
ship's particulars) and ``driver`` (campaign -> table and files).
"""


from pmmkit._lazy import lazy_names

#: Name -> the module of the package that defines it, loaded when the name is first used: a
#: table read back for a model (``import pmmkit.derivatives.table``) does not load the
#: analysis, whose fits pull statsmodels and scipy.stats (about 1 s of imports).
_EXPORTS = {**dict.fromkeys(("CampaignResults", "analyse_run", "analyse_runs"), "analysis"),
            **dict.fromkeys(("CampaignAnalysis", "analyse_campaign"), "driver"),
            **dict.fromkeys(("DERIVATIVE_COLUMNS", "Derivative", "Refusal", "RunResult"),
                            "results"),
            **dict.fromkeys(("PreparedRun", "RunLike", "prepare_run"), "runs"),
            "DerivativeTable": "table"}

__all__ = ["analyse_campaign", "CampaignAnalysis", "analyse_runs", "analyse_run",
           "CampaignResults", "Derivative", "DerivativeTable", "Refusal", "RunResult",
           "PreparedRun", "RunLike", "prepare_run", "DERIVATIVE_COLUMNS"]


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, __all__)
