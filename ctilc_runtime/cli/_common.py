"""Argument helpers shared by subcommands (config file + --set overrides)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ilc_analysis.config import Config


def add_config_args(p: argparse.ArgumentParser) -> None:
    """``--config FILE`` and repeatable ``--set SECTION.KEY=VALUE``."""
    p.add_argument("--config", type=Path, default=None, help="TOML configuration (default: the paper's setup)")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE", dest="overrides",
                   help="override one key (repeatable); a scalar for a per-joint key applies to all joints")


def config_from_args(args: argparse.Namespace) -> Config:
    """Load the configuration named by ``--config``/``--set`` with the full
    runtime schema, so that one file serves ``analyze``, ``run`` and ``reproduce``."""
    from ctilc_runtime.experiment.config import load_runtime_config

    return load_runtime_config(args.config, args.overrides)
