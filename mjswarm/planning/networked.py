"""The paper's consensus laws (eqs. 22-23) run by each follower from what it received.

:class:`~mjswarm.planning.consensus.ConsensusPlanner` computes every follower's reference
centrally, from the exact state of all of them.  :class:`NetworkedConsensus` runs one copy of
the same law per follower, fed only by the messages that follower holds
(:class:`~mjswarm.network.Network`):

- the leader broadcasts its reference state (position, velocity, acceleration, jerk, yaw,
  yaw rate, yaw acceleration) at the new time;
- each follower broadcasts its slot error xi = reference - slot and its first four
  derivatives, as of its last step;
- a follower predicts the leader's last message to now by its age (a Taylor polynomial
  of the derivatives it carries, up to :data:`LEADER_HORIZON`, at constant velocity
  beyond), and each neighbour's error by its age but at most one control period ahead (a
  longer extrapolation of stale errors destabilises the loop); it steps its own error over
  ``dt`` by its own law, the neighbours' part held at its mid-step value (exact in the
  follower's own dynamics), and adds its slot computed from the leader's predicted state.

The weights are the network's graph in force (the drones in the swarm); a follower holds,
before its first message of a drone, the state that drone had at
:meth:`NetworkedConsensus.reset` (the mission's start, known to all), and keeps the
leader's last message when the leader is gone; what the followers then do is
:class:`LeaderLoss`'s (hold, land, elect a new leader: :meth:`NetworkedConsensus.elect`).
Cost: the step is compiled (:mod:`mjswarm.kernels.networked`): three calls beside the
exchange whatever the number of drones; the neighbours' part runs over the graph's links
only (a few per follower on the chain), O(links) per step; the pairs, weights and
transitions are computed again only where the graph in force changed.

With the ideal network every message is of the same tick and 0 s old: the slots are the
central ones bit for bit, so followers that start on their slots (every mission whose
offsets are its starts, the paper's four) fly the central references exactly; followers
that start off their slots follow the central law to O(dt^2) (the neighbours' part held
at its mid-step value over each tick).  No MuJoCo import here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.network import Membership, Network
from mjswarm.network.settings import LeaderLossSettings
from mjswarm.planning.consensus import (
    ConsensusGains,
    _expm_batch,
    _vec3,
    check_gains,
    scalar_loops,
)
from mjswarm.planning.formation import Formation, _rotating_offset

__all__ = ["LEADER_HORIZON", "MESSAGE_DIM", "LeaderLoss", "NetworkedConsensus"]

#: Numbers in one message: [content time, 3 x 5 position, velocity, acceleration, jerk,
#: snap (the leader's state or a follower's slot error), yaw, yaw rate, yaw acceleration].
MESSAGE_DIM = 19

#: [s] how far ahead a follower extrapolates the leader's last message by its derivatives;
#: beyond, at the velocity and yaw rate it predicted then (a long silence, a failed leader).
LEADER_HORIZON = 0.5


def _kernel() -> Any:
    """:mod:`mjswarm.kernels.networked` (imported now if not yet)."""
    global _kern
    from mjswarm.kernels import networked

    _kern = networked
    return networked


_kern: Any = None


class NetworkedConsensus:
    """Every follower's reference from its own copy of eqs. 22-23 and its inbox.

    Same calls as :class:`~mjswarm.planning.consensus.ConsensusPlanner`, with the time and
    the drones' positions added to :meth:`step` (the network's clock and its range).

    Args:
        formation: the slots.
        gains: the gains; default :class:`ConsensusGains` ().
        network: the network, ``dim`` = :data:`MESSAGE_DIM`, one world; its graph gives the
            weights (its graph at time 0 is checked by
            :func:`~mjswarm.planning.consensus.check_gains` unless ``check`` is False).
        check: check the gains on the network's first graph (a range graph is not checked).
    """

    def __init__(
        self,
        formation: Formation,
        gains: ConsensusGains | None = None,
        *,
        network: Network,
        check: bool = True,
    ) -> None:
        n = formation.n
        if network.n != n or network.dim != MESSAGE_DIM or network.worlds is not None:
            raise ConfigError(
                f"the networked consensus needs a one-world network of {n} drones and "
                f"{MESSAGE_DIM}-number messages; got {network.n} drones, dim {network.dim}"
            )
        self.formation = formation
        self.gains = ConsensusGains() if gains is None else gains
        self.network = network
        graphs = network.settings.switching.graphs or (network.settings.graph,)
        if check:
            for g in graphs:
                if g.type != "range":
                    check_gains(self.gains, g.build(n, leader=formation.leader),
                                leader=formation.leader)  # fmt: skip
        self._fol = formation.followers
        f = self._fol.size
        #: each follower's [xi, xi', xi'', xi''', xi''''] (of its last step), (F, 5, 3)
        self._err = np.zeros((f, 5, 3))
        self._start = np.zeros((n, MESSAGE_DIM))  # every drone's message at the reset
        self._lead = np.zeros((f, MESSAGE_DIM))  # the leader's newest message each holds
        self._phi: dict[tuple[float, bytes], tuple[np.ndarray, ...]] = {}
        self._jerk = np.zeros((n, 3))
        self._time = 0.0
        self._epoch = -math.inf  # messages stamped at or before it are of an older formation
        self._sent = np.zeros((n, MESSAGE_DIM))  # every drone's message of the last step
        self._lm = np.zeros((f, MESSAGE_DIM))  # the leader's state each predicts now
        self._leader_state = np.zeros((4, 3))
        # the pairs, weights and transitions of the graph in force (:meth:`_pairs`), and
        # the slots' offsets of the last common heading (:meth:`_offsets`)
        self._graph: tuple[tuple[int, float], Any] | None = None
        self._heading: tuple[tuple[float, float, float], np.ndarray] | None = None

    @property
    def leader(self) -> int:
        """The leader's index (another after :meth:`elect`)."""
        return self.formation.leader

    def leader_age(self, time: float) -> np.ndarray:
        """(F,) [s] per follower, how old at ``time`` the newest message of the leader it
        holds is (from the reset's state before its first)."""
        return float(time) - self._lead[:, 0]

    def held_slots(self) -> np.ndarray:
        """(N, 3) [m] each follower's reference as of the leader's newest message it holds,
        not carried forward: its slot from that message's position and yaw, plus its own
        error (the leader's row NaN)."""
        fol = self._fol
        lm = self._lead
        every = _rotating_offset(self.formation, lm[:, 16], lm[:, 17], lm[:, 18])[0]
        out = np.full((self.formation.n, 3), np.nan)
        out[fol] = lm[:, 1:4] + every[np.arange(fol.size), fol] + self._err[:, 0]
        return out

    def elect(
        self,
        leader: int,
        *,
        time: float,
        positions: np.ndarray,
        velocities: np.ndarray,
        yaw: float,
        dt: float,
    ) -> None:
        """Make follower ``leader`` the leader: the slots become the formation's offsets
        relative to its own, the network's chain is rebuilt around it (from the next
        exchange on), and every follower's error restarts from ``positions`` and
        ``velocities`` (N, 3) [m, m/s] (the references of now, so that no reference
        jumps), the new leader's rows its own.  Messages of before are ignored."""
        form = self.formation
        self.formation = Formation.from_offsets(
            form.offsets - form.offsets[leader], leader=leader, drone_radius=form.drone_radius
        )
        self._fol = self.formation.followers
        self.network.set_leader(leader)
        p, v = np.asarray(positions, dtype=np.float64), np.asarray(velocities, dtype=np.float64)
        self.reset(p, v, leader_pos=p[leader], leader_vel=v[leader], leader_yaw=yaw,
                   time=time, dt=dt)  # fmt: skip
        self._epoch = float(time)

    @property
    def errors(self) -> np.ndarray:
        """Each follower's reference minus its slot (as it computes the slot), (N, 3) [m]."""
        out = np.zeros((self.formation.n, 3))
        out[self._fol] = self._err[:, 0]
        return out

    @property
    def jerk(self) -> np.ndarray:
        """Reference jerk of the last :meth:`step`, shape (N, 3) [m/s^3]."""
        return self._jerk.copy()

    def reset(
        self,
        positions: np.ndarray,
        velocities: np.ndarray | None = None,
        *,
        leader_pos: np.ndarray,
        leader_vel: np.ndarray,
        leader_yaw: float,
        time: float = 0.0,
        dt: float,
    ) -> None:
        """Start every follower's error at its drone's state (as the central reset does).

        Args:
            positions: (N, 3) [m]; velocities: (N, 3) [m/s] or None (at rest).
            leader_pos, leader_vel: (3,) the leader's state [m, m/s]; leader_yaw [rad].
            time: [s] the time of the reset; dt: [s] the control period (the followers'
                first messages are of ``time - dt``, the state their first step starts from).
        """
        n = self.formation.n
        pos = np.asarray(positions, dtype=np.float64)
        vel = np.zeros((n, 3)) if velocities is None else np.asarray(velocities, float)
        for name, arr in (("positions", pos), ("velocities", vel)):
            if arr.shape != (n, 3) or not np.isfinite(arr).all():
                raise ConfigError(f"{name} must be finite, shape ({n}, 3); got {arr.shape}")
        lead = self.formation.leader
        lp, lv = _vec3("leader_pos", leader_pos), _vec3("leader_vel", leader_vel)
        yaw = float(leader_yaw)
        r, dr, ddr, dddr = _rotating_offset(self.formation, np.asarray(yaw), 0.0, 0.0)
        fol = self._fol
        self._err[:] = 0.0
        self._err[:, 0] = (pos - (lp + r))[fol]
        self._err[:, 1] = (vel - (lv + dr))[fol]
        self._err[:, 2] = -ddr[fol]
        self._err[:, 3] = -dddr[fol]
        self._time = float(time)
        held = np.zeros((n, MESSAGE_DIM))
        held[:, 0] = self._time - dt
        held[fol, 1:16] = self._err.reshape(-1, 15)
        held[lead, 0] = self._time
        held[lead, 1:4], held[lead, 4:7], held[lead, 16] = lp, lv, yaw
        self._start = held
        self._lead = np.tile(held[lead], (fol.size, 1))
        self._lm = np.zeros((fol.size, MESSAGE_DIM))
        self._jerk = np.zeros((n, 3))
        self._epoch = -math.inf
        self._graph = self._heading = None  # the slots (after an election) or the graph anew

    def _transition(self, d: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
        """Per follower, the exact step of its own law over ``dt`` with a held input.

        Horizontally [xi, xi', xi'', xi''']' = A(d) x + e_4 w, xi'''' = -d sum_k beta_k
        xi^(k) + w; vertically [z, z']' with z'' = -d (gamma0 z + gamma1 z') + u; ``d`` (F,)
        the follower's total weight.  Returns (Phi_h (F, 4, 4), Gamma_h (F, 4), Phi_v
        (F, 2, 2), Gamma_v (F, 2)).
        """
        key = (dt, d.tobytes())
        cached = self._phi.get(key)
        if cached is not None:
            return cached
        if len(self._phi) >= 64:
            self._phi.pop(next(iter(self._phi)))
        own_h, own_v = scalar_loops(d, self.gains)
        a_h = np.zeros((d.size, 5, 5))  # the state and the held input
        a_h[:, :4, :4] = own_h
        a_h[:, 3, 4] = 1.0
        a_v = np.zeros((d.size, 3, 3))
        a_v[:, :2, :2] = own_v
        a_v[:, 1, 2] = 1.0
        e_h, e_v = _expm_batch(a_h * dt), _expm_batch(a_v * dt)
        cached = (e_h[:, :4, :4], e_h[:, :4, 4], e_v[:, :2, :2], e_v[:, :2, 2])
        self._phi[key] = cached
        return cached

    def step(
        self,
        leader_pos: np.ndarray,
        leader_vel: np.ndarray,
        *,
        leader_acc: np.ndarray,
        leader_jerk: np.ndarray,
        leader_yaw: float,
        leader_yaw_rate: float,
        leader_yaw_acc: float = 0.0,
        dt: float,
        time: float,
        positions: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One exchange on the network, then every follower's step; references at ``time``.

        Args:
            leader_pos, leader_vel, leader_acc, leader_jerk: (3,) the leader's reference state
                at the new time [m, m/s, m/s^2, m/s^3] (what the leader broadcasts).
            leader_yaw, leader_yaw_rate, leader_yaw_acc: [rad, rad/s, rad/s^2].
            dt: [s] time since the previous step (> 0).
            time: [s] the network's clock now.
            positions: (N, 3) [m] the drones' positions (range and range graph).

        Returns:
            (pos, vel, acc), each (N, 3): the leader's row its own state, each follower's
            row its reference from its own law.
        """
        if not (np.isfinite(dt) and dt > 0.0):
            raise ConfigError(f"planner time step dt must be a finite value > 0 s; got {dt}")
        kern = _kern or _kernel()
        n, lead, fol = self.formation.n, self.formation.leader, self._fol
        time, dt = float(time), float(dt)
        leader_state = self._leader_state
        leader_state[0] = _vec3("leader_pos", leader_pos)
        leader_state[1] = _vec3("leader_vel", leader_vel)
        leader_state[2] = _vec3("leader_acc", leader_acc)
        leader_state[3] = _vec3("leader_jerk", leader_jerk)
        sent = self._sent
        kern.outbox(sent, self._err, fol, lead, time, dt, leader_state, float(leader_yaw),
                    float(leader_yaw_rate), float(leader_yaw_acc))  # fmt: skip
        inbox = self.network.exchange(time, sent, positions)
        pf, pj, pw, d, (phi_h, gam_h, phi_v, gam_v) = self._pairs(dt)
        lm = self._lm
        one = kern.follower_step(
            self._err, self._lead, lm, self._start, inbox.stamp, inbox.state, fol, lead,
            self._epoch, pf, pj, pw, d, self.gains.beta, self.gains.gamma, phi_h, gam_h,
            phi_v, gam_v, time, dt, LEADER_HORIZON,
        )  # fmt: skip
        out = np.empty((4, n, 3))
        kern.references(out, lm, self._offsets(lm, one), self._err, fol, lead, sent)
        self._jerk = out[3]
        self._time = time
        return out[0], out[1], out[2]

    def _pairs(
        self, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
        """The graph in force as the followers' laws weigh it: the (follower row,
        neighbour, weight) pairs (P,) each, the leader and self left out, row-major; each
        follower's total weight (F,) (the leader's included) and its transition over
        ``dt``.  Computed again only where the network's graph or ``dt`` changed."""
        key = (self.network.graph_version, dt)
        if self._graph is not None and self._graph[0] == key:
            return self._graph[1]
        fol, lead = self._fol, self.formation.leader
        adj = self.network.adjacency[fol]  # (F, N), a fresh array
        adj[np.arange(fol.size), fol] = 0.0
        d = adj.sum(axis=1)
        # the leader's error is zero by definition: it enters through the total weight alone
        adj[:, lead] = 0.0
        fi, j = np.nonzero(adj)
        value = (fi.astype(np.int64), j.astype(np.int64), adj[fi, j], d, self._transition(d, dt))
        self._graph = (key, value)
        return value

    def _offsets(self, lm: np.ndarray, one: bool) -> np.ndarray:
        """(4, F, 3) each follower's slot offset and its first three derivatives, from the
        heading in the leader's state as it predicts it, ``lm`` (F, 19) (``one``: the same
        for all, the central slots' own call, kept while the heading holds)."""
        fol = self._fol
        if one:
            y = (float(lm[0, 16]), float(lm[0, 17]), float(lm[0, 18]))
            if self._heading is not None and self._heading[0] == y:
                return self._heading[1]
            every = _rotating_offset(self.formation, *(np.asarray(v) for v in y))
            offs = np.stack([o[fol] for o in every])
            self._heading = (y, offs)
            return offs
        every = _rotating_offset(self.formation, lm[:, 16], lm[:, 17], lm[:, 18])
        rows = np.arange(fol.size)
        return np.stack([o[rows, fol] for o in every])


class LeaderLoss:
    """What a drone that fails does, and what the followers do when the leader is lost.

    A drone fails at its ``fail`` event (``network.events``): its radio falls silent (the
    network drops it) and it hovers at the reference it had then (its own fail-safe), or,
    where the event ``falls``, its rotors stop (:attr:`fallen`, which the simulation reads
    through the planner's ``motors_off``).  A follower takes the leader for lost when the
    newest message it holds of it is older than ``settings.timeout``; then, by
    ``settings.policy``:

    - ``dead_reckon``: it flies on, on slots dead-reckoned from that message;
    - ``hold``: it goes back to, and hovers at, its reference as of that message
      (:meth:`NetworkedConsensus.held_slots`), through the potential field;
    - ``land``: it descends from where its reference was, straight down at
      ``settings.land_speed`` to the floor (z = 0), outside the field;
    - ``elect``: when the lowest-index follower in the swarm takes the leader for lost, it
      becomes the leader (:meth:`NetworkedConsensus.elect`; the guided planner's, ORCA's
      and flocking's own, :mod:`mjswarm.planning.received`) and flies to the leader's goal
      (:attr:`elections` records it).

    The loss is noticed from the silence alone (a leader out of range, or behind a delay
    longer than the timeout, counts as lost too), and it is latched: a leader heard again
    is not followed again.

    Args:
        settings: the policy.
        membership: the network's membership (who failed, who is in the swarm).
    """

    def __init__(self, settings: LeaderLossSettings, membership: Membership) -> None:
        self.settings = settings
        self.membership = membership
        self._fails = any(e.kind == "fail" for e in membership.events)
        self.reset()

    def reset(self) -> None:
        """Nothing failed, nothing lost."""
        n = self.membership.n
        #: (N,) bool: the drones that failed
        self.failed = np.zeros(n, dtype=bool)
        #: (N,) bool: those of them that fell (rotors stopped)
        self.fallen = np.zeros(n, dtype=bool)
        #: (N,) bool: the followers that took the leader for lost
        self.lost = np.zeros(n, dtype=bool)
        #: (N,) [s] when each did (NaN: not yet)
        self.detected = np.full(n, np.nan)
        #: ``(time [s], drone)`` of each election under ``elect``, in order
        self.elections: list[tuple[float, int]] = []
        self._hover = np.zeros((n, 3))
        self._hold = np.zeros((n, 3))

    def goals(
        self,
        time: float,
        consensus: NetworkedConsensus,
        goals: np.ndarray,
        goal_vels: np.ndarray,
        ref_pos: np.ndarray,
    ) -> int | None:
        """Change ``goals`` and ``goal_vels`` (N, 3) in place for the failed drones and the
        followers that lost the leader; the drone to elect now, or None.

        Args:
            time: [s] now.
            consensus: the followers' laws (their leader's ages and slots).
            goals, goal_vels: the goals of this tick [m, m/s].
            ref_pos: (N, 3) [m] the references of the previous tick.
        """
        failed = self.failed
        if self._fails:
            failed = self.membership.failed(time)
            self.fallen = self.membership.fallen(time)
            new = failed & ~self.failed
            self._hover[new] = ref_pos[new]
            self.failed = failed
            goals[failed] = self._hover[failed]
            goal_vels[failed] = 0.0
        policy = self.settings.policy
        if policy == "dead_reckon":
            return None
        fol = consensus.formation.followers
        lost = np.zeros(self.failed.size, dtype=bool)
        lost[fol] = consensus.leader_age(time) > self.settings.timeout + 1e-9
        fresh = lost & ~failed & ~self.lost
        if fresh.any():
            self.detected[fresh] = time
            slots = consensus.held_slots() if policy == "hold" else ref_pos
            self._hold[fresh] = slots[fresh]
            self.lost |= fresh
        if policy == "hold":
            goals[self.lost] = self._hold[self.lost]
            goal_vels[self.lost] = 0.0
        elif policy == "elect":
            live = fol[self.membership.active(time)[fol]]
            if live.size and self.lost[live[0]]:
                self.lost[:] = False  # a leader again
                self.elections.append((float(time), int(live[0])))
                return int(live[0])
        return None

    def land(self, time: float, ref_pos: np.ndarray, ref_vel: np.ndarray, acc: np.ndarray) -> None:
        """With ``land``: the references (N, 3) of the followers that lost the leader, in
        place, straight down from where they were at ``settings.land_speed`` to z = 0."""
        if self.settings.policy != "land" or not self.lost.any():
            return
        down = self.lost
        speed = self.settings.land_speed
        start = self._hold[down]
        z = start[:, 2] - speed * (time - self.detected[down])
        ref_pos[down, :2] = start[:, :2]
        ref_pos[down, 2] = np.maximum(z, 0.0)
        ref_vel[down] = 0.0
        ref_vel[down, 2] = np.where(z > 0.0, -speed, 0.0)
        acc[down] = 0.0
