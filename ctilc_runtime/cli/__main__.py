"""``python -m ctilc_runtime.cli``: the same as the ``ctilc`` console script."""

from ctilc_runtime.cli import main

raise SystemExit(main())
