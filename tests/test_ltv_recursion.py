"""The ltv model's recursion and assembly against the equations they implement, on random blocks.

No simulator: the per-period blocks (Phi_k, Gamma_k, the rnea derivatives, the controller's S and G) are
seeded random matrices, different at every period, so a wrong time index (A_{k+1} for A_k, B_{k+1} for
B_k, the newest pending command for the one computed ``delay`` periods ago) or a wrong sign changes the
answer.  The references are written here from the equations of :mod:`ilc_analysis.prediction.ltv`:

* the lifted matrix of x_{k+1} = A_k x_k + B_k v_k, y_k = C x_k, x_0 = 0 is
  y_k = sum_{i < k} C A_{k-1} ... A_{i+1} B_i v_i (dense products);
* the closed loop, one period at a time: y_k = S_s s_k + S_q dq_k + G_v v_k,
  dtau_k = M0_k acc(y_k) + R_v,k qd(y_k) + R_q,k dq_k, dcmd_k = dtau_k / gear,
  [dq; dqd]_{k+1} = Phi_k [dq; dqd]_k + Gamma_k dcmd_{k - delay} (0 before the first), s_{k+1} = y_k[:ns],
  and the output is the tracking-error deviation dq~_k = -dq_k.

Mutations these tests kill (tools/mutations.toml): M56 (the output's sign), M57 (B_{k+1}), M58 (A_{k+1}),
M59 (the newest pending command drives the plant).
"""

from __future__ import annotations

import numpy as np
import pytest

from ilc_analysis.prediction.ltv import ControllerMatrices, LtvLoop, ltv_loop

NJ, NS, N = 2, 3, 14


def test_lifted_matrix_is_the_ltv_recursion():
    """An LtvLoop made of random time-varying rows (r = 3 of nx = 5) against the dense products."""
    rng = np.random.default_rng(28)
    nx, r = 5, 3
    a = [0.6 * rng.standard_normal((nx, nx)) for _ in range(N)]
    b = [rng.standard_normal((nx, NJ)) for _ in range(N)]
    const_a, const_b = 0.6 * rng.standard_normal((nx - r, nx)), rng.standard_normal((nx - r, NJ))
    for k in range(N):                                        # the rows below r are the same at every k
        a[k][r:], b[k][r:] = const_a, const_b
    c = rng.standard_normal((NJ, nx))
    loop = LtvLoop(np.stack([x[:r] for x in a]), np.stack([x[:r] for x in b]), const_a, const_b, c, "control")
    ref = np.zeros((N * NJ, N * NJ))
    for k in range(N):
        for i in range(k):
            phi = np.eye(nx)
            for m in range(i + 1, k):
                phi = a[m] @ phi                              # A_{k-1} ... A_{i+1}
            ref[k * NJ:(k + 1) * NJ, i * NJ:(i + 1) * NJ] = c @ phi @ b[i]
    got = loop.lifted_matrix(N)
    # one recursion of <= 14 products of 5 x 5 matrices against another order of the same products: roundoff
    assert np.max(np.abs(got - ref)) <= 1e-12 * np.max(np.abs(ref))
    assert np.max(np.abs(ref)) > 0.1                          # the reference is not trivially 0


def _blocks(rng):
    gear = rng.uniform(50.0, 120.0, NJ)
    return dict(phi=np.eye(2 * NJ) + 0.2 * rng.standard_normal((N, 2 * NJ, 2 * NJ)),
                gamma=rng.standard_normal((N, 2 * NJ, NJ)), m0=rng.standard_normal((N, NJ, NJ)),
                dtau_dq=rng.standard_normal((N, NJ, NJ)), dtau_dv=rng.standard_normal((N, NJ, NJ)), gear=gear)


def _controller(rng, delay: int) -> ControllerMatrices:
    n_y = NS + 2 * NJ                                         # y = [state_next; acc; qd_est]
    return ControllerMatrices(s=0.5 * rng.standard_normal((n_y, NS + NJ)), g_v=rng.standard_normal((n_y, NJ)),
                              n_state=NS, acc=slice(NS, NS + NJ), qd=slice(NS + NJ, NS + 2 * NJ),
                              delay_samples=delay)


def _closed_loop(blk, ctrl: ControllerMatrices, v: np.ndarray) -> np.ndarray:
    """dq~_k of the equations in the module docstring, one period at a time."""
    d = ctrl.delay_samples
    dp, s = np.zeros(2 * NJ), np.zeros(NS)
    cmds = []                                                 # dcmd_0, dcmd_1, ...
    out = np.zeros((N, NJ))
    for k in range(N):
        dq = dp[:NJ]
        out[k] = -dq
        y = ctrl.s[:, :NS] @ s + ctrl.s[:, NS:] @ dq + ctrl.g_v @ v[k]
        dtau = blk["m0"][k] @ y[ctrl.acc] + blk["dtau_dv"][k] @ y[ctrl.qd] + blk["dtau_dq"][k] @ dq
        cmds.append(dtau / blk["gear"])
        applied = cmds[k - d] if k >= d else np.zeros(NJ)
        dp = blk["phi"][k] @ dp + blk["gamma"][k] @ applied
        s = y[:NS]
    return out


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_assembled_loop_is_the_closed_loop_equations(delay):
    rng = np.random.default_rng(100 + delay)
    blk, ctrl = _blocks(rng), _controller(rng, delay)
    loop = ltv_loop(**blk, controller=ctrl, kind="control")
    v = rng.standard_normal((N, NJ))
    v[-1] = 0.0                                               # the last input reaches no output of N samples
    ref = _closed_loop(blk, ctrl, v)
    got = loop.apply(v, N)
    # the same products in another order: roundoff of O(1) entries over 14 periods
    assert np.max(np.abs(got - ref)) <= 1e-10 * np.max(np.abs(ref))
    assert np.max(np.abs(ref)) > 1e-3                         # the input reaches the output
