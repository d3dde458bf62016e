"""One module per ``ctilc`` subcommand (see :mod:`ctilc_runtime.cli`)."""
