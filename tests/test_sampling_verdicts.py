"""Pathological sampling and invertibility verdicts against closed-form e^{sT} images and scipy."""

import io
import json

import numpy as np
import scipy.signal as sig

from ctilc_runtime.cli import main
from ilc_analysis.systems.pd_loops import PdGains
from ilc_analysis.verdicts.pathological_sampling import SAMPLING_RHO_MIN, sampling_verdict


def _run(*argv):
    out = io.StringIO()
    return main(list(argv), out=out), out.getvalue()


def test_pathological_pair_images_coincide_and_check_fails():
    kp, kd, t = 13159472.03, 3627.6, 1e-3
    # Closed form: poles -kd/2 +/- j sqrt(kp - kd^2/4); their images exp(pT).
    wd = np.sqrt(kp - kd * kd / 4)
    a1, a2 = np.exp((-kd / 2 + 1j * wd) * t), np.exp((-kd / 2 - 1j * wd) * t)
    assert abs(a1 - a2) / abs(a1) < 1e-6                      # the images nearly coincide
    v = sampling_verdict(PdGains(kp=kp, kd=kd), t)
    assert v.pathological and "pathological sampling" in v.reason
    assert np.isclose(v.rho, abs(a1 - a2) / (2 * wd * t * abs(a1)), rtol=1e-6)
    code, text = _run("check", "--kp", str(kp), "--kd", str(kd), "--T", str(t), "--json")
    d = json.loads(text)
    assert code == 1 and d["G"]["sampling"]["pathological"] and "pathological sampling" in d["Gr"]["sampling"]["reason"]
    # scipy's impulse response of G(s) at the samples: every sample ~ 0 relative to the unaliased peak.
    _, y = sig.impulse(([1.0], [1.0, kd, kp]), T=np.arange(1, 50) * t)
    assert np.max(np.abs(y)) < 1e-6 * np.exp(-kd / 2 * t) / wd
    assert d["G"]["invertibility"]["gain"] > 1e10


def test_paper_pair_is_not_pathological():
    v = sampling_verdict(PdGains(kp=3600.0, kd=120.0), 1e-3)
    assert not v.pathological
    w = sampling_verdict(PdGains(kp=100.0, kd=2.0), 1e-2)     # wd T = 0.0995: rho = sin(x)/x
    x = np.sqrt(100.0 - 1.0) * 1e-2
    assert not w.pathological and np.isclose(w.rho, np.sin(x) / x, rtol=1e-12) and w.rho > SAMPLING_RHO_MIN
    code, text = _run("check", "--kp", "3600", "--kd", "120", "--T", "0.001", "--json")
    d = json.loads(text)
    assert code == 0 and d["G"]["invertibility"]["holds"] and not d["Gr"]["sampling"]["pathological"]


def test_underflow_and_overflow_refused():
    for args, needle in ((["--kp", "1", "--kd", "1", "--T", "1e-320"], "T: expected a normal float64"),
                         (["--kp", "1e308", "--kd", "1", "--T", "1e-3"], "kp: expected")):
        code, _ = _run("check", *args)
        assert code == 2, needle
