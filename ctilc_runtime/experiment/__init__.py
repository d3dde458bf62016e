"""Experiments on the simulated arm: configurations, jobs, validation, runtime config, sweeps.

Owns the runtime configuration (:mod:`~ctilc_runtime.experiment.runtime_config`,
validated once when loaded), the paper's four configurations as jobs of
trials run in worker processes (:mod:`~ctilc_runtime.experiment.jobs`), the
validation of measured against predicted convergence
(:mod:`~ctilc_runtime.experiment.validation`), the experiment that ties them
together (:mod:`~ctilc_runtime.experiment.run`) and the analysis sweeps with
their local and dask executors (:mod:`~ctilc_runtime.experiment.sweep`).
May import :mod:`ctilc_runtime.sim`, :mod:`ctilc_runtime.output` and
:mod:`ilc_analysis`; never ``report`` or ``cli``, and never plotting (a
caller that wants figures injects a writer).
"""

from ctilc_runtime.experiment.runtime_config import RunSettings, load_runtime_config, run_settings
from ctilc_runtime.experiment.jobs import Arm, Job, JobResult, learning_laws, run_job, run_jobs
from ctilc_runtime.experiment.run import ConfigurationResult, ExperimentResult, plan_jobs, run_experiment
from ctilc_runtime.experiment.sweep import SweepResult, run_sweep
from ctilc_runtime.experiment.validation import Validation, coupling_matrix, validate

__all__ = ["RunSettings", "load_runtime_config", "run_settings", "Arm", "Job", "JobResult", "learning_laws",
           "run_job", "run_jobs", "ConfigurationResult", "ExperimentResult", "plan_jobs", "run_experiment",
           "SweepResult", "run_sweep", "Validation", "coupling_matrix", "validate"]
