"""The uncertainty of the captive tests carried to the manoeuvres.

``propagation`` (Monte Carlo manoeuvres over the joint covariance of a model's estimates,
:func:`monte_carlo`) and ``sobol`` (variance-based sensitivity: which test would shrink an
index's interval most).
"""

from pmmkit.uncertainty.propagation import (MANEUVERS, QUANTILES, SCOPE_NOTE, DrawPlan,
                                            MonteCarloResult, check_samples,
                                            draw_coefficients, draw_estimates, draw_plan,
                                            evaluate_draws, monte_carlo, turning_band,
                                            zigzag_band)

__all__ = ["DrawPlan", "draw_plan", "draw_estimates", "draw_coefficients", "MonteCarloResult",
           "monte_carlo",
           "evaluate_draws", "QUANTILES", "MANEUVERS", "check_samples", "turning_band",
           "zigzag_band", "SCOPE_NOTE"]
