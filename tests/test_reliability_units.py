"""Issue 27, the pieces under the CLI: the folder lock, the interrupt a finalizer swallowed, the lifted fit's
in-place factorization, the record of a trial set, the parent-death of pool workers.

References: POSIX lock semantics observed from other processes; ``numpy.linalg.lstsq`` on the explicitly
built lifted (Toeplitz) matrix for the fit; the configuration keys set here for the record.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ilc_analysis.exceptions import InvalidParameter

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")


def _holder(folder: Path) -> subprocess.Popen:
    """Another process holding a POSIX record lock on ``folder/.ctilc-lock`` (plain fcntl: not the code under
    test, and no heavy imports), as a running ctilc command does."""
    code = ("import fcntl, os, sys\n"
            f"fd = os.open({str(folder / '.ctilc-lock')!r}, os.O_RDWR | os.O_CREAT, 0o644)\n"
            "fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)\n"
            "os.write(fd, f'pid {os.getpid()} (`ctilc run`)'.encode())\n"
            "print('locked', flush=True); sys.stdin.read()")
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "locked"
    return proc


def test_a_locked_folder_is_refused_and_a_killed_holder_leaves_no_stale_lock(tmp_path: Path) -> None:
    from ctilc_runtime.output import folder_lock

    proc = _holder(tmp_path)
    with pytest.raises(InvalidParameter, match=r"--out: expected a folder no other ctilc command is writing, got .*"
                                               rf"locked by pid {proc.pid} \(`ctilc run`\)"):
        folder_lock.acquire(tmp_path)
    proc.kill()                                           # SIGKILL: no cleanup in the holder at all
    proc.wait(timeout=30)
    assert (tmp_path / folder_lock.LOCK_NAME).exists()     # its lock file stays behind ...
    lock = folder_lock.acquire(tmp_path)                   # ... but holds nothing: the kernel dropped the lock
    folder_lock.release(lock)
    assert not (tmp_path / folder_lock.LOCK_NAME).exists()


def test_a_forked_child_does_not_inherit_the_lock(tmp_path: Path) -> None:
    """POSIX record locks are per process: a worker forked by the holder does not keep the folder locked."""
    code = ("import os, sys, time; from ctilc_runtime.output import folder_lock; "
            f"folder_lock.acquire({str(tmp_path)!r}); pid = os.fork()\n"
            "if pid == 0:\n    null = os.open(os.devnull, os.O_WRONLY); os.dup2(null, 1); os.dup2(null, 2)\n"
            "    time.sleep(60); os._exit(0)\n"
            "print(pid, flush=True); os._exit(0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV, timeout=60)
    child = int(out.stdout.strip())
    try:
        from ctilc_runtime.output import folder_lock

        folder_lock.release(folder_lock.acquire(tmp_path))   # the parent exited; its child still runs
    finally:
        os.kill(child, signal.SIGKILL)


def test_two_claims_of_one_out_folder_from_two_processes(tmp_path: Path) -> None:
    """manifest.claim takes the lock before anything in the folder is looked at or moved."""
    from ctilc_runtime.output import manifest

    proc = _holder(tmp_path)
    try:
        with pytest.raises(InvalidParameter, match="locked by"):
            manifest.claim(tmp_path, command="run")
        assert sorted(p.name for p in tmp_path.iterdir()) == [".ctilc-lock"]   # nothing created or moved
    finally:
        proc.stdin.close()
        proc.wait(timeout=30)
    manifest.claim(tmp_path, command="run")                              # the holder is gone: free again
    manifest.release()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".ctilc-manifest"]    # and the lock file removed


def test_an_interrupt_swallowed_by_a_finalizer_is_delivered_again(capsys: pytest.CaptureFixture[str]) -> None:
    """SIGTERM landing inside ``__del__`` used to print "Exception ignored ... KeyboardInterrupt" and be lost."""
    from ctilc_runtime.cli import _common

    class Finalized:
        def __del__(self) -> None:
            signal.raise_signal(signal.SIGTERM)       # the handler runs here, inside the finalizer
            for _ in range(100):
                pass

    reached = False
    with pytest.raises(KeyboardInterrupt):
        with _common.new_interrupt() as interrupt:
            obj = Finalized()
            del obj
            for _ in range(100):                         # the redelivered interrupt lands in ordinary code
                time.sleep(0.01)
            reached = True
    assert not reached and interrupt.exit_code == 143
    assert "Exception ignored" not in capsys.readouterr().err


def test_the_in_place_fit_equals_least_squares_on_the_lifted_matrix() -> None:
    """identify_frf's QR-then-SVD solution against numpy's lstsq on the explicitly built Toeplitz matrix."""
    from ctilc_runtime.experiment.identify import identify_frf

    rng = np.random.default_rng(11)
    m, n = 40, 400
    h_true = np.exp(-np.arange(m) / 6.0) * np.sin(np.arange(m) / 3.0)
    dv = [rng.standard_normal(n) for _ in range(2)]
    de = [np.convolve(x, h_true)[:n] + 1e-3 * rng.standard_normal(n) for x in dv]
    a = np.vstack([np.column_stack([np.concatenate([np.zeros(k), x[:n - k]]) for k in range(m)]) for x in dv])
    h_ref = np.linalg.lstsq(a, np.concatenate(de), rcond=None)[0]
    est = identify_frf(dv, de, dt_s=1e-3, fir_samples=m)
    phase = 2 * np.pi * np.outer(est.f_hz, np.arange(m)) * 1e-3
    # well conditioned (cond(A) ~ 3): both solvers agree to rounding, far below the 1e-3 noise
    np.testing.assert_allclose(est.h, np.exp(-1j * phase) @ h_ref, rtol=1e-9, atol=1e-12)
    resid = np.concatenate(de) - a @ h_ref
    assert est.dof == 2 * n - m and np.isclose(est.residual_lag1, resid[1:] @ resid[:-1] / (resid @ resid))


def test_the_record_names_the_key_and_both_values(tmp_path: Path) -> None:
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.jobs import learning_laws
    from ctilc_runtime.experiment.runtime_config import run_settings
    from ctilc_runtime.experiment.trial_record import check_agreement, settings_record

    def record(settings, kind):
        return settings_record(settings, kind, laws=learning_laws(settings, kind))

    def agree(rec, settings, kind):
        check_agreement(rec, settings, kind, laws=learning_laws(settings, kind), meta_path=tmp_path / "meta.toml",
                        source="test")

    base = run_settings(load_arm_config(None, ["ilc.law=p", "ilc.gain=0.5", "ilc.gain_command=0.7"]))
    for kind, gain in (("control", 0.5), ("command", 0.7)):
        rec = record(base, kind)
        assert rec["ilc.law"] == "p" and rec["ilc.gain"] == [gain] * 6 and rec["ilc.advance"] == [1 if kind ==
                                                                                                   "control" else 0] * 6
        agree(rec, base, kind)                                                            # itself: agrees
    other = run_settings(load_arm_config(None, ["ilc.law=p", "ilc.gain=0.5", "ilc.gain_command=0.9"]))
    with pytest.raises(InvalidParameter, match=r"^ilc\.gain_command: expected \[0\.7, .*\] as .*meta\.toml records "
                                               r"\(the trials ran with it\), got \[0\.9, .* from test; pass --as-law"):
        agree(record(base, "command"), other, "command")
    agree(record(base, "control"), other, "control")     # the control-based law is the same: no disagreement


def test_pool_workers_end_with_their_parent() -> None:
    """A worker started with die_with_parent is killed by the kernel when its parent is SIGKILLed."""
    code = ("import os, sys, time\n"
            "from concurrent.futures import ProcessPoolExecutor\n"
            "import multiprocessing as mp\n"
            "from ilc_analysis.compute.parent_death import die_with_parent\n"
            "pool = ProcessPoolExecutor(1, mp_context=mp.get_context('fork'), initializer=die_with_parent, "
            "initargs=(os.getpid(),))\n"
            "print(pool.submit(os.getpid).result(), flush=True)\n"
            "time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=ENV)
    worker = int(proc.stdout.readline())
    proc.kill()
    proc.wait(timeout=30)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.kill(worker, signal.SIGKILL)
        pytest.fail("the worker outlived its killed parent")


def test_unlimited_hinges_have_a_finite_test_pose(tmp_path: Path) -> None:
    from ctilc_runtime.sim.robot.model import check_pose, load_robot
    from reliability_world import ONE_JOINT

    path = tmp_path / "free.xml"
    path.write_text(ONE_JOINT.format(range="", actuator="motor"))
    robot = load_robot(model=str(path))
    assert robot.n_joints == 1 and np.all(np.isinf(robot.position_limits_rad))
    assert np.all(np.isfinite(check_pose(robot)))


def test_an_output_file_is_never_an_input_however_it_is_spelled(tmp_path: Path) -> None:
    from ctilc_runtime.output.files import check_output_file

    data = tmp_path / "d" / "trial_001.csv"
    data.parent.mkdir()
    data.write_text("x\n")
    os.link(data, tmp_path / "alias.csv")
    for spelling in (tmp_path / "alias.csv", tmp_path / "d" / ".." / "d" / "trial_001.csv"):
        with pytest.raises(InvalidParameter, match="not an input of this command"):
            check_output_file(spelling, what="--out", force=True, inputs=[data])
    with pytest.raises(InvalidParameter, match="--force"):
        check_output_file(tmp_path / "alias.csv", what="--out", force=False, inputs=[])
    check_output_file(tmp_path / "new.csv", what="--out", force=False, inputs=[data])    # a new file: fine


def _children(pid: int) -> list[int]:
    try:
        return [int(x) for x in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def test_sigterm_stops_a_search_inside_lapack_at_once() -> None:
    """`dob --max-cutoff` at delay 50 spends minutes per eigenvalue problem (issue 27: SIGTERM was ignored for
    over 60 s); computed in a forked child, it ends in one line with 143 within a few seconds of the signal."""
    if not Path("/proc/self/task").is_dir():
        pytest.skip("needs /proc to see the computation's child process")
    proc = subprocess.Popen([sys.executable, "-m", "ctilc_runtime.cli", "dob", "--max-cutoff", "--delay-samples", "50",
                             "--alpha-min", "0.5", "--alpha-max", "0.6"], env=ENV, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 180                      # imports on a loaded machine
    while not (kids := _children(proc.pid)):
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(0.5)                                        # inside the eigenvalue problems by now
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 143 and err.splitlines() == ["ctilc dob: interrupted"], err
    # the poll is 0.1 s and the teardown a fraction of a second; 15 s leaves room for a loaded machine and is
    # still far from the minutes one eigenvalue problem takes at delay 50
    assert time.monotonic() - t0 < 15.0
    time.sleep(0.2)
    for kid in kids:
        assert not Path(f"/proc/{kid}").exists() or "Z" in Path(f"/proc/{kid}/stat").read_text().split()[2]
