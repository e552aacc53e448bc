"""What each drone holds of the others' states over the network, predicted by its age.

The guided planner and the baselines (ORCA, flocking) share information over the
mission's network (:mod:`mjswarm.network`) when it is not ideal: each drone broadcasts
its state once per control tick; each receiver keeps the newest state of each sender
(:class:`~mjswarm.network.bus.Inbox`) and predicts its position to now at the velocity it
carries, for :data:`~mjswarm.planning.networked.LEADER_HORIZON` seconds of age at most
(beyond, held at that prediction). What is sensed onboard (the obstacles, and the safety
filter's drones within ``safety.sensing_range``) does not go through the network.

A drone may fail (a ``fail`` event: it falls silent and hovers at its reference, or falls),
and the followers that lose the leader (the newest state they hold of it older than
``leader_loss.timeout``) fly on (``dead_reckon``), hold (``hold``: at their slot about the
leader's newest message, not carried forward), land (``land``) or elect a new leader
(``elect``: the drone :class:`~mjswarm.planning.networked.LeaderLoss` picks leads from the
next tick on, :meth:`Received.elect`), by
:class:`~mjswarm.planning.networked.LeaderLoss` (:class:`LostLeader` gives it what they
received); joins and leaves are refused (:func:`check_planner_network`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.network import Membership, Network, NetworkSettings, Sight
from mjswarm.planning.networked import LEADER_HORIZON, LeaderLoss

__all__ = ["LostLeader", "Received", "check_planner_network", "leader_loss", "predict"]


def check_planner_network(network: NetworkSettings | None, planner: str) -> None:
    """Refuse what the ``planner`` (guided, orca, flocking) does not do over a network.

    Raises:
        ConfigError: ``events`` other than ``fail`` (joins, leaves).
    """
    if network is None:
        return
    other = sorted({e.kind for e in network.events if e.kind != "fail"})
    if other:
        raise ConfigError(
            f"network.events: the {planner} planner flies failures only, not "
            f"{' or '.join(other)} (paper and none do); remove them"
        )


def leader_loss(network: NetworkSettings, n: int) -> LeaderLoss:
    """The failures and the followers' leader-loss policy of ``network`` for ``n`` drones
    (:class:`~mjswarm.planning.networked.LeaderLoss`), for a planner that is not the
    paper's: :meth:`LostLeader.goals` gives it what the followers received."""
    return LeaderLoss(network.leader_loss, Membership(n, network.events))


@dataclass(frozen=True)
class LostLeader:
    """What :meth:`LeaderLoss.goals <mjswarm.planning.networked.LeaderLoss.goals>` asks of
    the followers, from what they received (:meth:`Received.exchange`).

    Attributes:
        followers: ``(F,)`` the followers' indices.
        age: ``(F,)`` [s] how old the newest state of the leader each holds is (0 for a
            follower that does not listen to the leader: it never loses it).
        slots: ``(N, 3)`` [m] where each follower holds under ``hold``: its slot about the
            leader's newest message it holds, not carried forward (the planner's choice).
    """

    followers: np.ndarray
    age: np.ndarray
    slots: np.ndarray

    @classmethod
    def of(cls, held: np.ndarray, age: np.ndarray, leader: int, slots: np.ndarray) -> LostLeader:
        """From :meth:`Received.exchange`'s ``held`` ``(N, N, D)`` and ``age`` ``(N, N)``."""
        n = age.shape[0]
        fol = np.flatnonzero(np.arange(n) != leader)
        heard = ~np.isnan(held[fol, leader, 0])
        return cls(fol, np.where(heard, age[fol, leader], 0.0), slots)

    @property
    def formation(self) -> LostLeader:
        """Itself (``formation.followers``, as the consensus has them)."""
        return self

    def leader_age(self, time: float) -> np.ndarray:
        """``(F,)`` [s] :attr:`age` (``time`` is the exchange's)."""
        del time
        return self.age

    def held_slots(self) -> np.ndarray:
        """``(N, 3)`` [m] :attr:`slots`."""
        return self.slots

    def goals(
        self,
        loss: LeaderLoss,
        time: float,
        goals: np.ndarray,
        goal_vels: np.ndarray,
        ref_pos: np.ndarray,
    ) -> int | None:
        """``loss``'s goals (the failed drones hovering, the followers that lost the leader
        holding), in place in ``goals`` and ``goal_vels`` ``(N, 3)`` [m, m/s];
        ``ref_pos`` ``(N, 3)`` the references of the previous tick.  Returns the drone
        ``elect`` makes the leader now, or None."""
        return loss.goals(time, self, goals, goal_vels, ref_pos)  # type: ignore[arg-type]


def predict(pos: np.ndarray, vel: np.ndarray, age: np.ndarray) -> np.ndarray:
    """``pos + vel * min(age, LEADER_HORIZON)``: ``pos``, ``vel`` ``(..., 3)`` [m, m/s],
    ``age`` ``(...)`` [s]."""
    return pos + vel * np.minimum(age, LEADER_HORIZON)[..., None]


class Received:
    """Every drone's view of the others' states, through a :class:`~mjswarm.network.Network`.

    Args:
        settings: the network.
        n: number of drones.
        dim: D, the length of a state.
        leader: the leader's index (the paper's chain).
        seed: seeds the network's draws.

    Attributes:
        network: the network (a new one at each :meth:`reset`), or None before the first.
        leader: the leader's index now (another after :meth:`elect`).
    """

    def __init__(
        self, settings: NetworkSettings, n: int, *, dim: int, leader: int, seed: int
    ) -> None:
        self.settings = settings
        self.n = n
        self.dim = dim
        self.leader = leader
        self.seed = seed
        self.network: Network | None = None
        self._initial = np.full((n, dim), np.nan)
        self._t0 = 0.0
        self._elected: tuple[float, np.ndarray] | None = None

    def elect(self, leader: int, *, time: float, state: np.ndarray) -> None:
        """``leader`` leads from ``time`` [s] on, its state then ``state`` ``(D,)`` known
        to all (as the start is): the graphs built around a leader (the paper's chain) are
        rebuilt around it from the next exchange on, and each drone that listens to it
        holds ``state`` (aged from ``time``) until it holds a message of it sent at or
        after ``time`` (one sent before is not a leader's)."""
        if self.network is None:
            raise ConfigError("Received.elect: the network starts at reset(); reset it first")
        self.leader = int(leader)
        self.network.set_leader(leader)
        self._elected = (float(time), np.array(state, dtype=np.float64))

    def reset(
        self,
        initial: np.ndarray | None,
        time: float,
        *,
        leader: int | None = None,
        sight: Sight | None = None,
    ) -> None:
        """Start the network over (the same seed, the same draws), led by ``leader``
        (default: the leader it has; the mission's again after an election).

        ``initial`` ``(N, D)``: each drone's state at the start, known to all (held
        until its first message arrives; rows of NaN: nothing known), or None.
        ``sight``: the obstacles' line of sight (the world's, ``WorldState.sight``),
        needed where the network's ``line_of_sight`` is on.
        """
        if leader is not None:
            self.leader = int(leader)
        self._elected = None
        self.network = Network(
            self.settings, self.n, dim=self.dim, leader=self.leader, seed=self.seed, sight=sight
        )
        shape = (self.n, self.dim)
        self._initial = np.full(shape, np.nan) if initial is None else np.array(initial, float)
        if self._initial.shape != shape:
            raise ConfigError(f"initial states must have shape {shape}; got {initial!r}")
        self._t0 = float(time)

    def exchange(
        self, time: float, states: np.ndarray, positions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Send every drone's ``states`` ``(N, D)`` at ``time`` [s]; what each holds.

        ``positions`` ``(N, 3)`` [m]: where the drones are (range, line of sight, the
        range graph).

        Returns:
            ``held`` ``(N, N, D)``: ``held[i, j]`` the newest state drone i holds of
            drone j (its own state on the diagonal; the initial state of j where i
            listens to j and has received nothing yet; after :meth:`elect`, the elected
            leader's state of the election where what i holds of it is older; NaN where
            i holds nothing and does not listen to j), and
            ``age`` ``(N, N)`` [s]: how old it is (0 on the diagonal; since the start
            for an initial state, since the election for the election's).
        """
        assert self.network is not None, "reset first"
        inbox = self.network.exchange(time, states, positions)
        held = inbox.state.copy()
        age = inbox.age(time)
        start = ~np.isfinite(age) & (self.network.adjacency > 0)
        held[start] = np.broadcast_to(self._initial[None], held.shape)[start]
        age = np.where(start, time - self._t0, age)
        if self._elected is not None:  # the leader's messages of before it was elected
            since, state = self._elected
            lead = self.leader
            older = (age[:, lead] > time - since + 1e-9) & ~np.isnan(held[:, lead, 0])
            held[older, lead] = state
            age[older, lead] = time - since
        diag = np.arange(self.n)
        held[diag, diag] = states
        age[diag, diag] = 0.0
        return held, age
