"""The equation audit: required ids, and each ILC finding demonstrated independently."""

import json

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as sig

from ctilc_runtime.cli import main
from proofs.audit import REQUIRED_IDS, audit


@pytest.fixture(scope="module")
def items():
    return {i.id: i for i in audit()}


def test_required_ids_and_fields(items):
    assert set(REQUIRED_IDS) <= set(items)
    for i in items.values():
        assert i.printed and i.derived and i.consequence and isinstance(i.agrees_with_paper, bool)


def test_expected_verdicts(items):
    agree = {"eq5", "eq6", "eq7", "eq9", "eq10", "lemma_G", "lemma_Gr", "ilc_ctrl_Q_reldeg"}
    disagree = {"eq3", "dob_Q_reldeg", "ilc_ctrl_update", "ilc_cmd_update", "ilc_ctrl_condition",
                "ilc_cmd_condition", "ilc_ctrl_limit", "ilc_cmd_limit", "ilc_cmd_Q_reldeg"}
    assert all(items[i].agrees_with_paper for i in agree)
    assert not any(items[i].agrees_with_paper for i in disagree)


def test_printed_update_diverges_on_a_hand_built_lifted_plant():
    """Independent demonstration of ilc_ctrl_update: dense lifted matrices built
    here from the Appendix's closed form G_bar = T^2 a z/(z - a)^2 (Markov
    parameters h[k] = T^2 k a^k), the printed law u+ = Q(u + G_bar^-1 e(k+1))."""
    T, kp, n = 1e-3, 3600.0, 400
    a = np.exp(-np.sqrt(kp) * T)
    k = np.arange(n + 2)
    h = T * T * k * a ** k                                    # h[0] = 0
    P = sla.toeplitz(h[: n + 2], np.zeros(n + 2))[:, :n]      # n inputs -> n + 2 errors
    imp = np.zeros(n)
    imp[0] = 1.0
    Qm = sla.toeplitz(sig.sosfilt(sig.butter(2, 20.0, fs=1 / T, output="sos"), imp), np.zeros(n))
    # G_bar^-1 e(k+1) = (e(k+2) - 2a e(k+1) + a^2 e(k)) / (T^2 a)
    K = np.zeros((n, n + 2))
    for r in range(n):
        K[r, r + 2], K[r, r + 1], K[r, r] = 1.0, -2 * a, a * a
    K /= T * T * a
    M_printed = Qm @ (np.eye(n) + K @ P)
    # The printed law amplifies: its largest singular value approaches 2.
    assert np.linalg.svd(M_printed, compute_uv=False)[0] > 1.9
    # With the sign corrected and L = (zG)^-1 (K acting on e(k)), M vanishes up to the end effects.
    Kd = np.zeros((n, n + 2))
    for r in range(n):
        Kd[r, r + 1], Kd[r, r] = 1.0, -2 * a
        if r >= 1:
            Kd[r, r - 1] = a * a
    Kd /= T * T * a
    M_ok = Qm @ (np.eye(n) - Kd @ P)
    # 1e-6: K P cancels to roundoff (entries ~1e-8 times 1/(T^2 a) ~ 1e6).
    assert np.linalg.svd(M_ok, compute_uv=False)[0] < 1e-6


def test_audit_cli_json():
    import io
    out = io.StringIO()
    assert main(["audit", "--json"], out=out) == 0
    d = json.loads(out.getvalue())
    ids = {i["id"] for i in d["items"]}
    assert set(REQUIRED_IDS) <= ids
    for i in d["items"]:
        assert set(i) >= {"id", "printed", "derived", "agrees_with_paper", "consequence"}
