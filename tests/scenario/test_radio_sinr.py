"""The ``coverage.model: sinr`` fields: every rule is one line naming the file and the field (the
loader and ``uavmulti validate``, exit 2), the SINR fields are refused with the other models, and
the derived interference-free threshold and radius follow the link budget."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from test_radio_schema import assert_refused

from uavmulti import ScenarioError, load_scenario
from uavmulti.channel import Channel, ground_radius

CLUSTER = "    - {weight: 1.0, mean: [500, 500], variance: 100}\n"


def text(coverage: str, uavs: str = "{altitude: 100, count: 4}") -> str:
    return f"name: t\nusers:\n  clusters:\n{CLUSTER}coverage: {coverage}\nuavs: {uavs}\n"


OK = "model: sinr, tx_power_dbm: 10, noise_dbm: -90, bandwidth_hz: 1.0e6"
SINR = "{" + OK + ", min_sinr_db: 10}"

# (coverage section, uavs section or None, the field the message names, a phrase of it)
REFUSED: dict[str, tuple[str, str | None, str, str]] = {
    "negative_power": (
        "{" + OK.replace("10,", "-5,", 1) + ", min_sinr_db: 10}",
        None,
        "coverage.tx_power_dbm",
        "outside [0, 60] dBm",
    ),
    "absurd_power": (
        "{" + OK.replace("10,", "90,", 1) + ", min_sinr_db: 10}",
        None,
        "coverage.tx_power_dbm",
        "outside",
    ),
    "no_power": (
        "{model: sinr, noise_dbm: -90, bandwidth_hz: 1.0e6, min_sinr_db: 10}",
        None,
        "coverage.tx_power_dbm",
        "needs",
    ),
    "zero_bandwidth": (
        "{" + OK.replace("1.0e6", "0") + ", min_sinr_db: 10}",
        None,
        "coverage.bandwidth_hz",
        "greater than 0",
    ),
    "negative_bandwidth": (
        "{" + OK.replace("1.0e6", "-1") + ", min_sinr_db: 10}",
        None,
        "coverage.bandwidth_hz",
        "greater than 0",
    ),
    "no_bandwidth": (
        "{model: sinr, tx_power_dbm: 10, noise_dbm: -90, min_sinr_db: 10}",
        None,
        "coverage.bandwidth_hz",
        "needs",
    ),
    "reuse_zero": (SINR[:-1] + ", reuse: 0}", None, "coverage.reuse", "greater than 0"),
    "reuse_above_uavs": (SINR[:-1] + ", reuse: 5}", None, "coverage.reuse", "5 channels for 4"),
    "both_criteria": (
        SINR[:-1] + ", min_rate_bps: 2.0e5}",
        None,
        "coverage.min_sinr_db",
        "exactly one of min_sinr_db and min_rate_bps (both given)",
    ),
    "neither_criterion": ("{" + OK + "}", None, "coverage.min_sinr_db", "(neither given)"),
    "noise_twice": (
        SINR[:-1] + ", noise_psd_dbm_hz: -174}",
        None,
        "coverage.noise_psd_dbm_hz",
        "give the noise once",
    ),
    "no_noise": (
        "{model: sinr, tx_power_dbm: 10, bandwidth_hz: 1.0e6, min_sinr_db: 10}",
        None,
        "coverage.noise_dbm",
        "needs the noise",
    ),
    "absurd_noise": (SINR.replace("-90", "-400"), None, "coverage.noise_dbm", "outside"),
    "absurd_rate": (
        "{" + OK + ", min_rate_bps: 1.0e9}",
        None,
        "coverage.min_rate_bps",
        "1000 bit/s/Hz",
    ),
    "snr_threshold_with_sinr": (
        SINR[:-1] + ", min_snr_db: 3}",
        None,
        "coverage.min_snr_db",
        "not with coverage.model: sinr",
    ),
    "sinr_field_with_a2g": (
        "{model: a2g, reuse: 2}",
        None,
        "coverage.reuse",
        "only with coverage.model: sinr",
    ),
    "sinr_field_with_disk": (
        "{bandwidth_hz: 1.0e6}",
        "{count: 4}",
        "coverage.bandwidth_hz",
        "only with coverage.model: sinr",
    ),
    "capacity_with_sinr": (
        SINR,
        "{altitude: 100, count: 4, capacity: 5}",
        "uavs.capacity",
        "not with coverage.model: sinr",
    ),
    "sinr_without_altitude": (SINR, "{count: 4}", "uavs.altitude", "coverage.model: sinr needs"),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_refused_in_one_line_naming_file_and_field(tmp_path: Path, capsys, case: str) -> None:
    coverage, uavs, field, phrase = REFUSED[case]
    assert_refused(
        tmp_path, capsys, text(coverage, uavs) if uavs else text(coverage), field, phrase
    )


def test_reuse_checked_again_after_a_team_override(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(text(SINR[:-1] + ", reuse: 4}"), encoding="utf-8")
    scn = load_scenario(path)
    with pytest.raises(ScenarioError, match="coverage.reuse: 4 channels for 2 UAVs"):
        scn.replace(n_uavs=2)


def test_interference_free_threshold_and_radius(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(text(SINR), encoding="utf-8")
    scn = load_scenario(path)
    # 10 dBm − (−90 dBm) − 10 dB = 90 dB
    assert scn.coverage.threshold_db == 90.0
    assert scn.radii == (ground_radius(100.0, Channel.preset("urban", 2e9, 90.0)),)
    assert scn.coverage_radius == scn.radii[0]
    # the noise as a density: −174 dBm/Hz + 10·log10(1e6) = −114 dBm
    path.write_text(
        text(
            "{model: sinr, tx_power_dbm: 10, noise_psd_dbm_hz: -174, bandwidth_hz: 1.0e6, "
            "min_rate_bps: 1.0e6}"
        ),
        encoding="utf-8",
    )
    cov = load_scenario(path).coverage
    assert cov.noise_total_dbm == pytest.approx(-114.0)
    # min rate = bandwidth: γ₀ = 2^1 − 1 = 1 (0 dB): threshold 10 + 114 − 0 = 124 dB
    assert cov.sinr_floor_db == pytest.approx(0.0, abs=1e-12)
    assert cov.threshold_db == pytest.approx(124.0)
    assert math.isfinite(cov.threshold_db)


def test_bundled_sinr_scenario_loads() -> None:
    scn = load_scenario("radio/sinr_k4_urban")
    assert scn.coverage.model == "sinr" and scn.uavs.count == 4
    assert scn.coverage.threshold_db == 90.0
