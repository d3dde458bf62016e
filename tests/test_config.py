"""Configuration: defaults, files, --set overrides and every error path."""

import pytest

from ilc_analysis import paper
from ilc_analysis.config.schema import load_config, parse_override
from ilc_analysis.exceptions import ConfigError


def test_default_is_the_paper():
    c = load_config()
    assert c.get("pd.kp") == paper.KP and c.get("pd.kd") == paper.KD
    assert c.get("dob.cutoff_hz") == paper.DOB_CUTOFF_HZ
    assert c.get("ilc.robust_cutoff_hz") == paper.ROBUST_CUTOFF_HZ
    assert c.get("sampling.T_s") == paper.SAMPLING_PERIOD_S


def test_file_and_overrides(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[ilc]\ntype = "command"\nrobust_cutoff_hz = 5\n[plant]\ndelay_samples = 2\n')
    c = load_config(f, ["plant.inertia_ratio=[1, 1, 1, 1, 1, 1.5]", "ilc.zero_phase=true", "ilc.type=control"])
    assert c.get("ilc.robust_cutoff_hz") == (5.0,) * 6
    assert c.get("plant.delay_samples") == 2
    assert c.joint("plant.inertia_ratio", 5) == 1.5
    assert c.get("ilc.zero_phase") is True and c.get("ilc.type") == "control"
    assert c.source == str(f)


@pytest.mark.parametrize("override,needle", [
    ("pd.kp=[1, 2]", "pd.kp: expected 6 values"),
    ("foo.x=1", "foo: unknown section"),
    ("pd.kx=1", "pd.kx: unknown key"),
    ("ilc.type=xx", "ilc.type: expected one of"),
    ("pd.kp=-1", r"pd.kp\[0\]: expected a value in \[1e-06, 1e\+10\], got -1"),
    ("dob.order=1.5", "dob.order: expected an int"),
    ("plant.delay_samples=-1", r"plant.delay_samples: expected an integer in \[0, 50\]"),
    ("plant.delay_samples=1000", r"plant.delay_samples: expected an integer in \[0, 50\]"),
    ("ilc.robust_cutoff_hz=600", r"ilc.robust_cutoff_hz\[0\]: expected below the Nyquist frequency 500 Hz"),
    ("dob.cutoff_hz=[15, 15, 8, 15, 30, 500]", r"dob.cutoff_hz\[5\]: expected below the Nyquist"),
    ("ilc.zero_phase=1", "ilc.zero_phase: expected a bool"),
    ("sampling.T_s=[1, 2]", "sampling.T_s: expected a single float"),
    ("pd.kp=nan", r"pd.kp\[0\]: expected a finite number"),
    ("nodot=1", "--set: expected SECTION.KEY=VALUE"),
])
def test_override_errors_name_the_key(override, needle):
    with pytest.raises(ConfigError, match=needle):
        load_config(overrides=[override])


def test_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="--config: expected an existing TOML file"):
        load_config(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[pd\nkp = 1")
    with pytest.raises(ConfigError, match="--config: expected valid TOML"):
        load_config(bad)
    unknown = tmp_path / "u.toml"
    unknown.write_text("[robots]\nx = 1\n")
    with pytest.raises(ConfigError, match="robots: unknown section"):
        load_config(unknown)


def test_parse_override_bare_word_is_string():
    assert parse_override("ilc.type=command") == ("ilc", "type", "command")
    assert parse_override("pd.kp=[1, 2.5]") == ("pd", "kp", [1, 2.5])
