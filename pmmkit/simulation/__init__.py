"""Manoeuvre simulation: time integration, standard manoeuvres, indices and the IMO criteria.

``integration`` (the 3-DOF equations of a batch of ships stepped at once, :func:`integrate`),
``manoeuvres`` (turning circle, zig-zag, course keeping, rudder schedules), ``indices``
(MSC.137(76) / ITTC 7.5-04-02-01 indices), ``imo`` (the criteria at full scale) and ``chunks``
(batches in chunks on any executor).
"""

from pmmkit.simulation.integration import (DEFAULT_STEP_PRIME, KERNELS, Controller, Rudder,
                                           SimulationDiverged, Trajectory, compiled_path,
                                           divergence_message, integrate, kernel_choice)

__all__ = ["Rudder", "Controller", "Trajectory", "integrate", "DEFAULT_STEP_PRIME",
           "SimulationDiverged", "divergence_message", "KERNELS", "kernel_choice",
           "compiled_path"]
