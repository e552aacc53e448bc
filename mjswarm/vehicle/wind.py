"""Wind: a constant mean, discrete gusts and Dryden turbulence, per drone, seeded.

The air velocity each drone flies in (world frame, m/s) is

    v_air(t) = mean + sum_j gust_j(t) + turbulence_i(t).

- ``mean``: a constant vector.
- gusts: the "1 - cosine" discrete gust of MIL-F-8785C (sec. 3.7.3), as a function of
  time: ``gust(t) = amplitude / 2 (1 - cos(2 pi (t - start) / duration))`` for
  ``start <= t <= start + duration``, zero outside (the same gust on every drone).
- turbulence: the Dryden forms of MIL-F-8785C (sec. 3.7.2) / MIL-HDBK-1797, frozen
  turbulence carried past the drone at the speed ``V`` (Taylor's hypothesis). With
  ``T = L / V``, the one-sided power spectra in temporal frequency ``omega`` [rad/s],
  each integrating to ``sigma^2``, are

      Phi_u(omega) = sigma_u^2 (2 T / pi) / (1 + (T omega)^2),
      Phi_v(omega) = sigma_v^2 (T / pi) (1 + 3 (T omega)^2) / (1 + (T omega)^2)^2,

  and ``Phi_w`` as ``Phi_v``; the shaping filters are ``sqrt(2 T) / (1 + T s)`` and
  ``sqrt(T) (1 + sqrt(3) T s) / (1 + T s)^2`` on white noise of unit intensity. ``u``
  is along the mean wind's horizontal direction (world x when there is none), ``v``
  horizontal across it, ``w`` vertical. Each drone has its own independent
  realisation, drawn from the run's seed. The filters are discretised exactly for a
  piecewise-white input (Van Loan's method: ``x_{k+1} = Phi x_k + q_k`` with ``q_k``
  Gaussian of the exact covariance), so the sampled process has the continuous
  spectrum (aliased) at any step. The step itself is :func:`mjswarm.kernels.aero.wind_step`
  (compiled; the physics substeps run it without Python), on NumPy's normal draws.

Default scales (MIL-F-8785C low altitude, h in feet): ``L_w = h``,
``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``, at the ``altitude`` setting (20 m:
``L_w = 20 m``, ``L_u = L_v = 116 m``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from mjswarm.errors import ConfigError
from mjswarm.kernels.aero import gusts_at, wind_step
from mjswarm.settings import check_array, check_number, settings_from_mapping

__all__ = ["Gust", "Turbulence", "Wind", "WindSettings", "dryden_psd", "mil_length_scales"]

FEET = 0.3048


def mil_length_scales(altitude: float) -> np.ndarray:
    """MIL-F-8785C low-altitude Dryden scale lengths ``[L_u, L_v, L_w]`` [m] at ``altitude`` [m]."""
    h = max(float(altitude), 10 * FEET) / FEET  # the spec's forms hold from 10 ft
    lu = h / (0.177 + 0.000823 * h) ** 1.2
    return np.array([lu, lu, h]) * FEET


def dryden_psd(
    omega: np.ndarray, sigma: float, length: float, speed: float, axis: str
) -> np.ndarray:
    """The Dryden one-sided PSD [(m/s)^2 / (rad/s)] of component ``axis`` ('u', 'v', 'w')."""
    t = length / speed
    x2 = (t * np.asarray(omega, dtype=np.float64)) ** 2
    if axis == "u":
        return sigma**2 * (2 * t / math.pi) / (1 + x2)
    return sigma**2 * (t / math.pi) * (1 + 3 * x2) / (1 + x2) ** 2


@dataclass(frozen=True)
class Gust:
    """A "1 - cosine" gust: peak ``amplitude`` [m/s] (world) from ``start`` for ``duration`` [s]."""

    start: float
    duration: float
    amplitude: tuple[float, float, float]


@dataclass(frozen=True, kw_only=True)
class Turbulence:
    """Dryden turbulence settings (``physics.wind.turbulence``).

    Attributes:
        sigma: ``(3,)`` [sigma_u, sigma_v, sigma_w] intensities [m/s] (a number: all three).
        length_scales: ``(3,)`` [L_u, L_v, L_w] [m]; None: MIL-F-8785C's at ``altitude``.
        altitude: the altitude of the default scale lengths [m].
        airspeed: the speed ``V`` that carries the frozen turbulence past the drone [m/s];
            None: the mean wind's speed, at least 1 m/s.
    """

    sigma: Any = 0.0
    length_scales: Any = None
    altitude: float = 20.0
    airspeed: float | None = None

    def __post_init__(self) -> None:
        sigma = np.broadcast_to(np.asarray(self.sigma, dtype=object), (3,))
        sig = check_array(list(sigma), "sigma", (3,))
        if (sig < 0).any():
            raise ConfigError(f"sigma: must be >= 0 m/s, got {self.sigma!r}")
        object.__setattr__(self, "sigma", tuple(float(v) for v in sig))
        if self.length_scales is not None:
            ls = check_array(self.length_scales, "length_scales", (3,))
            if (ls <= 0).any():
                raise ConfigError(f"length_scales: must be > 0 m, got {self.length_scales!r}")
            object.__setattr__(self, "length_scales", tuple(float(v) for v in ls))
        check_number(self.altitude, "altitude", positive=True)
        if self.airspeed is not None:
            check_number(self.airspeed, "airspeed", positive=True)

    @property
    def on(self) -> bool:
        return any(s > 0 for s in self.sigma)


@dataclass(frozen=True, kw_only=True)
class WindSettings:
    """The wind (``physics.wind``): mean, gusts, turbulence.

    Attributes:
        mean: ``(3,)`` constant wind [m/s], world frame.
        gusts: "1 - cosine" gusts, each ``{start, duration, amplitude: [x, y, z]}``.
        turbulence: Dryden turbulence (:class:`Turbulence` or its mapping).
    """

    mean: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gusts: tuple[Any, ...] = ()
    turbulence: Any = None

    def __post_init__(self) -> None:
        mean = check_array(self.mean, "mean", (3,))
        object.__setattr__(self, "mean", tuple(float(v) for v in mean))
        gusts = []
        if not isinstance(self.gusts, (tuple, list)):
            raise ConfigError("gusts: expected a list of {start, duration, amplitude}")
        for j, g in enumerate(self.gusts):
            if isinstance(g, Gust):
                gusts.append(g)
                continue
            if not isinstance(g, Mapping) or set(g) != {"start", "duration", "amplitude"}:
                raise ConfigError(
                    f"gusts[{j}]: expected a mapping with exactly start, duration, amplitude"
                )
            amp = check_array(g["amplitude"], f"gusts[{j}].amplitude", (3,))
            gusts.append(
                Gust(
                    start=check_number(g["start"], f"gusts[{j}].start", minimum=0.0),
                    duration=check_number(g["duration"], f"gusts[{j}].duration", positive=True),
                    amplitude=(float(amp[0]), float(amp[1]), float(amp[2])),
                )
            )
        object.__setattr__(self, "gusts", tuple(gusts))
        turb = settings_from_mapping(Turbulence, self.turbulence, "turbulence")
        object.__setattr__(self, "turbulence", turb)

    @property
    def calm(self) -> bool:
        """No wind at all."""
        return not any(self.mean) and not self.gusts and not self.turbulence.on


def _discretise(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of ``dx = A x dt + B dW`` (unit intensity): ``(Phi, chol(Q))``."""
    k = a.shape[0]
    m = np.zeros((2 * k, 2 * k))
    m[:k, :k] = -a
    m[:k, k:] = b @ b.T
    m[k:, k:] = a.T
    e = scipy.linalg.expm(m * dt)
    phi = e[k:, k:].T
    q = phi @ e[:k, k:]
    q = 0.5 * (q + q.T)
    return phi, np.linalg.cholesky(q)


class Wind:
    """The wind of ``n`` drones, advanced one physics step per :meth:`step`.

    Args:
        settings: the wind's settings.
        n: number of drones.
        dt: the physics step [s].
        seed: the run's seed (each drone's turbulence is its own stream of it).
    """

    def __init__(self, settings: WindSettings, n: int, dt: float, seed: int) -> None:
        self.settings = settings
        self.n, self.dt, self.seed = n, float(dt), int(seed)
        self.mean = np.asarray(settings.mean, dtype=np.float64)
        #: ``(n, 3)`` the air velocity of the last :meth:`step` [m/s] (zero before the first)
        self.velocity = np.zeros((n, 3))
        turb = settings.turbulence
        self._turb = turb.on
        horizontal = np.hypot(self.mean[0], self.mean[1])
        speed = (
            turb.airspeed
            if turb.airspeed is not None
            else max(1.0, float(np.linalg.norm(self.mean)))
        )
        self.airspeed = float(speed)
        self.length_scales = (
            np.asarray(turb.length_scales, dtype=np.float64)
            if turb.length_scales is not None
            else mil_length_scales(turb.altitude)
        )
        self.sigma = np.asarray(turb.sigma, dtype=np.float64)
        # turbulence axes (u, v, w) in the world frame: rows of world_R_turb^T
        ex = self.mean[:2] / horizontal if horizontal > 0 else np.array([1.0, 0.0])
        self.axes = np.array([[ex[0], ex[1], 0.0], [-ex[1], ex[0], 0.0], [0.0, 0.0, 1.0]])
        # u: one state; v, w: two states each -> five states per drone, one linear map
        blocks_phi, blocks_l, out = [], [], []
        for j, axis in enumerate("uvw"):
            t = self.length_scales[j] / self.airspeed
            if axis == "u":
                a = np.array([[-1.0 / t]])
                b = np.array([[1.0]])
                c = np.array([[math.sqrt(2.0 * t) / t]])
            else:
                a = np.array([[0.0, 1.0], [-1.0 / t**2, -2.0 / t]])
                b = np.array([[0.0], [1.0]])
                c = math.sqrt(t) * np.array([[1.0 / t**2, math.sqrt(3.0) / t]])
            phi, chol = _discretise(a, b, self.dt)
            blocks_phi.append(phi)
            blocks_l.append(chol)
            out.append(c * self.sigma[j])
        self._phi_t = np.ascontiguousarray(scipy.linalg.block_diag(*blocks_phi).T)  # x @ phi_t
        self._l_t = np.ascontiguousarray(scipy.linalg.block_diag(*blocks_l).T)
        # state (5,) -> world velocity (3,): C (3, 5), then turbulence axes to world
        c_full = scipy.linalg.block_diag(*out)  # (3, 5)
        self._out_t = np.ascontiguousarray((self.axes.T @ c_full).T)  # (5, 3)
        self._state = np.zeros((n, 5))
        #: ``(G, 5)`` the gusts: start, duration, amplitude (x, y, z)
        self.gust_table = np.array(
            [(g.start, g.duration, *g.amplitude) for g in settings.gusts], dtype=np.float64
        ).reshape(-1, 5)
        self._noise = np.zeros((n, 5))
        self._rng = np.random.default_rng()
        self.reset()

    @property
    def turbulent(self) -> bool:
        """Whether the wind has turbulence (a filter state and noise)."""
        return self._turb

    def kernel_args(self) -> tuple[np.ndarray, ...]:
        """The arrays :func:`mjswarm.kernels.aero.wind_step` steps this wind with: the mean,
        the gusts, the filter's state (stepped in place), ``Phi^T``, ``L^T``, ``C^T``."""
        return (self.mean, self.gust_table, self._state, self._phi_t, self._l_t, self._out_t)

    def draw(self, out: np.ndarray) -> None:
        """The turbulence's white noise of the next ``out.shape[0]`` steps into ``out``
        ``(K, n, 5)``: the draws ``K`` calls of :meth:`step` make, in the same order."""
        if self._turb:
            self._rng.standard_normal(out=out)

    def reset(self) -> None:
        """Back to the start: turbulence drawn from its stationary distribution, reseeded."""
        self._rng = np.random.default_rng(np.random.SeedSequence([self.seed, 8785]))
        if self._turb:
            # stationary start: the covariance P solves P = Phi P Phi^T + Q
            phi = self._phi_t.T
            q = self._l_t.T @ self._l_t
            p = scipy.linalg.solve_discrete_lyapunov(phi, q)
            chol = np.linalg.cholesky(0.5 * (p + p.T))
            self._state[:] = self._rng.standard_normal((self.n, 5)) @ chol.T
        self.velocity[:] = 0.0

    def gusts(self, time: float) -> np.ndarray:
        """The sum of the gusts at ``time`` [s], ``(3,)`` [m/s]."""
        total = np.zeros(3)
        gusts_at(float(time), self.gust_table, total)
        return total

    def step(self, time: float) -> np.ndarray:
        """The air velocity ``(n, 3)`` [m/s] at ``time``, the turbulence advanced one step
        (:func:`mjswarm.kernels.aero.wind_step`)."""
        if self._turb:
            self._rng.standard_normal(out=self._noise)
        mean, gusts, state, phi_t, l_t, out_t = self.kernel_args()
        wind_step(
            float(time), mean, gusts, self._turb, state, self._noise, phi_t, l_t, out_t,
            self.velocity,
        )  # fmt: skip
        return self.velocity
