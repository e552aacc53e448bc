"""Link models: how long a message takes, whether it is lost, how far it reaches.

Each model is a frozen dataclass whose fields are its settings (SI units, seconds and
metres; decibels where named ``_db``/``_dbm``), registered under a name a mission can use:
:data:`DELAYS`, :data:`LOSSES`, :data:`RANGES`.  A model draws for many links at once:
``links`` is an index array (M,) into the per-link state (a link is an ordered pair
receiver <- sender, index ``receiver * N + sender``), each link at most once per call, and
the draws come from the generator the caller passes (seeded; one per model, so that
switching one model on does not change another's draws).  Every call draws the same number
of variates whatever the outcome, so a run's draws depend only on which links were tried.

Gilbert-Elliott (delay and loss): a two-state Markov chain per link, stepped once per
message on that link before the message's outcome is drawn; from good it goes bad with
probability ``p_good_bad``, from bad it goes good with ``p_bad_good``.  The chain starts in
its stationary distribution (bad with probability p_gb / (p_gb + p_bg)), so every message
sees it stationary: the long-run bad fraction is p_gb / (p_gb + p_bg) and a bad spell lasts
1 / p_bg messages on average.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.registry import Registry
from mjswarm.settings import check_number

__all__ = [
    "DELAYS",
    "LOSSES",
    "RANGES",
    "BernoulliLoss",
    "ConstantDelay",
    "DelayModel",
    "DiskRange",
    "ExponentialDelay",
    "GilbertElliottDelay",
    "GilbertElliottLoss",
    "LogDistanceRange",
    "LossModel",
    "NoLoss",
    "RangeModel",
    "UniformDelay",
    "UnlimitedRange",
]


class DelayModel(Protocol):
    """Draws each message's delay [s] on its link."""

    @property
    def mean(self) -> float:
        """The long-run mean delay [s]."""
        ...

    def start(self, rng: np.random.Generator, links: int) -> np.ndarray:
        """Per-link state for ``links`` links (an empty array when the model has none)."""
        ...

    def sample(self, rng: np.random.Generator, state: np.ndarray, links: np.ndarray) -> np.ndarray:
        """Shape (M,) delays [s] >= 0 for messages on ``links`` (M,); advances ``state``."""
        ...


class LossModel(Protocol):
    """Decides which messages a link loses."""

    def start(self, rng: np.random.Generator, links: int) -> np.ndarray:
        """Per-link state for ``links`` links (an empty array when the model has none)."""
        ...

    def lost(self, rng: np.random.Generator, state: np.ndarray, links: np.ndarray) -> np.ndarray:
        """Shape (M,) bool, True where the message on ``links`` (M,) is lost; advances ``state``."""
        ...


class RangeModel(Protocol):
    """Decides which messages reach their receiver over their distance."""

    @property
    def limited(self) -> bool:
        """False when every distance is in range (no distances need computing)."""
        ...

    def reached(self, rng: np.random.Generator, distance: np.ndarray) -> np.ndarray:
        """Shape (M,) bool, True where a message over ``distance`` (M,) [m] is received."""
        ...


#: Delay models a mission can name under ``network.delay.type``.
DELAYS: Registry[type] = Registry("link delay")
#: Loss models a mission can name under ``network.loss.type``.
LOSSES: Registry[type] = Registry("link loss")
#: Range models a mission can name under ``network.range.type``.
RANGES: Registry[type] = Registry("link range")

_NO_STATE = np.zeros(0, dtype=bool)


def _probability(value: float, where: str) -> float:
    return check_number(value, where, minimum=0.0, maximum=1.0)


def _ordered(model: object, low: str, high: str) -> None:
    """Check and store two delays [s] >= 0 of a frozen ``model`` with ``high >= low``."""
    lo = check_number(getattr(model, low), low, minimum=0.0)
    hi = check_number(getattr(model, high), high, minimum=0.0)
    if hi < lo:
        raise ConfigError(f"{high}: must be >= {low} ({lo:g} s), got {hi:g}")
    object.__setattr__(model, low, lo)
    object.__setattr__(model, high, hi)


class _Stateless:
    """A model without per-link state."""

    def start(self, rng: np.random.Generator, links: int) -> np.ndarray:
        return _NO_STATE


def _chain_start(rng: np.random.Generator, links: int, p_gb: float, p_bg: float) -> np.ndarray:
    """Per-link Gilbert-Elliott state (True = bad), drawn from the stationary distribution."""
    total = p_gb + p_bg
    bad = p_gb / total if total > 0 else 0.0
    return rng.random(links) < bad


def _chain_step(
    rng: np.random.Generator, state: np.ndarray, links: np.ndarray, p_gb: float, p_bg: float
) -> np.ndarray:
    """One step of each link's chain in ``links``; returns the new states (M,), True = bad."""
    u = rng.random(links.size)
    bad = np.where(state[links], u >= p_bg, u < p_gb)
    state[links] = bad
    return bad


# ------------------------------------------------------------------------------ delays


@DELAYS.register("constant")
@dataclass(frozen=True, kw_only=True)
class ConstantDelay(_Stateless):
    """Every message takes ``delay`` [s] (default 0: delivered at once)."""

    delay: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "delay", check_number(self.delay, "delay", minimum=0.0))

    @property
    def mean(self) -> float:
        return self.delay

    def sample(self, rng: np.random.Generator, state: np.ndarray, links: np.ndarray) -> np.ndarray:
        return np.full(links.size, self.delay)


@DELAYS.register("uniform")
@dataclass(frozen=True, kw_only=True)
class UniformDelay(_Stateless):
    """Delays uniform on [``low``, ``high``] [s], independent per message."""

    low: float = 0.0
    high: float = 0.0

    def __post_init__(self) -> None:
        _ordered(self, "low", "high")

    @property
    def mean(self) -> float:
        return 0.5 * (self.low + self.high)

    def sample(self, rng: np.random.Generator, state: np.ndarray, links: np.ndarray) -> np.ndarray:
        return self.low + (self.high - self.low) * rng.random(links.size)


@DELAYS.register("exponential")
@dataclass(frozen=True, kw_only=True)
class ExponentialDelay(_Stateless):
    """``minimum`` [s] plus an exponential delay, mean ``mean`` [s] in all (>= minimum)."""

    minimum: float = 0.0
    mean: float = 0.0

    def __post_init__(self) -> None:
        _ordered(self, "minimum", "mean")

    def sample(self, rng: np.random.Generator, state: np.ndarray, links: np.ndarray) -> np.ndarray:
        return self.minimum + (self.mean - self.minimum) * rng.standard_exponential(links.size)


@DELAYS.register("gilbert_elliott")
@dataclass(frozen=True, kw_only=True)
class GilbertElliottDelay:
    """Bursty delay: ``good`` [s] in the good state, ``bad`` [s] in the bad one.

    The state is a Gilbert-Elliott chain per link (see the module docstring).  A message
    sent just after a bad spell can overtake one sent during it: out-of-order delivery.
    """

    good: float = 0.0
    bad: float = 0.0
    p_good_bad: float = 0.0
    p_bad_good: float = 1.0

    def __post_init__(self) -> None:
        for name in ("good", "bad"):
            object.__setattr__(self, name, check_number(getattr(self, name), name, minimum=0.0))
        for name in ("p_good_bad", "p_bad_good"):
            object.__setattr__(self, name, _probability(getattr(self, name), name))

    @property
    def mean(self) -> float:
        total = self.p_good_bad + self.p_bad_good
        bad = self.p_good_bad / total if total > 0 else 0.0
        return (1.0 - bad) * self.good + bad * self.bad

    def start(self, rng: np.random.Generator, links: int) -> np.ndarray:
        return _chain_start(rng, links, self.p_good_bad, self.p_bad_good)

    def sample(self, rng: np.random.Generator, state: np.ndarray, links: np.ndarray) -> np.ndarray:
        bad = _chain_step(rng, state, links, self.p_good_bad, self.p_bad_good)
        return np.where(bad, self.bad, self.good)


# ------------------------------------------------------------------------------ losses


@LOSSES.register("none")
@dataclass(frozen=True, kw_only=True)
class NoLoss(_Stateless):
    """No message is lost."""

    def lost(self, rng: np.random.Generator, state: np.ndarray, links: np.ndarray) -> np.ndarray:
        return np.zeros(links.size, dtype=bool)


@LOSSES.register("bernoulli")
@dataclass(frozen=True, kw_only=True)
class BernoulliLoss(_Stateless):
    """Each message lost independently with ``probability`` (0-1)."""

    probability: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "probability", _probability(self.probability, "probability"))

    def lost(self, rng: np.random.Generator, state: np.ndarray, links: np.ndarray) -> np.ndarray:
        return rng.random(links.size) < self.probability


@LOSSES.register("gilbert_elliott")
@dataclass(frozen=True, kw_only=True)
class GilbertElliottLoss:
    """Loss in bursts: a Gilbert-Elliott chain per link (see the module docstring).

    A message is lost with probability ``loss_good`` in the good state and ``loss_bad`` in
    the bad one (defaults 0 and 1, Gilbert's model: every bad spell is a burst of losses of
    mean length 1 / ``p_bad_good`` messages).  Long-run delivery ratio:
    1 - (pi_g loss_good + pi_b loss_bad), pi_b = p_good_bad / (p_good_bad + p_bad_good).
    """

    p_good_bad: float = 0.0
    p_bad_good: float = 1.0
    loss_good: float = 0.0
    loss_bad: float = 1.0

    def __post_init__(self) -> None:
        for name in ("p_good_bad", "p_bad_good", "loss_good", "loss_bad"):
            object.__setattr__(self, name, _probability(getattr(self, name), name))

    def start(self, rng: np.random.Generator, links: int) -> np.ndarray:
        return _chain_start(rng, links, self.p_good_bad, self.p_bad_good)

    def lost(self, rng: np.random.Generator, state: np.ndarray, links: np.ndarray) -> np.ndarray:
        bad = _chain_step(rng, state, links, self.p_good_bad, self.p_bad_good)
        return rng.random(links.size) < np.where(bad, self.loss_bad, self.loss_good)


# ------------------------------------------------------------------------------ range


@RANGES.register("unlimited")
@dataclass(frozen=True, kw_only=True)
class UnlimitedRange:
    """Every distance is in range."""

    @property
    def limited(self) -> bool:
        return False

    def reached(self, rng: np.random.Generator, distance: np.ndarray) -> np.ndarray:
        return np.ones(np.shape(distance), dtype=bool)


@RANGES.register("disk")
@dataclass(frozen=True, kw_only=True)
class DiskRange:
    """Received exactly when the distance is at most ``radius`` [m]."""

    radius: float = 10.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", check_number(self.radius, "radius", positive=True))

    @property
    def limited(self) -> bool:
        return True

    def reached(self, rng: np.random.Generator, distance: np.ndarray) -> np.ndarray:
        return np.asarray(distance) <= self.radius


@RANGES.register("log_distance")
@dataclass(frozen=True, kw_only=True)
class LogDistanceRange:
    """Log-distance path loss with Gaussian shadowing against a sensitivity.

    Path loss PL(d) = ``reference_loss_db`` + 10 ``exponent`` log10(d / ``reference_distance``)
    [dB] (d below the reference distance counts as the reference distance).  A message is
    received when ``tx_power_dbm`` - PL(d) - X >= ``sensitivity_dbm``, X ~ N(0,
    ``shadowing_db``^2) drawn per message: with probability
    Phi((tx_power_dbm - PL(d) - sensitivity_dbm) / shadowing_db).

    Defaults: a 2.4 GHz radio at 0 dBm (free-space loss about 40 dB at 1 m, exponent 2,
    4 dB shadowing) with a -94 dBm sensitivity: the median range is 10^(54 / 20) = 501 m.
    Among buildings the exponent is about 2.7-3.5.
    """

    tx_power_dbm: float = 0.0
    reference_loss_db: float = 40.0
    reference_distance: float = 1.0
    exponent: float = 2.0
    shadowing_db: float = 4.0
    sensitivity_dbm: float = -94.0

    def __post_init__(self) -> None:
        for name in ("tx_power_dbm", "reference_loss_db", "sensitivity_dbm"):
            object.__setattr__(self, name, check_number(getattr(self, name), name))
        object.__setattr__(
            self,
            "reference_distance",
            check_number(self.reference_distance, "reference_distance", positive=True),
        )
        object.__setattr__(self, "exponent", check_number(self.exponent, "exponent", positive=True))
        object.__setattr__(
            self, "shadowing_db", check_number(self.shadowing_db, "shadowing_db", minimum=0.0)
        )

    @property
    def limited(self) -> bool:
        return True

    def margin_db(self, distance: np.ndarray) -> np.ndarray:
        """Mean received power over the sensitivity [dB] at ``distance`` (M,) [m]."""
        d = np.maximum(np.asarray(distance, dtype=np.float64), self.reference_distance)
        loss = self.reference_loss_db + 10.0 * self.exponent * np.log10(d / self.reference_distance)
        out: np.ndarray = self.tx_power_dbm - loss - self.sensitivity_dbm
        return out

    def median_range(self) -> float:
        """The distance at which half the messages are received [m]."""
        margin = self.tx_power_dbm - self.reference_loss_db - self.sensitivity_dbm
        return self.reference_distance * 10.0 ** (max(margin, 0.0) / (10.0 * self.exponent))

    def reached(self, rng: np.random.Generator, distance: np.ndarray) -> np.ndarray:
        margin = self.margin_db(distance)
        shadow = self.shadowing_db * rng.standard_normal(margin.shape)
        return margin - shadow >= 0.0
