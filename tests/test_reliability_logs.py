"""Issue 27, table-driven (1 of 2): tampered, inconsistent, malformed and oversized trial logs, and trial sets
whose recorded law, controller or robot disagree with the configuration (``learn`` and ``validate``).

Every case states the exit code and the text of the one stderr line it must give (the argument, key or
file named), and is checked by :func:`reliability_world.check_case`: no traceback, bounded wall time, and
no file outside ``--out`` changed (a snapshot of the test's folders by inode, size and mtime before and
after).  In-process cases run in a daemon thread with a deadline (a FIFO that would block fails the case,
it cannot hang the suite); cases marked ``process`` run as a real ``ctilc`` process under a 2 GB
address-space limit (a device that never ends, a file or archive larger than memory: the bound must hold
before anything is read).  References are the files the cases build (numpy arrays, MJCF/URDF text,
rosbags' writer) and the bounds stated in the README / ``ilc_analysis.limits``.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from reliability_world import (CaseTable, World, cell, check_case, edit, ilc_set, learn_argv,
                               meta_replace, rows, validate_argv, write_rows)

TABLE = CaseTable()


# ======================================================================= trial logs: tampering and records
@TABLE.case("logs", "input x3", needle="expected trial 2's input to be the law's update of trial 1")
def _(w, tmp):
    s = ilc_set(w, tmp)
    edit(s / "trial_002.csv", "v.j1", lambda i, x: repr(3 * float(x)))
    return validate_argv(s)


@TABLE.case("logs", "input zeroed", needle="column 'v.j1'")
def _(w, tmp):
    s = ilc_set(w, tmp)
    edit(s / "trial_002.csv", "v.j1", lambda i, x: "0.0")
    return validate_argv(s)


@TABLE.case("logs", "trials swapped", needle="expected trial 1's input to be the law's update of trial 0")
def _(w, tmp):
    s = ilc_set(w, tmp)
    (s / "trial_001.csv").rename(s / "x.csv")
    (s / "trial_002.csv").rename(s / "trial_001.csv")
    (s / "x.csv").rename(s / "trial_002.csv")
    return validate_argv(s)


@TABLE.case("logs", "another trajectory", needle="expected the desired trajectory of")
def _(w, tmp):
    s = ilc_set(w, tmp)
    edit(s / "trial_002.csv", "q_d.j1", lambda i, x: repr(float(x) + 1e-3))
    return validate_argv(s)


@TABLE.case("logs", "companion from another trajectory", needle="noise_free/trials/trial_001.csv: column 'q_d.j1'")
def _(w, tmp):
    s = ilc_set(w, tmp)
    edit(s.parent / "noise_free" / "trials" / "trial_001.csv", "q_d.j1", lambda i, x: repr(float(x) + 1e-3))
    return validate_argv(s)


@TABLE.case("logs", "reference from another trajectory", needle="ct_dob/trials/trial_000.csv: column 'q_d.j1'")
def _(w, tmp):
    s = ilc_set(w, tmp)
    edit(s.parent.parent / "ct_dob" / "trials" / "trial_000.csv", "q_d.j1", lambda i, x: repr(float(x) - 2e-3))
    return validate_argv(s)


@TABLE.case("logs", "noise-free input tampered", needle="noise_free/trials/trial_002.csv: column 'v.j1'")
def _(w, tmp):
    s = ilc_set(w, tmp)
    edit(s.parent / "noise_free" / "trials" / "trial_002.csv", "v.j1", lambda i, x: repr(1.5 * float(x)))
    return validate_argv(s)


for _name, _col, _value, _needle in (
        ("cell 1e300", "q.j1", "1e300", "column 'q.j1', row 7: expected |value| <= 1e+06"),
        ("cell 1e308", "q_d.j1", "1e308", "column 'q_d.j1', row 7: expected |value| <= 1e+06"),
        ("cell -1e300 in v", "v.j1", "-1e300", "column 'v.j1', row 7: expected |value| <= 1e+06"),
        ("subnormal cell", "q.j1", "1e-310", "0 or a normal number"), ("inf cell", "q.j1", "inf", "finite"),
        ("nan cell", "tau.j1", "nan", "column 'tau.j1', row 7: expected a finite number"),
        ("text cell", "q.j1", "0x1p3", "'q.j1', row 7")):
    @TABLE.case("logs", _name, needle=_needle)
    def _(w, tmp, col=_col, value=_value):
        s = ilc_set(w, tmp)
        cell(s / "trial_001.csv", col, 7, value)
        return validate_argv(s)


@TABLE.case("logs", "q = q_d everywhere", needle="got q = q_d in every row of every trial")
def _(w, tmp):
    s = ilc_set(w, tmp)
    for f in sorted(s.glob("trial_*.csv")):
        head, body = rows(f)
        for r in body:
            r[head.index("q.j1")] = r[head.index("q_d.j1")]
        write_rows(f, head, body)
    return validate_argv(s, "--as-law")          # past the input check: the degenerate data itself is refused


@TABLE.case("logs", "missing noise-free companion", needle="key 'related.noise_free': expected a trial-log folder")
def _(w, tmp):
    s = ilc_set(w, tmp)
    shutil.rmtree(s.parent / "noise_free")
    return validate_argv(s)


@TABLE.case("logs", "missing reference companion", needle="key 'related.reference': expected a trial-log folder")
def _(w, tmp):
    s = ilc_set(w, tmp)
    shutil.rmtree(s.parent.parent / "ct_dob")
    return validate_argv(s)


@TABLE.case("logs", "companion of another law", needle="noise_free/trials/meta.toml: key 'ilc.robust_order'")
def _(w, tmp):
    s = ilc_set(w, tmp)
    meta_replace(s.parent / "noise_free" / "trials", "robust_order = 2", "robust_order = 3")
    return validate_argv(s)


for _name, _flags, _needle in (
        ("another law", ["--set", "ilc.law=p", "--set", "ilc.gain=0.5"], "ilc.law: expected 'inversion' as"),
        ("another kp", ["--set", "pd.kp=3000"], "pd.kp: expected ["),
        ("another robust cutoff", ["--set", "ilc.robust_cutoff_hz=5"], "ilc.robust_cutoff_hz: expected ["),
        ("zero phase", ["--set", "ilc.zero_phase=true"], "ilc.zero_phase: expected False"),
        ("another delay", ["--set", "plant.delay_samples=2"], "plant.delay_samples: expected 0"),
        ("another DOB cutoff", ["--set", "dob.cutoff_hz=5"], "dob.cutoff_hz: expected ["),
        ("another law gain", ["--set", "ilc.law=p", "--set", "ilc.gain=0.5", "--set", "ilc.gain_command=0.7"],
         "ilc.law: expected 'inversion'"),
        ("another robot", ["--robot", "ra605"], "robot.model: expected '"),
        ("printed law", ["--set", "ilc.learning=printed"], "ilc.learning: expected 'derived'")):
    @TABLE.case("records", f"validate {_name}", needle=_needle)
    def _(w, tmp, flags=tuple(_flags)):
        return validate_argv(w.ctrl, *flags)

    @TABLE.case("records", f"learn {_name}", needle=_needle)
    def _(w, tmp, flags=tuple(_flags)):
        return learn_argv(w.ctrl, tmp / "next.csv", *flags)


@TABLE.case("records", "--as-law asks what another law would do", code=None, lines=0)
def _(w, tmp):
    return learn_argv(w.ctrl, tmp / "next.csv", "--set", "ilc.law=p", "--set", "ilc.gain=0.5", "--as-law")


@TABLE.case("records", "--config of another law", needle="ilc.law: expected 'inversion' as")
def _(w, tmp):
    cfg = tmp / "p.toml"
    cfg.write_text((w.ctrl / "config.toml").read_text() + '\n')
    text = cfg.read_text().replace("[ilc]\n", '[ilc]\nlaw = "p"\ngain = 0.5\n', 1)
    cfg.write_text(text)
    return validate_argv(w.ctrl, "--config", str(cfg))


@TABLE.case("records", "edited ilc.config", needle="ilc.config: expected the file the trials ran with")
def _(w, tmp):
    s = ilc_set(w, tmp)
    (s / "config.toml").write_text((s / "config.toml").read_text() + "\n# edited\n")
    return validate_argv(s)


@TABLE.case("records", "robot file changed since the run", needle="robot.model: expected the model file the trials ran")
def _(w, tmp):
    s = ilc_set(w, tmp)
    for meta in s.parent.parent.glob("**/meta.toml"):          # every set of the run recorded the old file
        text = meta.read_text()
        start = text.index('file_sha256 = "') + len('file_sha256 = "')
        meta.write_text(text[:start] + "0" * 64 + text[start + 64:])
    return validate_argv(s)


@TABLE.case("records", "v1 set loads with a note", code=None, needle="is trial-log format v1")
def _(w, tmp):
    return learn_argv(w.path("v1set"), tmp / "next.csv")


@TABLE.case("records", "1001 trials in numeric order", code=None, needle="records no learning law")
def _(w, tmp):
    return learn_argv(w.path("set1001"), tmp / "next.csv", "--trial", "1000")


@TABLE.case("records", "recorded set validates", code=None, lines=0)
def _(w, tmp):
    return validate_argv(w.ctrl)


# ======================================================================= trial logs: format and bounds
for _name, _change, _needle in (
        ("version 3", ("version = 2", "version = 3"), "key 'version': expected 1 or 2"),
        ("another format", ('format = "ctilc-trials"', 'format = "csv"'), "key 'format'"),
        ("unit of v", ('v = "rad/s^2"', 'v = "rad"'), "key 'units.v'"),
        ("dt_s subnormal", ("dt_s = 0.001", "dt_s = 1e-310"), "key 'dt_s'"),
        ("duplicate joints", ('joints = ["j1"]', 'joints = ["j1", "j1"]'), "key 'joints'"),
        ("coupling not square", ("coupling_M_inv_M0 = [[", "coupling_M_inv_M0 = [[1.0, 2.0], ["),
         "key 'plant.coupling_M_inv_M0': expected a"),
        ("related not a table", ("[related]\n", "[related.nested]\n"), "key 'related': expected a table")):
    @TABLE.case("format", _name, needle=_needle)
    def _(w, tmp, change=_change):
        s = ilc_set(w, tmp)
        meta_replace(s, *change)
        return validate_argv(s)


for _name, _value, _needle in (("coupling 1e300", "[[1e300]]", "magnitude <= 1000"),
                               ("coupling zero diagonal", "[[0.0]]", "expected diagonal entries in [0.001, 1000]"),
                               ("coupling subnormal entry", "[[1e-310]]", "0 or normal entries"),
                               ("coupling as text", '"abc"', "expected a 1 x 1 matrix of numbers")):
    @TABLE.case("format", _name, needle=_needle)
    def _(w, tmp, value=_value):
        s = ilc_set(w, tmp)
        text = (s / "meta.toml").read_text()
        start = text.index("coupling_M_inv_M0 = ")
        end = text.index("\n", start)
        (s / "meta.toml").write_text(text[:start] + f"coupling_M_inv_M0 = {value}" + text[end:])
        return validate_argv(s)


@TABLE.case("format", "BOM in meta.toml and a trial file", code=None, lines=0)
def _(w, tmp):
    s = ilc_set(w, tmp)
    for f in (s / "meta.toml", s / "trial_001.csv"):
        f.write_bytes(b"\xef\xbb\xbf" + f.read_bytes())
    return validate_argv(s)


@TABLE.case("format", "gap in the numbering", needle="where trial_001 belongs")
def _(w, tmp):
    s = ilc_set(w, tmp)
    (s / "trial_001.csv").rename(s / "trial_007.csv")
    return validate_argv(s)


@TABLE.case("format", "two files for one trial", needle="expected one file per trial")
def _(w, tmp):
    s = ilc_set(w, tmp)
    shutil.copy(s / "trial_001.csv", s / "trial_0001.csv")
    return validate_argv(s)


@TABLE.case("format", "junk parquet trial", needle="trial_002.parquet: expected a parquet table")
def _(w, tmp):
    s = ilc_set(w, tmp)
    (s / "trial_002.csv").unlink()
    (s / "trial_002.parquet").write_bytes(b"PAR1" + bytes(200))
    return validate_argv(s)


@TABLE.case("format", "ragged row", needle="row 4: expected")
def _(w, tmp):
    s = ilc_set(w, tmp)
    lines = (s / "trial_001.csv").read_text().splitlines()
    lines[4] += ",1.0"
    (s / "trial_001.csv").write_text("\n".join(lines) + "\n")
    return validate_argv(s)


@TABLE.case("format", "unknown column", needle="column 'w.j1'")
def _(w, tmp):
    s = ilc_set(w, tmp)
    head, body = rows(s / "trial_001.csv")
    write_rows(s / "trial_001.csv", head + ["w.j1"], [r + ["0.0"] for r in body])
    return validate_argv(s)


@TABLE.case("format", "non-uniform time", needle="column 't_s', row 10: expected uniform time steps")
def _(w, tmp):
    s = ilc_set(w, tmp)
    cell(s / "trial_002.csv", "t_s", 10, "0.0095")
    return validate_argv(s)


@TABLE.case("format", "trial 0 with an input", needle="expected trial 0 without ILC input")
def _(w, tmp):
    s = ilc_set(w, tmp)
    cell(s / "trial_000.csv", "v.j1", 3, "0.5")
    return validate_argv(s)


@TABLE.case("format", "--trial out of range", needle="--trial: expected a logged trial index in [0, 2]")
def _(w, tmp):
    return learn_argv(w.ctrl, tmp / "n.csv", "--trial", "7")


@TABLE.case("bounds", "trial file linked to /dev/zero", needle="got a symbolic link to '/dev/zero'", process=True)
def _(w, tmp):
    s = ilc_set(w, tmp)
    (s / "trial_002.csv").unlink()
    os.symlink("/dev/zero", s / "trial_002.csv")
    return validate_argv(s)


@TABLE.case("bounds", "trial file is a FIFO", needle="got a FIFO (named pipe)")
def _(w, tmp):
    s = ilc_set(w, tmp)
    (s / "trial_002.csv").unlink()
    os.mkfifo(s / "trial_002.csv")
    return validate_argv(s)


@TABLE.case("bounds", "meta.toml is a FIFO", needle="--trials: expected a regular file, got a FIFO")
def _(w, tmp):
    s = ilc_set(w, tmp)
    (s / "meta.toml").unlink()
    os.mkfifo(s / "meta.toml")
    return validate_argv(s)


@TABLE.case("bounds", "trial of 100001 rows", needle="expected at most 100000 rows of samples")
def _(w, tmp):
    s = ilc_set(w, tmp)
    head, body = rows(s / "trial_001.csv")
    line = ",".join(["0"] * len(head))
    (s / "trial_001.csv").write_text(",".join(head) + "\n" + (line + "\n") * 100_001)
    return validate_argv(s)


@TABLE.case("bounds", "trial file of 300 MB", needle="expected a file of at most", process=True)
def _(w, tmp):
    s = ilc_set(w, tmp)
    (s / "trial_001.csv").unlink()
    with open(s / "trial_001.csv", "wb") as fh:
        fh.truncate(300 * 2 ** 20)
    return validate_argv(s)


@TABLE.case("bounds", "meta.toml of 300 MB", needle="expected a file of at most 1000000 bytes")
def _(w, tmp):
    s = ilc_set(w, tmp)
    (s / "meta.toml").unlink()
    with open(s / "meta.toml", "wb") as fh:
        fh.truncate(300 * 2 ** 20)
    return validate_argv(s)


# --------------------------------------------------------------------------- the test
@pytest.fixture(scope="module")
def world(reliability_world: World) -> World:
    return reliability_world                       # session-scoped (tests/conftest.py): built once per worker


@pytest.mark.parametrize("c", TABLE.cases, ids=TABLE.ids())
def test_case(c, world: World, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    check_case(c, world, tmp_path, capsys)


def test_a_recorded_set_records_what_ran(world: World) -> None:
    """The v2 record of the run's set is the run's configuration (config.toml beside it, the robot file)."""
    import hashlib
    import tomllib

    meta = tomllib.loads((world.ctrl / "meta.toml").read_text())
    cfg = tomllib.loads((world.ctrl / "config.toml").read_text())
    assert meta["version"] == 2 and meta["ilc"]["law"] == "inversion" and meta["ilc"]["advance"] == [1]
    assert meta["controller"]["kp"] == cfg["pd"]["kp"] and meta["controller"]["dob_cutoff_hz"] == cfg["dob"]["cutoff_hz"]
    assert meta["controller"]["delay_samples"] == cfg["plant"]["delay_samples"]
    assert meta["robot"]["model"] == str(world.one.resolve())
    assert meta["robot"]["file_sha256"] == hashlib.sha256(world.one.read_bytes()).hexdigest()
    assert meta["config_sha256"] == hashlib.sha256((world.ctrl / "config.toml").read_bytes()).hexdigest()
