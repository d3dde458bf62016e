"""File formats of the analysis: the configuration (TOML with a schema; the paper's setup as default)
and sweep specifications.

The one place in :mod:`ilc_analysis` that reads files: everything else takes
numbers, systems and laws.  :mod:`~ilc_analysis.config.schema` (the
:class:`Config` object, :func:`load_config`, ``--set`` overrides) and
:mod:`~ilc_analysis.config.sweep_spec` (which knobs a sweep varies).
Imports the theory sub-packages (for the checks a value must pass).
"""

from ilc_analysis.config.schema import Config, load_config, parse_override
from ilc_analysis.config.sweep_spec import SweepSpec, load_spec, parse_spec

__all__ = ["Config", "load_config", "parse_override", "SweepSpec", "parse_spec", "load_spec"]
