"""What a trial set ran with (trial-log format v2), and whether a configuration agrees with it.

``ctilc run`` records in each set's ``meta.toml`` the settings its trials depended on
(:data:`~ctilc_runtime.experiment.trial_log.RECORD_LAYOUT`): the learning law (name, its gains for the
set's ILC type, the robust filter, the advance, ``zero_phase``), the PD gains, the DOB, the delay, the
velocity filter, the robot (model id and the SHA-256 of its file) and the SHA-256 of the configuration
file written beside the trials.  ``learn`` and ``validate`` rebuild the same record from the
configuration they were given (:func:`settings_record`) and refuse a disagreement
(:func:`check_agreement`), naming the key and both values, unless the user asks ``--as-law`` what
another law would have done: a set recorded with the P-type law learned as inversion gave an input off
by 4.96 on a scale of 3.77 (reliability review).

Values are compared exactly: the record is written with ``repr`` (shortest round trip) from the very
configuration file the set carries, so an unchanged configuration rebuilds it bit for bit.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path
from typing import Any, Mapping, Sequence

from ilc_analysis.exceptions import InvalidParameter

from ctilc_runtime.experiment.runtime_config import RunSettings

__all__ = ["LAW_KEYS", "settings_record", "law_record", "robot_file_sha256", "sha256_of", "check_agreement",
           "config_key", "model_id"]

#: Gains each law records (``ilc.<key>``; per joint unless a whole polynomial), with their defaults.
LAW_KEYS: dict[str, tuple[tuple[str, Any], ...]] = {
    "inversion": (), "p": (("gain", None),), "pd": (("gain", None), ("gain_d", None)),
    "lti": (("l_num", None), ("l_den", None), ("gain", 1.0)), "gradient": (("beta", None),),
    "norm_optimal": (("w_e", 1.0), ("w_dv", None), ("w_v", 0.0)),
}
#: Recorded keys that are not compared (informative, or checked separately).
_NOT_COMPARED = ("config_sha256", "dob.enabled", "robot.file_sha256")


def sha256_of(data: bytes) -> str:
    """Hex SHA-256 of ``data``.

    Examples
    --------
    >>> sha256_of(b"")[:12]
    'e3b0c44298fc'
    """
    return hashlib.sha256(data).hexdigest()


def model_id(model: str) -> str:
    """``robot.model`` as recorded: a builtin name as it is, a file path absolute (a relative path names another
    file from another folder).

    Examples
    --------
    >>> model_id("ra605")
    'ra605'
    """
    from ctilc_runtime.sim.robot.sources import BUILTIN_ROBOTS

    text = str(model)
    return text if text in BUILTIN_ROBOTS else str(Path(text).expanduser().resolve())


@functools.lru_cache(maxsize=16)
def robot_file_sha256(model: str) -> str:
    """SHA-256 (hex) of the model file ``robot.model`` names (the packaged RA605's, a builtin URDF's or the user's).

    Parameters
    ----------
    model : str
        ``ra605``, ``ur5``, ``ur10``, ``panda`` or a URDF/MJCF path.
    """
    from ctilc_runtime.sim.robot.sources import robot_source

    return sha256_of(Path(robot_source(model).path).read_bytes())


def _number(x: Any) -> Any:
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else x


def _plain(value: Any) -> Any:
    """TOML-ready: tuples to lists, numbers to float (ints stay ints)."""
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def config_key(settings: RunSettings, kind: str, key: str) -> str:
    """The configuration key a recorded law gain came from (``ilc.gain_command`` when the command twin is set).

    Parameters
    ----------
    settings : RunSettings
    kind : {"control", "command"}
    key : str
        A recorded key (``ilc.gain``).
    """
    name = key.removeprefix("ilc.")
    if kind == "command" and name + "_command" in settings.config["ilc"]:
        return f"ilc.{name}_command"
    return key


def law_record(settings: RunSettings, kind: str, laws: Sequence[Any]) -> dict[str, Any]:
    """The law part of the record for ILC type ``kind``.

    Parameters
    ----------
    settings : RunSettings
    kind : {"control", "command"}
    laws : sequence of learning laws
        The joints' laws built from ``settings`` (:func:`~ctilc_runtime.experiment.jobs.learning_laws`: their
        advances, in samples, are recorded).

    Returns
    -------
    dict
        ``ilc.law``, ``ilc.learning``, ``ilc.robust_order``, ``ilc.robust_cutoff_hz`` (Hz), ``ilc.zero_phase``,
        ``ilc.advance`` (samples) and the law's gains (:data:`LAW_KEYS`, resolved for ``kind``).
    """
    ilc = settings.config["ilc"]
    name = str(ilc.get("law", "inversion")).replace("-", "_")
    rec: dict[str, Any] = {"ilc.law": name, "ilc.learning": settings.ilc_learning,
                           "ilc.robust_order": int(settings.ilc_robust_order),
                           "ilc.robust_cutoff_hz": [float(f) for f in settings.ilc_robust_cutoff_hz],
                           "ilc.zero_phase": bool(settings.ilc_zero_phase),
                           "ilc.advance": [int(law.advance) for law in laws]}
    suffix = "_command" if kind == "command" else ""
    for key, default in LAW_KEYS.get(name, ()):
        value = ilc.get(key + suffix, ilc.get(key))
        rec[f"ilc.{key}"] = _plain(default if value is None else value)
    return rec


def settings_record(settings: RunSettings, kind: str | None, *, laws: Sequence[Any] = (), dob: bool = True,
                    config_bytes: bytes | None = None) -> dict[str, Any]:
    """The record of a trial set run with ``settings``: law (for an ILC ``kind``), controller, robot, config hash.

    Parameters
    ----------
    settings : RunSettings
    kind : {"control", "command"} or None
        The set's ILC type (None: reference trials without ILC, no law recorded).
    laws : sequence of learning laws, keyword-only
        The joints' laws of ``kind`` (required with an ILC ``kind``).
    dob : bool, keyword-only
        Whether the DOB was in the loop (CT runs without it).
    config_bytes : bytes, keyword-only, optional
        The configuration file written beside the trials (its SHA-256 is recorded).

    Returns
    -------
    dict
        Configuration key -> value (gains in 1/s^2 and 1/s, cutoffs in Hz, delay in samples), the keys of
        :data:`~ctilc_runtime.experiment.trial_log.RECORD_LAYOUT`.
    """
    cfg = settings.config
    rec: dict[str, Any] = {
        "pd.kp": [float(g.kp) for g in settings.controller.gains],
        "pd.kd": [float(g.kd) for g in settings.controller.gains],
        "dob.enabled": bool(dob), "dob.order": int(cfg.get("dob.order")),
        "dob.cutoff_hz": [float(f) for f in cfg.get("dob.cutoff_hz")], "dob.method": str(cfg.get("dob.method")),
        "plant.delay_samples": int(cfg.get("plant.delay_samples")),
        "sensors.velocity_filter_hz": float(cfg.get("sensors.velocity_filter_hz")),
        "robot.model": model_id(settings.robot_model), "robot.file_sha256": robot_file_sha256(str(settings.robot_model)),
    }
    if config_bytes is not None:
        rec["config_sha256"] = sha256_of(config_bytes)
    if kind in ("control", "command"):
        if len(laws) != len(settings.controller.gains):
            raise InvalidParameter(f"laws: expected one learning law per joint ({len(settings.controller.gains)}), "
                                   f"got {len(laws)}")
        rec.update(law_record(settings, kind, laws))
    return rec


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)):
        return (isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)) and len(a) == len(b)
                and all(_same(x, y) for x, y in zip(a, b)))
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    return _number(a) == _number(b) and type(_number(a)) is type(_number(b))


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 120 else text[:117] + "..."


def check_agreement(recorded: Mapping[str, Any], settings: RunSettings, kind: str, *, laws: Sequence[Any],
                    meta_path: Path, source: str) -> None:
    """Raise unless ``settings`` rebuild the ``recorded`` settings of a set (module docstring).

    Parameters
    ----------
    recorded : mapping
        The set's record (:meth:`~ctilc_runtime.experiment.trial_log.TrialSet.recorded`).
    settings : RunSettings
        The configuration given to the command.
    kind : {"control", "command"}
    laws : sequence of learning laws, keyword-only
        The laws of ``settings`` for ``kind``.
    meta_path : Path, keyword-only
        The set's meta.toml (named in the message).
    source : str, keyword-only
        Where ``settings`` came from (named in the message).

    The first disagreement is named: ``ilc.law`` first (the other law keys follow from it), then the keys
    in :data:`~ctilc_runtime.experiment.trial_log.RECORD_LAYOUT` order; the robot file's hash only when
    the model ids agree.

    Raises
    ------
    InvalidParameter
        ``<key>: expected <recorded> as <meta.toml> records (the trials ran with it), got <value> from <source>``.
    """
    configured = settings_record(settings, kind, laws=laws)
    tail = "; pass --as-law to ask what the configured law would have done"
    keys = [k for k in ("ilc.law",) if k in recorded] + [k for k in recorded if k not in _NOT_COMPARED + ("ilc.law",)]
    for key in keys:
        if key in configured and not _same(recorded[key], configured[key]):
            name = config_key(settings, kind, key) if key.startswith("ilc.") else key
            raise InvalidParameter(f"{name}: expected {_show(recorded[key])} as {meta_path} records (the trials ran "
                                   f"with it), got {_show(configured[key])} from {source}{tail}")
    rec_hash, conf_hash = recorded.get("robot.file_sha256"), configured["robot.file_sha256"]
    if rec_hash is not None and recorded.get("robot.model") == configured["robot.model"] and rec_hash != conf_hash:
        raise InvalidParameter(f"robot.model: expected the model file the trials ran with (SHA-256 {str(rec_hash)[:16]}"
                               f"... as {meta_path} records), got {configured['robot.model']!r} with SHA-256 "
                               f"{conf_hash[:16]}... from {source} (the file changed){tail}")
