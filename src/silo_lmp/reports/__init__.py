"""Reports: the one layer that combines analyses and figures into files (analysis.json, CSV, PNG/PDF).

``run_report.analyze_run`` / ``analyze_exit_log`` analyze one run and return a ``RunReport``;
``run_measure.measure_run`` measures one campaign run from its folder; ``set_report`` fits and
plots a set of runs (Beverloo, pressure profiles, single pass) and runs a campaign's set analysis
(``analyze_set``); ``error_budget`` writes the error budget's tables and figures.
The analyses themselves (``silo_lmp.analysis``) and the figures (``silo_lmp.plotting``) know
nothing of each other's files.
"""

from .run_report import ExitLogCheck, RunOptions, RunReport, analyze_exit_log, analyze_run
from .set_report import (BeverlooReport, average_profiles, beverloo_over_runs, profiles_over_runs,
                         single_pass_over_runs)

__all__ = ["BeverlooReport", "ExitLogCheck", "RunOptions", "RunReport", "analyze_exit_log", "analyze_run",
           "average_profiles", "beverloo_over_runs", "profiles_over_runs", "single_pass_over_runs"]
