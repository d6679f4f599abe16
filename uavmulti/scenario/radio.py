"""The ``coverage`` section: which users a UAV covers (``docs/radio.md``).

``model: disk`` (the default, the paper's) covers the users within ``uavs.coverage_radius`` of
the point below a UAV. ``model: a2g`` covers a user when its air-to-ground path loss is at most a
threshold (:mod:`uavmulti.channel`): the environment (a preset name or its four parameters),
the carrier frequency, the threshold (``max_path_loss_db``, or a link budget ``tx_power_dbm``,
``noise_dbm``, ``min_snr_db`` with threshold = tx_power − noise − min_snr; 100 dB when neither is
given) and ``los``: ``mean`` uses the expected path loss (a deterministic disk per altitude),
``random`` draws a line of sight per user and slot.

``model: sinr`` keeps the channel of ``a2g`` and covers a user when its best SINR (signal over
noise plus the other UAVs on its channel, :mod:`uavmulti.sim.sinr`) reaches ``min_sinr_db``, or
its share of the serving UAV's bandwidth gives at least ``min_rate_bps``. It needs
``tx_power_dbm``, the noise (``noise_dbm``, or ``noise_psd_dbm_hz`` over ``bandwidth_hz``),
``bandwidth_hz`` and exactly one of the two criteria; ``reuse`` channels are assigned round-robin.
Its threshold (:attr:`CoverageConfig.threshold_db`) is the interference-free one: the SNR disk,
a superset of the SINR-covered users, which the planners plan with.

The fields of the channel (all but ``model``) keep their defaults with ``model: disk``: any other
value is refused, so that a forgotten ``model: a2g`` is not silently ignored; the SINR fields
likewise with ``model: a2g``.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import model_validator

from ..channel import ENVIRONMENTS, Channel
from .errors import FieldRuleError
from .fields import Count, Model, NonNegativeNum, Num, PositiveNum

__all__ = ["DEFAULT_THRESHOLD_DB", "CoverageConfig", "Environment", "EnvironmentName"]

#: The threshold when neither ``max_path_loss_db`` nor a link budget is given (dB).
DEFAULT_THRESHOLD_DB = 100.0
#: The highest carrier frequency accepted (Hz): far above any radio band, and low enough that
#: the free-space loss of the longest length a scenario allows stays a finite number.
MAX_FREQUENCY_HZ = 1e20
_BUDGET = ("tx_power_dbm", "noise_dbm", "min_snr_db")
#: The fields of ``model: sinr`` alone.
_SINR_ONLY = ("noise_psd_dbm_hz", "bandwidth_hz", "reuse", "min_sinr_db", "min_rate_bps")
#: Accepted ranges of the SINR fields (inclusive): a transmit power of 1 mW to 1 kW, noise powers
#: and densities far around the thermal floor (−174 dBm/Hz), SINR thresholds of ±100 dB.
TX_POWER_DBM = (0.0, 60.0)
NOISE_DBM = (-250.0, 0.0)
NOISE_PSD_DBM_HZ = (-250.0, -100.0)
MAX_BANDWIDTH_HZ = 1e12
MIN_SINR_DB = (-100.0, 100.0)
#: The most bit/s per Hz a ``min_rate_bps`` may ask of one UAV's bandwidth.
MAX_SPECTRAL_EFFICIENCY = 100.0

EnvironmentName = Literal["suburban", "urban", "dense_urban", "highrise_urban"]


class Environment(Model):
    """The four parameters of an environment (those of the presets, in ``docs/radio.md``)."""

    a: PositiveNum
    b: PositiveNum
    eta_los_db: NonNegativeNum
    """Mean excess loss with a line of sight, dB."""
    eta_nlos_db: NonNegativeNum
    """Mean excess loss without a line of sight, dB (≥ eta_los_db)."""

    @model_validator(mode="after")
    def _nlos_not_below_los(self) -> Environment:
        if self.eta_nlos_db < self.eta_los_db:
            raise ValueError(
                f"eta_nlos_db ({self.eta_nlos_db:g} dB) must be at least eta_los_db "
                f"({self.eta_los_db:g} dB), so that the path loss grows with the distance"
            )
        return self


class CoverageConfig(Model):
    model: Literal["disk", "a2g", "sinr"] = "disk"
    environment: EnvironmentName | Environment = "urban"
    frequency_hz: PositiveNum = 2.0e9
    """Carrier frequency, Hz."""
    max_path_loss_db: Num | None = None
    """The threshold, dB (``None``: the link budget if given, else 100 dB)."""
    tx_power_dbm: Num | None = None
    noise_dbm: Num | None = None
    min_snr_db: Num | None = None
    los: Literal["mean", "random"] = "mean"
    noise_psd_dbm_hz: Num | None = None
    """``sinr``: the noise density, dBm/Hz (the noise is it plus 10·log10(bandwidth_hz))."""
    bandwidth_hz: PositiveNum | None = None
    """``sinr``: each UAV's bandwidth (one channel), Hz."""
    reuse: Count = 1
    """``sinr``: channels; UAV i transmits on channel i mod reuse."""
    min_sinr_db: Num | None = None
    min_rate_bps: PositiveNum | None = None

    @model_validator(mode="after")
    def _consistent(self) -> CoverageConfig:
        if self.model == "sinr":
            check_sinr_fields(self)
        else:
            for name in _SINR_ONLY:
                if getattr(self, name) != type(self).model_fields[name].default:
                    raise FieldRuleError(f"coverage.{name}: only with coverage.model: sinr")
        given = [f for f in _BUDGET if getattr(self, f) is not None]
        if self.model == "sinr":
            given = []
        if given and self.max_path_loss_db is not None:
            raise FieldRuleError(
                f"coverage.max_path_loss_db: give either max_path_loss_db or a link budget "
                f"(tx_power_dbm, noise_dbm, min_snr_db), not both (got {', '.join(given)} too)"
            )
        if given and len(given) < len(_BUDGET):
            missing = [f for f in _BUDGET if f not in given]
            raise FieldRuleError(
                f"coverage.{missing[0]}: a link budget needs all three of tx_power_dbm, "
                f"noise_dbm and min_snr_db (missing: {', '.join(missing)})"
            )
        if self.frequency_hz > MAX_FREQUENCY_HZ:
            raise FieldRuleError(
                f"coverage.frequency_hz: {self.frequency_hz:g} Hz is above {MAX_FREQUENCY_HZ:g} Hz"
            )
        if self.model == "disk":
            defaults = type(self).model_fields
            for name in defaults:
                if name != "model" and getattr(self, name) != defaults[name].default:
                    raise FieldRuleError(
                        f"coverage.{name}: only with coverage.model: a2g (the disk model covers "
                        "the users within uavs.coverage_radius)"
                    )
        return self

    @property
    def threshold_db(self) -> float:
        """The coverage threshold, dB: ``max_path_loss_db``, or tx_power − noise − min_snr."""
        if self.max_path_loss_db is not None:
            return float(self.max_path_loss_db)
        if self.model == "sinr":
            assert self.tx_power_dbm is not None
            return float(self.tx_power_dbm - self.noise_total_dbm - self.sinr_floor_db)
        if self.tx_power_dbm is not None:
            assert self.noise_dbm is not None and self.min_snr_db is not None
            return float(self.tx_power_dbm - self.noise_dbm - self.min_snr_db)
        return DEFAULT_THRESHOLD_DB

    @property
    def threshold_field(self) -> str:
        """How messages name the threshold's source."""
        if self.model == "sinr":
            crit = "min_sinr_db" if self.min_sinr_db is not None else "min_rate_bps"
            return f"the interference-free link budget (tx_power_dbm − noise − {crit})"
        if self.tx_power_dbm is not None:
            return "the link budget (tx_power_dbm − noise_dbm − min_snr_db)"
        if self.max_path_loss_db is not None:
            return "coverage.max_path_loss_db"
        return "the default threshold (coverage.max_path_loss_db)"

    @property
    def uses_channel(self) -> bool:
        """Whether coverage follows the air-to-ground channel (``a2g`` and ``sinr``)."""
        return self.model != "disk"

    @property
    def noise_total_dbm(self) -> float:
        """``sinr``: the noise power over a UAV's bandwidth, dBm."""
        if self.noise_dbm is not None:
            return float(self.noise_dbm)
        assert self.noise_psd_dbm_hz is not None and self.bandwidth_hz is not None
        return float(self.noise_psd_dbm_hz + 10.0 * math.log10(self.bandwidth_hz))

    @property
    def sinr_floor_db(self) -> float:
        """``sinr``: the least SINR a covered user has, dB: ``min_sinr_db``, or with
        ``min_rate_bps`` the SINR at which a user alone on its UAV reaches that rate,
        10·log10(2^(min_rate/bandwidth) − 1)."""
        if self.min_sinr_db is not None:
            return float(self.min_sinr_db)
        assert self.min_rate_bps is not None and self.bandwidth_hz is not None
        return 10.0 * math.log10(math.expm1(self.min_rate_bps / self.bandwidth_hz * math.log(2)))

    @property
    def channel(self) -> Channel | None:
        """The channel of ``model: a2g`` and ``sinr`` (None for the disk model); with ``sinr``
        its threshold is the interference-free one (:attr:`threshold_db`)."""
        if not self.uses_channel:
            return None
        env = self.environment
        if isinstance(env, str):
            return Channel.preset(env, self.frequency_hz, self.threshold_db)
        return Channel(
            float(env.a),
            float(env.b),
            float(env.eta_los_db),
            float(env.eta_nlos_db),
            float(self.frequency_hz),
            self.threshold_db,
        )


def _within(name: str, value: float, bounds: tuple[float, float], unit: str) -> None:
    lo, hi = bounds
    if not lo <= value <= hi:
        raise FieldRuleError(
            f"coverage.{name}: {value:g} {unit} is outside [{lo:g}, {hi:g}] {unit}"
        )


def check_sinr_fields(cov: CoverageConfig) -> None:
    """The rules of ``model: sinr`` on its own section (module docstring); the reuse against the
    number of UAVs is a rule of the whole scenario (:mod:`.radio_checks`)."""
    for name in ("max_path_loss_db", "min_snr_db"):
        if getattr(cov, name) is not None:
            raise FieldRuleError(
                f"coverage.{name}: not with coverage.model: sinr (its threshold is min_sinr_db "
                "or min_rate_bps)"
            )
    if cov.tx_power_dbm is None:
        raise FieldRuleError("coverage.tx_power_dbm: coverage.model: sinr needs the UAVs' power")
    _within("tx_power_dbm", cov.tx_power_dbm, TX_POWER_DBM, "dBm")
    if cov.noise_dbm is not None and cov.noise_psd_dbm_hz is not None:
        raise FieldRuleError(
            "coverage.noise_psd_dbm_hz: give the noise once, noise_dbm or noise_psd_dbm_hz "
            "(with bandwidth_hz), not both"
        )
    if cov.noise_dbm is None and cov.noise_psd_dbm_hz is None:
        raise FieldRuleError(
            "coverage.noise_dbm: coverage.model: sinr needs the noise (noise_dbm, or "
            "noise_psd_dbm_hz with bandwidth_hz)"
        )
    if cov.bandwidth_hz is None:
        raise FieldRuleError(
            "coverage.bandwidth_hz: coverage.model: sinr needs each UAV's bandwidth"
        )
    if cov.bandwidth_hz > MAX_BANDWIDTH_HZ:
        raise FieldRuleError(
            f"coverage.bandwidth_hz: {cov.bandwidth_hz:g} Hz is above {MAX_BANDWIDTH_HZ:g} Hz"
        )
    if cov.noise_dbm is not None:
        _within("noise_dbm", cov.noise_dbm, NOISE_DBM, "dBm")
    else:
        assert cov.noise_psd_dbm_hz is not None
        _within("noise_psd_dbm_hz", cov.noise_psd_dbm_hz, NOISE_PSD_DBM_HZ, "dBm/Hz")
    if (cov.min_sinr_db is None) == (cov.min_rate_bps is None):
        raise FieldRuleError(
            "coverage.min_sinr_db: coverage.model: sinr needs exactly one of min_sinr_db and "
            f"min_rate_bps ({'both' if cov.min_sinr_db is not None else 'neither'} given)"
        )
    if cov.min_sinr_db is not None:
        _within("min_sinr_db", cov.min_sinr_db, MIN_SINR_DB, "dB")
    else:
        assert cov.min_rate_bps is not None
        eff = cov.min_rate_bps / cov.bandwidth_hz
        if eff > MAX_SPECTRAL_EFFICIENCY:
            raise FieldRuleError(
                f"coverage.min_rate_bps: {cov.min_rate_bps:g} bit/s over {cov.bandwidth_hz:g} Hz "
                f"asks {eff:g} bit/s/Hz, above {MAX_SPECTRAL_EFFICIENCY:g}"
            )


assert set(EnvironmentName.__args__) == set(ENVIRONMENTS)  # type: ignore[attr-defined]
