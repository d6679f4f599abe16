"""The ``coverage`` section: which users a UAV covers (``docs/radio.md``).

``model: disk`` (the default, the paper's) covers the users within ``uavs.coverage_radius`` of
the point below a UAV. ``model: a2g`` covers a user when its air-to-ground path loss is at most a
threshold (:mod:`uavmulti.channel`): the environment (a preset name or its four parameters),
the carrier frequency, the threshold (``max_path_loss_db``, or a link budget ``tx_power_dbm``,
``noise_dbm``, ``min_snr_db`` with threshold = tx_power − noise − min_snr; 100 dB when neither is
given) and ``los``: ``mean`` uses the expected path loss (a deterministic disk per altitude),
``random`` draws a line of sight per user and slot.

The fields of the channel (all but ``model``) keep their defaults with ``model: disk``: any other
value is refused, so that a forgotten ``model: a2g`` is not silently ignored.
"""

from __future__ import annotations

from typing import Literal

from pydantic import model_validator

from ..channel import ENVIRONMENTS, Channel
from .errors import FieldRuleError
from .fields import Model, NonNegativeNum, Num, PositiveNum

__all__ = ["DEFAULT_THRESHOLD_DB", "CoverageConfig", "Environment", "EnvironmentName"]

#: The threshold when neither ``max_path_loss_db`` nor a link budget is given (dB).
DEFAULT_THRESHOLD_DB = 100.0
#: The highest carrier frequency accepted (Hz): far above any radio band, and low enough that
#: the free-space loss of the longest length a scenario allows stays a finite number.
MAX_FREQUENCY_HZ = 1e20
_BUDGET = ("tx_power_dbm", "noise_dbm", "min_snr_db")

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
    model: Literal["disk", "a2g"] = "disk"
    environment: EnvironmentName | Environment = "urban"
    frequency_hz: PositiveNum = 2.0e9
    """Carrier frequency, Hz."""
    max_path_loss_db: Num | None = None
    """The threshold, dB (``None``: the link budget if given, else 100 dB)."""
    tx_power_dbm: Num | None = None
    noise_dbm: Num | None = None
    min_snr_db: Num | None = None
    los: Literal["mean", "random"] = "mean"

    @model_validator(mode="after")
    def _consistent(self) -> CoverageConfig:
        given = [f for f in _BUDGET if getattr(self, f) is not None]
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
        if self.tx_power_dbm is not None:
            assert self.noise_dbm is not None and self.min_snr_db is not None
            return float(self.tx_power_dbm - self.noise_dbm - self.min_snr_db)
        return DEFAULT_THRESHOLD_DB

    @property
    def threshold_field(self) -> str:
        """How messages name the threshold's source."""
        if self.tx_power_dbm is not None:
            return "the link budget (tx_power_dbm − noise_dbm − min_snr_db)"
        if self.max_path_loss_db is not None:
            return "coverage.max_path_loss_db"
        return "the default threshold (coverage.max_path_loss_db)"

    @property
    def channel(self) -> Channel | None:
        """The channel of ``model: a2g`` (None for the disk model)."""
        if self.model != "a2g":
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


assert set(EnvironmentName.__args__) == set(ENVIRONMENTS)  # type: ignore[attr-defined]
