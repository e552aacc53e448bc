"""The quadrotor airframe: parameters, rotor allocation and body wrench.

The numbers of each airframe live in one place, its package data file in
``vehicle/airframes/`` (``quadrotor.xml``, the paper's; ``cf2.xml``; ``x2.xml``);
this module reads them back from a compiled MuJoCo model (:meth:`Airframe.from_model`) so that the
controllers never carry copied literals. A mission may also name an airframe file of
its own (``drones.airframe: FILE``): :func:`airframe_file` reads it and
:func:`check_airframe` checks it completely, once, when the mission is loaded.
Everything below the loader is pure NumPy and batched over drones.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from mjswarm.errors import ConfigError, SceneError
from mjswarm.registry import Registry

#: The airframe MJCF shipped inside the package (package data, found wherever it is installed).
AIRFRAME_XML = Path(str(resources.files("mjswarm.vehicle") / "airframes" / "quadrotor.xml"))

#: Airframes a mission's ``drones.airframe`` can name: name -> path of its MJCF file (a
#: ``body`` named ``body`` with the rotor sites and the ``airframe/...`` numerics).
AIRFRAMES: Registry[Path] = Registry("airframe")
AIRFRAMES.register("paper", AIRFRAME_XML)
_AIRFRAME_DIR = Path(str(resources.files("mjswarm.vehicle") / "airframes"))
#: Bitcraze Crazyflie 2.x (Menagerie's mass and inertia, Foerster 2015's coefficients).
AIRFRAMES.register("cf2", _AIRFRAME_DIR / "cf2.xml")
#: Skydio X2 (Menagerie's ``skydio_x2``); each file's header gives its sources.
AIRFRAMES.register("x2", _AIRFRAME_DIR / "x2.xml")

#: Collision radius of the paper's airframe [m] (``quadrotor.xml``): the field's and the
#: safety filter's defaults are set for it, and scale with an airframe's radius over it.
PAPER_RADIUS = 0.35

#: ``apf`` lengths [m] that scale with the collision radius (``r / PAPER_RADIUS``).
APF_LENGTH_KEYS = ("influence", "margin", "epsilon", "c_max", "agent_influence", "min_altitude")
#: ``apf`` gains [m^3/s] that scale with the radius cubed: the repulsive velocity
#: ``k (1/s - 1/X0) / s^2`` is then the same at the same fraction of the scaled distances.
APF_GAIN_KEYS = ("k_rep", "k_agent")
#: ``safety`` margins [m] that scale with the collision radius.
SAFETY_LENGTH_KEYS = ("margin", "drone_margin")

#: ``apf`` settings an airframe file may default (custom numeric ``airframe/apf_<key>``),
#: over the scaled ones of :func:`scaled_defaults`.
APF_DEFAULT_KEYS = (*APF_LENGTH_KEYS, *APF_GAIN_KEYS, "floor_influence")


@functools.lru_cache(maxsize=32)
def _apf_defaults(path: Path) -> tuple[tuple[str, float], ...]:
    try:
        root = ElementTree.parse(path).getroot()
    except (OSError, ElementTree.ParseError) as exc:
        raise SceneError(f"{path}: cannot read airframe: {exc}") from None
    return _apf_numerics(root, str(path), SceneError)


def _apf_numerics(
    root: ElementTree.Element, where: str, error: type[Exception]
) -> tuple[tuple[str, float], ...]:
    """The ``airframe/apf_<key>`` custom numerics of an airframe's MJCF, checked."""
    out = []
    for num in root.iter("numeric"):
        name = num.get("name", "")
        key = name.removeprefix("airframe/apf_")
        if key != name and key in APF_DEFAULT_KEYS:
            try:
                value = float(num.get("data", ""))
            except ValueError:
                value = float("nan")
            if not np.isfinite(value) or value < 0:
                raise error(f"{where}: custom numeric {name!r}: expected a number >= 0")
            out.append((key, value))
    return tuple(out)


def _scaled(value: float, factor: float) -> float:
    """``value * factor`` to 6 significant digits (0.3 m at 0.07 / 0.35 is 0.06 m)."""
    return value if factor == 1.0 else float(f"{value * factor:.6g}")


def scaled_defaults(
    collision_radius: float, paper: Mapping[str, float], keys: tuple[tuple[str, ...], ...]
) -> dict[str, float]:
    """The paper airframe's defaults ``paper`` scaled to an airframe of ``collision_radius``.

    With ``s = collision_radius / PAPER_RADIUS``: the keys of ``keys[0]`` (lengths) times
    ``s``, those of ``keys[1]`` (gains, if given) times ``s^3``, each to 6 significant
    digits; for the paper's radius, exactly ``paper``.
    """
    factor = float(collision_radius) / PAPER_RADIUS
    out = {k: _scaled(paper[k], factor) for k in keys[0]}
    for k in keys[1] if len(keys) > 1 else ():
        out[k] = _scaled(paper[k], factor**3)
    return out


def airframe_radius(source: AirframeSource) -> float:
    """The collision radius [m] of any airframe (registered, a file or embedded MJCF)."""
    return check_airframe(source.text, source.where).collision_radius


def apf_defaults(name: str) -> dict[str, float]:
    """The ``apf`` settings the registered airframe ``name`` gives when a mission gives none.

    Read from the airframe file's custom numerics ``airframe/apf_margin`` and
    ``airframe/apf_agent_influence`` (none in the paper's: its defaults are the paper's).
    """
    return dict(_apf_defaults(AIRFRAMES.get(name)))


def apf_defaults_of(source: AirframeSource) -> dict[str, float]:
    """:func:`apf_defaults` of any airframe (registered, a file or embedded MJCF)."""
    if source.registered:
        return apf_defaults(source.label)
    return dict(_apf_defaults_text(source.text, source.where))


@functools.lru_cache(maxsize=32)
def _apf_defaults_text(text: str, where: str) -> tuple[tuple[str, float], ...]:
    return _apf_numerics(_parse_xml(text, where), where, ConfigError)


# ------------------------------------------------------------ airframe files
@dataclass(frozen=True)
class AirframeSource:
    """One airframe's MJCF: a registered name's file, a mission's file, or embedded text.

    Attributes:
        label: the registered name, or the file as the mission names it.
        text: the MJCF text (for a file: as read when the mission was loaded).
        where: where it was read, for messages (the file's path).
        registered: whether ``label`` is a name of :data:`AIRFRAMES`.
    """

    label: str
    text: str
    where: str
    registered: bool = False

    @property
    def path(self) -> Path:
        """The file's path (for a registered name, its package file)."""
        return Path(self.where)


@functools.lru_cache(maxsize=16)
def registered_airframe(name: str) -> AirframeSource:
    """The :class:`AirframeSource` of the registered airframe ``name``."""
    path = AIRFRAMES.get(name)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: cannot read airframe: {exc}") from None
    return AirframeSource(label=name, text=text, where=str(path), registered=True)


def airframe_file(path: str | Path, *, label: str | None = None) -> AirframeSource:
    """An airframe MJCF file, read and checked (:func:`check_airframe`).

    Args:
        path: the file (``.xml``), in the format of ``vehicle/airframes/*.xml``.
        label: how the mission names it (default: the path).

    Raises:
        ConfigError: one line naming the file and what is wrong with it.
    """
    p = Path(path)
    if not p.exists():
        raise ConfigError(f"{p}: no such airframe file")
    if p.is_dir():
        raise ConfigError(f"{p}: is a folder, not an airframe file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read airframe file ({exc})") from None
    source = AirframeSource(label=str(path) if label is None else label, text=text, where=str(p))
    check_airframe(text, str(p))
    return source


def embedded_airframe(text: str, *, label: str) -> AirframeSource:
    """Airframe MJCF text as a scene embeds it (checked like a file)."""
    where = f"airframe {label!r} (embedded)"
    check_airframe(text, where)
    return AirframeSource(label=label, text=text, where=where)


def _parse_xml(text: str, where: str) -> ElementTree.Element:
    try:
        return ElementTree.fromstring(text)
    except ElementTree.ParseError as exc:
        raise ConfigError(f"{where}: not valid XML: {exc}") from None


#: elements of an airframe file that would read other files (a scene carries none)
_FILE_ATTRIBUTES = ("file", "meshdir", "texturedir", "assetdir")


def _positive(value: float, what: str, where: str, *, zero: bool = False) -> None:
    if not np.isfinite(value) or value < 0 or (value == 0 and not zero):
        bound = ">= 0" if zero else "> 0"
        raise ConfigError(f"{where}: {what} must be {bound}, got {value:g}")


@functools.lru_cache(maxsize=32)
def check_airframe(text: str, where: str) -> Airframe:
    """Check that MJCF ``text`` is a complete mjswarm airframe; its :class:`Airframe`.

    An airframe is the format of ``vehicle/airframes/*.xml``: one body named ``body``
    (the only body) with one free joint, a colliding geom named ``collision``, the rotor
    sites ``rotor1`` .. ``rotor4``, the custom numerics ``airframe/c_T``, ``c_d``,
    ``J_tp``, ``arm_length``, ``w_max``, ``rotor_spin`` and ``collision_radius`` (and
    the optional ones :meth:`Airframe.from_model` reads). Checked: a positive mass and
    principal inertia, ``c_T``, ``c_d``, ``arm_length``, ``w_max`` and ``collision_radius``
    > 0, ``J_tp`` >= 0, rotor spins of +-1 (two of each), a full-rank rotor allocation the
    mixer can invert, enough thrust to hover (``4 c_T w_max^2 > m g``), and no reference to
    another file (a scene embeds the airframe's text, so everything must be in it).

    Raises:
        ConfigError: one line, ``where`` first, naming the problem.
    """
    import mujoco

    root = _parse_xml(text, where)
    if root.tag != "mujoco":
        raise ConfigError(f"{where}: not MJCF: the root element is <{root.tag}>, not <mujoco>")
    for elem in root.iter():
        if elem.tag == "include":
            raise ConfigError(
                f"{where}: <include> reads another file; an airframe file must hold "
                "everything itself (a scene embeds its text)"
            )
        for key in _FILE_ATTRIBUTES:
            if key in elem.attrib:
                raise ConfigError(
                    f"{where}: <{elem.tag} {key}={elem.get(key)!r}> reads another file; an "
                    "airframe file must hold everything itself (mesh vertices inline), since a "
                    "scene embeds its text"
                )
    for inertial in root.iter("inertial"):
        for key in ("mass", "diaginertia"):
            for token in inertial.get(key, "1").split():
                try:
                    value = float(token)
                except ValueError:
                    continue  # MuJoCo names the bad number below
                if not np.isfinite(value) or value <= 0:
                    raise ConfigError(
                        f"{where}: <inertial {key}={inertial.get(key)!r}>: the "
                        f"{'mass' if key == 'mass' else 'principal inertia'} must be > 0"
                    )
    try:
        model = mujoco.MjModel.from_xml_string(text)
    except ValueError as exc:
        raise ConfigError(
            f"{where}: MuJoCo cannot compile it: {' '.join(str(exc).split())}"
        ) from None
    if model.nbody != 2 or mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, 1) != "body":
        raise ConfigError(
            f"{where}: an airframe is one body named 'body' (a child of the worldbody), "
            f"found {model.nbody - 1} bodies"
        )
    if model.njnt != 1 or model.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE:
        raise ConfigError(f"{where}: body 'body' needs exactly one joint, a free joint")
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "collision")
    if gid < 0 or not (model.geom_contype[gid] or model.geom_conaffinity[gid]):
        raise ConfigError(
            f"{where}: needs a geom named 'collision' that collides (contype or "
            "conaffinity not 0): the drone's collision shape"
        )
    try:
        af = Airframe.from_model(model, prefix="")
    except SceneError as exc:
        raise ConfigError(f"{where}: {str(exc).removeprefix('model has ')}") from None
    _positive(af.mass, "the mass [kg]", where)
    for k, value in enumerate(af.inertia):
        _positive(float(value), f"principal inertia {'xyz'[k]} [kg m^2]", where)
    _positive(af.thrust_coeff, "airframe/c_T [N s^2]", where)
    _positive(af.drag_coeff, "airframe/c_d [N m s^2]", where)
    _positive(af.rotor_inertia, "airframe/J_tp [kg m^2]", where, zero=True)
    _positive(af.arm_length, "airframe/arm_length [m]", where)
    _positive(af.max_rotor_speed, "airframe/w_max [rad/s]", where)
    _positive(af.collision_radius, "airframe/collision_radius [m]", where)
    spin = af.rotor_spin
    if spin.shape != (4,) or not np.all(np.abs(spin) == 1.0) or spin.sum() != 0:
        raise ConfigError(
            f"{where}: airframe/rotor_spin must be four numbers +1 or -1, two of each, got "
            f"{np.asarray(spin).tolist()}"
        )
    if not np.all(np.isfinite(af.rotor_pos)):
        raise ConfigError(f"{where}: the rotor sites' positions must be finite")
    scaled = af.allocation / np.abs(af.allocation).max(axis=1, keepdims=True).clip(1e-300)
    if np.linalg.matrix_rank(scaled) < 4:
        raise ConfigError(
            f"{where}: the rotor sites give no independent roll, pitch and yaw (the rotor "
            "allocation is singular): place rotor1..rotor4 around the centre of mass"
        )
    if af.max_thrust <= af.weight:
        raise ConfigError(
            f"{where}: cannot hover: 4 c_T w_max^2 = {af.max_thrust:.4g} N of thrust is not "
            f"more than its weight m g = {af.weight:.4g} N (raise airframe/w_max)"
        )
    from mjswarm.vehicle.mixer import Mixer  # local: the mixer imports this module

    try:
        Mixer(af)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    _apf_defaults_text(text, where)
    return af


#: Rotor site names inside one drone, in rotor order.
ROTOR_SITES = ("rotor1", "rotor2", "rotor3", "rotor4")

GRAVITY = 9.81

#: Principal inertia of the paper's airframe [kg m^2] (``quadrotor.xml``): the controllers'
#: default gains were tuned for it, and scale with an airframe's inertia relative to it.
PAPER_INERTIA = np.array([0.11, 0.19, 0.30])

# Aerodynamic coefficients of the paper's airframe (docs/physics.md derives them).
#: Parasitic drag ``0.5 rho C_D A`` along body x, y, z [N/(m/s)^2]: C_D = 1.0 (bluff
#: cylinders in cross-flow, Hoerner, *Fluid-Dynamic Drag*, 1965, ch. 3) times the areas
#: the airframe's visual geoms project (side 0.022 m^2, top 0.037 m^2), rho = 1.225.
PAPER_BODY_DRAG = np.array([0.0135, 0.0135, 0.0227])
#: ``[k_d, k_z]`` [N/((rad/s)(m/s))]: RotorPy's AscTec Hummingbird values (k_d 1.19e-4,
#: k_z 2.32e-4 at c_T 5.57e-6, R 0.10 m) carried over at equal dimensionless ratios
#: ``k R / c_T`` (2.14 and 4.17) to c_T 3.13e-5, R 0.12 m.
PAPER_ROTOR_DRAG = np.array([5.57e-4, 1.087e-3])
#: k_h [N/(m/s)^2]: RotorPy's Hummingbird k_h 3.39e-3 at equal ``k_h R^2 / c_T`` (6.09).
PAPER_TRANSLATIONAL_LIFT = 0.01323


@dataclass(frozen=True)
class Airframe:
    """Physical parameters of one (every) quadrotor of a scene.

    Attributes:
        mass: total mass [kg].
        inertia: ``(3,)`` principal moments ``[Ixx, Iyy, Izz]`` [kg m^2].
        arm_length: hub-to-rotor distance [m].
        thrust_coeff: c_T, thrust = c_T w^2 [N s^2].
        drag_coeff: c_d, yaw reaction torque = c_d w^2 [N m s^2].
        rotor_inertia: J_tp, rotor + propeller inertia about its axis [kg m^2].
        max_rotor_speed: w_max [rad/s]; rotor speeds are limited to [0, w_max].
        rotor_pos: ``(4, 3)`` rotor positions in the body frame [m].
        rotor_spin: ``(4,)`` sign (+1/-1) of each rotor's yaw reaction on the body.
        collision_radius: radius of the collision cylinder, rotors included [m].
        gravity: magnitude of gravity [m/s^2].
        prop_radius: propeller radius R [m] (``airframe/prop_radius``).
        motor_tau_up: first-order time constant of a rotor speeding up [s]
            (``airframe/motor_tau``, first entry). Default 0.0125 s, with
            ``motor_tau_down`` 0.025 s: the motor model of the PX4 SITL Gazebo
            ``iris`` (10-inch propellers, ``timeConstantUp``/``timeConstantDown``
            of its ``gazebo_motor_model``), the nearest published propulsion
            of the paper's 9.4-inch-propeller airframe, for which the paper gives none.
        motor_tau_down: time constant of a rotor slowing down [s] (second entry).
        body_drag: ``(3,)`` parasitic drag coefficients along body x, y, z,
            ``F = -c |v| v`` [N/(m/s)^2] (``airframe/body_drag``); see docs/physics.md.
        rotor_drag: ``(2,)`` ``[k_d, k_z]`` [N/((rad/s)(m/s))] (``airframe/rotor_drag``):
            the rotor drag (H-force) ``F = -w_i k_d v_i,xy`` per rotor and the
            blade-element slope of thrust against axial inflow; see docs/physics.md.
        translational_lift: k_h, extra thrust ``k_h |v_xy|^2`` per rotor
            [N/(m/s)^2] (``airframe/translational_lift``); see docs/physics.md.
    """

    mass: float
    inertia: np.ndarray
    arm_length: float
    thrust_coeff: float
    drag_coeff: float
    rotor_inertia: float
    max_rotor_speed: float
    rotor_pos: np.ndarray
    rotor_spin: np.ndarray
    collision_radius: float
    gravity: float = GRAVITY
    prop_radius: float = 0.12
    motor_tau_up: float = 0.0125
    motor_tau_down: float = 0.025
    body_drag: np.ndarray = field(default_factory=lambda: PAPER_BODY_DRAG.copy())
    rotor_drag: np.ndarray = field(default_factory=lambda: PAPER_ROTOR_DRAG.copy())
    translational_lift: float = PAPER_TRANSLATIONAL_LIFT

    # ------------------------------------------------------------------ loading
    @classmethod
    def from_model(cls, model: object, prefix: str = "drone0/") -> Airframe:
        """Read the airframe of the drone whose MJCF names start with ``prefix``.

        Args:
            model: a compiled ``mujoco.MjModel``.
            prefix: the drone's name prefix, e.g. ``"drone0/"`` ("" for the bare airframe).
        """
        import mujoco  # local: this module is otherwise MuJoCo-free

        m = model
        assert isinstance(m, mujoco.MjModel)

        def numeric(name: str) -> np.ndarray:
            full = f"{prefix}airframe/{name}"
            nid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, full)
            if nid < 0:
                raise SceneError(f"model has no custom numeric {full!r}: not an mjswarm airframe")
            adr, size = m.numeric_adr[nid], m.numeric_size[nid]
            return np.array(m.numeric_data[adr : adr + size], dtype=np.float64)

        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{prefix}body")
        if bid < 0:
            raise SceneError(f"model has no body {prefix + 'body'!r}")
        rotor_pos = []
        for site in ROTOR_SITES:
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{prefix}{site}")
            if sid < 0:
                raise SceneError(f"model has no rotor site {prefix + site!r}")
            rotor_pos.append(np.array(m.site_pos[sid]))

        def optional(name: str, default: np.ndarray) -> np.ndarray:
            full = f"{prefix}airframe/{name}"
            if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, full) < 0:
                return np.array(default, dtype=np.float64)
            value = numeric(name)
            if (
                value.shape != np.shape(default)
                or not np.all(np.isfinite(value))
                or (value < 0).any()
            ):
                raise SceneError(
                    f"custom numeric {full!r}: expected {np.size(default)} finite numbers >= 0"
                )
            return value

        tau = optional("motor_tau", np.array([cls.motor_tau_up, cls.motor_tau_down]))
        return cls(
            prop_radius=float(optional("prop_radius", np.array([cls.prop_radius]))[0]),
            motor_tau_up=float(tau[0]),
            motor_tau_down=float(tau[1]),
            body_drag=optional("body_drag", PAPER_BODY_DRAG),
            rotor_drag=optional("rotor_drag", PAPER_ROTOR_DRAG),
            translational_lift=float(
                optional("translational_lift", np.array([PAPER_TRANSLATIONAL_LIFT]))[0]
            ),
            mass=float(m.body_mass[bid]),
            inertia=np.array(m.body_inertia[bid], dtype=np.float64),
            arm_length=float(numeric("arm_length")[0]),
            thrust_coeff=float(numeric("c_T")[0]),
            drag_coeff=float(numeric("c_d")[0]),
            rotor_inertia=float(numeric("J_tp")[0]),
            max_rotor_speed=float(numeric("w_max")[0]),
            rotor_pos=np.array(rotor_pos),
            rotor_spin=numeric("rotor_spin"),
            collision_radius=float(numeric("collision_radius")[0]),
            gravity=float(-m.opt.gravity[2]) if m.opt.gravity[2] < 0 else GRAVITY,
        )

    @classmethod
    def default(cls) -> Airframe:
        """The shipped airframe, compiled alone from :data:`AIRFRAME_XML`."""
        import mujoco

        return cls.from_model(mujoco.MjModel.from_xml_path(str(AIRFRAME_XML)), prefix="")

    # ------------------------------------------------------------ derived values
    @property
    def weight(self) -> float:
        """m g [N]."""
        return self.mass * self.gravity

    @property
    def hover_rotor_speed(self) -> float:
        """w_h = sqrt(m g / (4 c_T)) [rad/s]."""
        return float(np.sqrt(self.weight / (4.0 * self.thrust_coeff)))

    @property
    def max_thrust(self) -> float:
        """Collective thrust with every rotor at w_max [N]."""
        return 4.0 * self.thrust_coeff * self.max_rotor_speed**2

    @property
    def allocation(self) -> np.ndarray:
        """``(4, 4)`` map from squared rotor speeds to ``[U1, U2, U3, U4]``.

        U1 collective thrust [N]; U2, U3, U4 body torques about x (roll),
        y (pitch), z (yaw) [N m]. Derived from the rotor positions (thrust
        along body +z), so for the "+" layout it is the paper's eq. 5.
        """
        ct, cd = self.thrust_coeff, self.drag_coeff
        x, y = self.rotor_pos[:, 0], self.rotor_pos[:, 1]
        return np.stack([ct * np.ones(4), ct * y, -ct * x, cd * self.rotor_spin])

    def body_wrench(self, rotor_speed: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Body-frame force and torque produced by the rotors.

        Thrust c_T w^2 along body +z at each rotor, yaw reaction c_d w^2 and the
        rotors' gyroscopic torque ``-omega x h`` with the rotors' angular
        momentum ``h = -J_tp (sum_i spin_i w_i) e_z`` (a rotor whose reaction
        on the body is +z spins clockwise seen from above).

        Args:
            rotor_speed: ``(N, 4)`` rotor speeds [rad/s].
            omega: ``(N, 3)`` body angular velocity [rad/s], body frame.

        Returns:
            ``(N, 6)``: ``[fx, fy, fz, tx, ty, tz]`` in the body frame [N, N m].
        """
        w2 = rotor_speed * rotor_speed
        u = w2 @ self.allocation.T
        big_omega = rotor_speed @ self.rotor_spin
        out = np.zeros((rotor_speed.shape[0], 6))
        out[:, 2] = u[:, 0]
        out[:, 3] = u[:, 1] + self.rotor_inertia * big_omega * omega[:, 1]
        out[:, 4] = u[:, 2] - self.rotor_inertia * big_omega * omega[:, 0]
        out[:, 5] = u[:, 3]
        return out
