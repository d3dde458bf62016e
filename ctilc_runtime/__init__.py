"""ctilc_runtime: the controller on a MuJoCo-simulated arm, reports and the ``ctilc`` CLI."""
