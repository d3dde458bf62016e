"""Mismatch knobs and the external disturbance.

Each knob must change what it should and only that: the payload only the
true plant (MuJoCo), the scale errors only the nominal model (a Pinocchio
copy).  References are the other engine with the change made independently
here, and closed forms (M0 = s (M - A) + s_a A and g0 = s g for uniform
scales, F0 = Fc sign + Fv qd, a sum of sinusoids).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from ctilc_runtime.sim.robot import (DisturbanceConfig, Mismatch, apply_payload, clear_payload,
                                 disturbance_trial, load_robot, nominal_friction,
                                 nominal_friction_torque, nominal_pin_model, set_payload)
from ilc_analysis.exceptions import InvalidParameter, InvalidType

#: Engine-vs-engine / closed-form relative tolerance: double-precision
#: rigid-body algorithms agree to ~1e-15; 1e-9 catches any physical change
#: (the smallest mass in the model, 1e-6 kg, would show up at ~1e-8).
REL_TOL = 1e-9
PAYLOAD = dict(mass_kg=2.0, com_m=(0.01, 0.05, -0.02), inertia_kgm2=(0.002, 0.003, 0.004))


@pytest.fixture()
def robot():
    return load_robot()  # ~5 ms; a fresh MuJoCo model per test since payloads mutate it


def _configs(robot, n, seed):
    rng = np.random.default_rng(seed)
    low, high = robot.position_limits_rad.T
    return [rng.uniform(low, high) for _ in range(n)]


def _mj_m_and_g(mj_model, q):
    data = mujoco.MjData(mj_model)
    data.qpos[:] = q
    mujoco.mj_forward(mj_model, data)
    m = np.zeros((6, 6))
    mujoco.mj_fullM(mj_model, data, m)
    return m, data.qfrc_bias.copy()


def _pin_m_and_g(model, q):
    data = model.createData()
    m = pin.crba(model, data, q)
    return np.triu(m) + np.triu(m, 1).T, pin.computeGeneralizedGravity(model, data, q).copy()


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _pin_with_payload(robot, mass_kg, com_m, inertia_kgm2):
    """Independent reference: the payload added on the Pinocchio side by hand."""
    model = pin.Model(robot.pin_model)
    frame = model.frames[model.getFrameId("flange")]
    payload = pin.Inertia(mass_kg, np.asarray(com_m, float), np.diag(inertia_kgm2))
    # The placeholder (1e-6 kg) is replaced, not kept, by set_payload.
    placeholder = pin.Inertia(1e-6, np.zeros(3), np.eye(3) * 1e-12)
    joint = frame.parentJoint
    model.inertias[joint] = (model.inertias[joint] - frame.placement.act(placeholder)
                             + frame.placement.act(payload))
    return model


# ---- Mismatch dataclass ------------------------------------------------------
def test_mismatch_defaults_and_broadcasting():
    mm = Mismatch()
    assert mm.payload_mass_kg == 2.0 and mm.payload_com_m == (0.0, 0.05, 0.0)
    assert mm.link_mass_scale == (0.88,) * 6 and mm.armature_scale == (0.93,) * 6
    assert mm.coulomb_scale == (0.75,) * 6 and mm.viscous_scale == (0.75,) * 6
    per_joint = Mismatch(link_mass_scale=(1.0, 0.9, 1.1, 1.0, 1.0, 0.8))
    assert per_joint.link_mass_scale[2] == 1.1
    hash(mm)  # frozen and hashable


@pytest.mark.parametrize("kwargs, match", [
    (dict(payload_mass_kg=-1.0), "^payload_mass_kg: expected a value >= 0"),
    (dict(link_mass_scale=0.0), "^link_mass_scale: expected values > 0"),
    (dict(armature_scale=(1.0, 1.0)), "^armature_scale: expected a number or 6 values"),
    (dict(payload_com_m=(0.0, 0.1)), "^payload_com_m: expected 3 values"),
    (dict(payload_inertia_kgm2=(1.0, 0.1, 0.1)), "^payload_inertia_kgm2: .*triangle inequality"),
])
def test_mismatch_rejects_bad_values(kwargs, match):
    with pytest.raises(InvalidParameter, match=match):
        Mismatch(**kwargs)


def test_mismatch_rejects_bad_types(robot):
    with pytest.raises(InvalidType, match="^payload_mass_kg:"):
        Mismatch(payload_mass_kg=[1.0])
    with pytest.raises(InvalidType, match="^mismatch: expected Mismatch"):
        nominal_pin_model(robot, {"payload_mass_kg": 1.0})
    with pytest.raises(InvalidType, match="^mj_model: expected mujoco.MjModel"):
        set_payload(robot.pin_model, body_id=robot.flange_body_id, mass_kg=1.0)


# ---- payload: true plant only ----------------------------------------------
def test_payload_matches_the_same_payload_added_in_pinocchio(robot):
    set_payload(robot.mj_model, body_id=robot.flange_body_id, **PAYLOAD)
    reference = _pin_with_payload(robot, **PAYLOAD)
    for q in _configs(robot, 10, seed=11):
        m_mj, g_mj = _mj_m_and_g(robot.mj_model, q)
        m_ref, g_ref = _pin_m_and_g(reference, q)
        assert _rel(m_mj, m_ref) < REL_TOL and _rel(g_mj, g_ref) < REL_TOL


def test_payload_changes_only_the_mujoco_side(robot):
    before_pin = [pin.Inertia(robot.pin_model.inertias[i]) for i in range(7)]
    before_mass = robot.mj_model.body_mass.copy()
    q = _configs(robot, 1, seed=12)[0]
    m_nominal, g_nominal = _pin_m_and_g(robot.pin_model, q)
    apply_payload(robot, Mismatch())
    # Pinocchio unchanged, bit for bit.
    for i in range(7):
        assert robot.pin_model.inertias[i] == before_pin[i]
    np.testing.assert_array_equal(_pin_m_and_g(robot.pin_model, q)[0], m_nominal)
    # MuJoCo: only the flange body changed.
    changed = np.flatnonzero(robot.mj_model.body_mass != before_mass)
    assert list(changed) == [robot.flange_body_id]
    assert robot.mj_model.body_mass[robot.flange_body_id] == 2.0
    m_mj, g_mj = _mj_m_and_g(robot.mj_model, q)
    assert _rel(m_mj, m_nominal) > 1e-3 and _rel(g_mj, g_nominal) > 1e-3
    # The payload is not in the nominal model either.
    m0, _ = _pin_m_and_g(nominal_pin_model(robot, Mismatch.exact()), q)
    assert _rel(m0, m_nominal) < REL_TOL


def test_runtime_payload_equals_compiled_payload(robot):
    """In-place payload + mj_setConst == the payload written into the file."""
    spec = mujoco.MjSpec.from_file(str(robot.xml_path))
    body = spec.body("flange")
    body.mass, body.ipos, body.inertia = PAYLOAD["mass_kg"], PAYLOAD["com_m"], PAYLOAD["inertia_kgm2"]
    body.explicitinertial = True
    compiled = spec.compile()
    set_payload(robot.mj_model, body_id=robot.flange_body_id, **PAYLOAD)
    np.testing.assert_allclose(robot.mj_model.dof_invweight0, compiled.dof_invweight0, rtol=REL_TOL)
    np.testing.assert_allclose(robot.mj_model.body_subtreemass, compiled.body_subtreemass,
                               rtol=REL_TOL)
    for q in _configs(robot, 5, seed=13):
        m_run, g_run = _mj_m_and_g(robot.mj_model, q)
        m_cmp, g_cmp = _mj_m_and_g(compiled, q)
        assert _rel(m_run, m_cmp) < REL_TOL and _rel(g_run, g_cmp) < REL_TOL


def test_clear_payload_restores_the_file(robot):
    pristine = load_robot().mj_model
    apply_payload(robot, Mismatch())
    clear_payload(robot)
    f = robot.flange_body_id
    for field in ("body_mass", "body_inertia", "body_ipos", "body_iquat", "dof_invweight0",
                  "body_subtreemass"):
        np.testing.assert_array_equal(getattr(robot.mj_model, field), getattr(pristine, field),
                                      err_msg=field)
    assert robot.mj_model.body_mass[f] == 1e-6


# ---- nominal model: Pinocchio copy only -----------------------------------
def test_nominal_model_closed_form_for_uniform_scales(robot):
    """M0 = s (M - A) + s_a A and g0 = s g when mass and inertia scale alike."""
    s, s_a = 0.88, 0.93
    mm = Mismatch(link_mass_scale=s, link_inertia_scale=s, armature_scale=s_a)
    nominal = nominal_pin_model(robot, mm)
    arm = np.diag(robot.armature_kgm2)
    for q in _configs(robot, 10, seed=14):
        m_true, g_true = _mj_m_and_g(robot.mj_model, q)  # reference from the other engine
        m0, g0 = _pin_m_and_g(nominal, q)
        assert _rel(m0, s * (m_true - arm) + s_a * arm) < REL_TOL
        assert _rel(g0, s * g_true) < REL_TOL


def test_nominal_model_touches_only_its_own_copy(robot):
    mm = Mismatch(link_mass_scale=(1.0, 1.0, 0.5, 1.0, 1.0, 1.0), link_inertia_scale=1.0,
                  armature_scale=(1.0, 1.0, 1.0, 1.0, 1.0, 0.9))
    mj_mass = robot.mj_model.body_mass.copy()
    original = [pin.Inertia(robot.pin_model.inertias[i]) for i in range(7)]
    nominal = nominal_pin_model(robot, mm)
    for i in range(7):
        assert robot.pin_model.inertias[i] == original[i]
        expected_mass = original[i].mass * (0.5 if i == 3 else 1.0)
        assert nominal.inertias[i].mass == pytest.approx(expected_mass, rel=1e-15)
        np.testing.assert_array_equal(nominal.inertias[i].lever, original[i].lever)
        np.testing.assert_array_equal(nominal.inertias[i].inertia, original[i].inertia)
    np.testing.assert_allclose(nominal.armature, robot.armature_kgm2 * [1, 1, 1, 1, 1, 0.9],
                               rtol=1e-15)
    np.testing.assert_array_equal(robot.pin_model.armature, robot.armature_kgm2)
    np.testing.assert_array_equal(robot.mj_model.body_mass, mj_mass)


def test_exact_mismatch_gives_the_plant(robot):
    nominal = nominal_pin_model(robot, Mismatch.exact())
    apply_payload(robot, Mismatch.exact())
    for q in _configs(robot, 5, seed=15):
        m_mj, g_mj = _mj_m_and_g(robot.mj_model, q)
        m0, g0 = _pin_m_and_g(nominal, q)
        assert _rel(m0, m_mj) < REL_TOL and _rel(g0, g_mj) < REL_TOL


# ---- nominal friction --------------------------------------------------------
def test_nominal_friction_is_scaled_true_friction(robot):
    f0 = nominal_friction(robot, Mismatch())
    np.testing.assert_allclose(f0.coulomb_nm, 0.75 * np.array([3, 3, 2, 0.4, 0.4, 0.3]), rtol=1e-15)
    np.testing.assert_allclose(f0.viscous_nm_s_rad, 0.75 * np.array([3, 3, 2, 0.3, 0.3, 0.2]),
                               rtol=1e-15)
    qd = np.array([[0.5, -0.5, 0.0, 2.0, -1e-9, 0.0]])
    expected = f0.coulomb_nm * np.array([1, -1, 0, 1, -1, 0]) + f0.viscous_nm_s_rad * qd
    np.testing.assert_allclose(f0.torque_nm(qd), expected, rtol=1e-15)


def test_nominal_friction_vectorized_and_in_place():
    coulomb, viscous = np.array([1.0, 2.0]), np.array([0.5, 0.25])
    qd = np.array([[1.0, -2.0], [0.0, 4.0], [-3.0, 0.0]])
    out = np.empty_like(qd)
    result = nominal_friction_torque(qd, coulomb_nm=coulomb, viscous_nm_s_rad=viscous, out=out)
    assert result is out
    expected = [[1.5, -2.5], [0.0, 3.0], [-2.5, 0.0]]  # by hand
    np.testing.assert_array_equal(out, expected)


# ---- disturbance -------------------------------------------------------------
def test_repetitive_disturbance_is_the_closed_form_and_trial_independent():
    cfg = DisturbanceConfig()
    a = disturbance_trial(cfg, n_samples=2000, dt_s=1e-3, trial=0)
    b = disturbance_trial(cfg, n_samples=2000, dt_s=1e-3, trial=7)
    t = np.arange(2000) * 1e-3
    f1, f2 = cfg.repetitive_frequencies_hz
    ph = np.asarray(cfg.repetitive_phases_rad)
    expected = np.asarray(cfg.repetitive_amplitude_nm) * (
        np.sin(2 * np.pi * f1 * t[:, None] + ph[:, 0])
        + cfg.second_harmonic_ratio * np.sin(2 * np.pi * f2 * t[:, None] + ph[:, 1]))
    np.testing.assert_allclose(a.repetitive_nm, expected, rtol=0, atol=1e-12)  # same formula
    np.testing.assert_array_equal(a.repetitive_nm, b.repetitive_nm)
    np.testing.assert_array_equal(a.total_nm, a.repetitive_nm + a.nonrepetitive_nm)
    assert not a.total_nm.flags.writeable


def test_nonrepetitive_disturbance_seeded_band_limited_and_scaled():
    cfg = DisturbanceConfig(seed=3)
    n, dt = 4000, 1e-3
    a = disturbance_trial(cfg, n_samples=n, dt_s=dt, trial=0)
    again = disturbance_trial(cfg, n_samples=n, dt_s=dt, trial=0)
    other = disturbance_trial(cfg, n_samples=n, dt_s=dt, trial=1)
    other_seed = disturbance_trial(DisturbanceConfig(seed=4), n_samples=n, dt_s=dt, trial=0)
    np.testing.assert_array_equal(a.nonrepetitive_nm, again.nonrepetitive_nm)
    corr = np.corrcoef(a.nonrepetitive_nm[:, 0], other.nonrepetitive_nm[:, 0])[0, 1]
    assert abs(corr) < 0.2  # independent draws: |corr| ~ 1/sqrt(2*40 bins) ~ 0.1
    assert not np.array_equal(a.nonrepetitive_nm, other_seed.nonrepetitive_nm)
    rms = np.sqrt(np.mean(a.nonrepetitive_nm ** 2, axis=0))
    np.testing.assert_allclose(rms, cfg.nonrepetitive_rms_nm, rtol=1e-12)  # scaled exactly
    spectrum = np.abs(np.fft.rfft(a.nonrepetitive_nm, axis=0)) ** 2
    freqs = np.fft.rfftfreq(n, dt)
    out_of_band = spectrum[(freqs > cfg.nonrepetitive_band_hz) | (freqs == 0.0)].sum()
    # Exactly zero in exact arithmetic; FFT round-off is ~1e-16 of the total.
    assert out_of_band < 1e-20 * spectrum.sum() + 1e-25


def test_disturbance_none_and_errors():
    zero = disturbance_trial(DisturbanceConfig.none(), n_samples=10, dt_s=1e-3, trial=0)
    np.testing.assert_array_equal(zero.total_nm, 0.0)
    with pytest.raises(InvalidParameter, match="^n_samples: expected an integer >= 1"):
        disturbance_trial(n_samples=0, dt_s=1e-3, trial=0)
    with pytest.raises(InvalidParameter, match="^trial: expected an integer >= 0"):
        disturbance_trial(n_samples=10, dt_s=1e-3, trial=-1)
    with pytest.raises(InvalidParameter, match="^nonrepetitive_band_hz: band"):
        disturbance_trial(DisturbanceConfig(nonrepetitive_band_hz=0.5), n_samples=10, dt_s=1e-3,
                          trial=0)
    with pytest.raises(InvalidParameter, match="^repetitive_amplitude_nm: expected 6 values >= 0"):
        DisturbanceConfig(repetitive_amplitude_nm=(1.0,) * 5)
    with pytest.raises(InvalidType, match="^config: expected DisturbanceConfig"):
        disturbance_trial(Mismatch(), n_samples=10, dt_s=1e-3, trial=0)
