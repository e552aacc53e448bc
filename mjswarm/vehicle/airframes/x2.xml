<!--
  Skydio X2 quadrotor as one MuJoCo body (mission key drones.airframe: x2).

  Sources (numbers only; the geometry below is the project's own primitives):
  - MuJoCo Menagerie, skydio_x2/x2.xml. Its body has no <inertial>: MuJoCo computes
    it from the mass-carrying geoms, four rotor ellipsoids (0.13 0.13 0.01 m,
    0.25 kg each) at (-+0.14, -+0.18) m and a 0.325 kg body ellipsoid (0.16 0.04
    0.02 m). Compiling those geoms alone gives mass 1.325 kg and, about the centre of
    mass in the body axes, Ixx = 0.036652, Iyy = 0.025412, Izz = 0.060528 kg m^2 with
    one product Ixz = -0.0021 kg m^2 (its front rotors sit 0.03 m above the rear
    ones). We keep the diagonal and put all rotors in the plane of the centre of
    mass (the dropped product is 3.5 % of Izz).
  - Thrust: each Menagerie actuator is a thrust motor with ctrlrange [0, 13] N and a
    yaw gear of 0.0201 m, so c_d / c_T = 0.0201 m and the most thrust per rotor is
    13 N (thrust-to-weight 4.0). Menagerie gives forces, not rotor speeds; the rotor
    speed scale comes from a static thrust coefficient C_T = T / (rho n^2 D^4) = 0.11,
    typical of 10-inch-class propellers (UIUC Propeller Data Site; Brandt and Selig,
    AIAA 2011-1255), for the 0.26 m rotor discs: c_T = C_T rho D^4 / (4 pi^2) =
    1.5598e-5 N s^2, c_d = 0.0201 c_T = 3.1352e-7 N m s^2, w_max = sqrt(13 / c_T) =
    912.9 rad/s; hover w_h = sqrt(m g / (4 c_T)) = 456.4 rad/s. Only c_T w^2 and
    c_d w^2 reach the rigid body, so this scale matters only for the rotor-speed
    terms (rotor drag k_d w, gyroscopic J_tp w).
  - Spin: Menagerie's yaw gears give the two rotors of each side the same sign, which
    makes the yaw row of the allocation a multiple of the roll row (yaw cannot be
    commanded apart from roll); we alternate the spins around the rotor ring, as on
    a flying quadrotor, keeping the 0.0201 m ratio.
  - Motor time constants 0.0125 s up, 0.025 s down: the PX4 SITL Gazebo iris motor
    model (timeConstantUp/Down), a quadrotor of the same class (1.5 kg, 10-inch
    propellers); no identification of the X2's motors is published.
  - Rotor drag, inflow slope and translational lift: the paper airframe's dimensionless
    ratios (k_d R / c_T = 2.14, k_z R / c_T = 4.17, k_h R^2 / c_T = 6.09, docs/physics.md)
    at c_T above and R = 0.13 m. Rotor inertia J_tp = 7e-5 kg m^2: the paper's 6e-5
    scaled by R^2. Body drag 0.5 rho C_D A, C_D = 1.0, areas the visual geoms below
    project: front 0.0108, side 0.0188, top 0.031 m^2.

  Layout "x", as cf2.xml: rotor1 front-right (0.14, -0.18), rotor2 back-right
  (-0.14, -0.18), rotor3 back-left (-0.14, 0.18), rotor4 front-left (0.14, 0.18);
  arm 0.228 m.
  Collision: one flat cylinder over the rotor discs, radius arm 0.228 m + rotor disc
  0.13 m = 0.358 m, rounded up to 0.36 m.
-->
<mujoco model="x2">
  <compiler angle="radian"/>
  <custom>
    <numeric name="airframe/c_T" data="1.5598e-5"/>
    <numeric name="airframe/c_d" data="3.1352e-7"/>
    <numeric name="airframe/J_tp" data="7e-5"/>
    <numeric name="airframe/arm_length" data="0.228"/>
    <numeric name="airframe/prop_radius" data="0.13"/>
    <numeric name="airframe/w_max" data="912.9"/>
    <numeric name="airframe/rotor_spin" data="-1 1 -1 1"/>
    <numeric name="airframe/collision_radius" data="0.36"/>
    <numeric name="airframe/motor_tau" data="0.0125 0.025"/>
    <numeric name="airframe/body_drag" data="0.0066 0.0115 0.019"/>
    <numeric name="airframe/rotor_drag" data="2.568e-4 5.003e-4"/>
    <numeric name="airframe/translational_lift" data="5.621e-3"/>
  </custom>
  <default>
    <default class="quadrotor">
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom contype="1" conaffinity="3" group="3" density="0" rgba="0.3 0.6 1 0.15"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="body" childclass="quadrotor">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="1.325" diaginertia="0.036652 0.025412 0.060528"/>
      <geom name="hub" class="visual" type="box" size="0.11 0.03 0.03" rgba="0.15 0.15 0.18 1"/>
      <geom name="canopy" class="visual" type="ellipsoid" size="0.06 0.028 0.02"
            pos="0.06 0 0.035" rgba="0.85 0.35 0.1 1"/>
      <geom name="arm_x" class="visual" type="capsule" size="0.01"
            fromto="-0.14 0.18 0 0.14 -0.18 0" rgba="0.2 0.2 0.22 1"/>
      <geom name="arm_y" class="visual" type="capsule" size="0.01"
            fromto="-0.14 -0.18 0 0.14 0.18 0" rgba="0.2 0.2 0.22 1"/>
      <geom name="motor1" class="visual" type="cylinder" size="0.018 0.015"
            pos="0.14 -0.18 0.01" rgba="0.6 0.6 0.65 1"/>
      <geom name="motor2" class="visual" type="cylinder" size="0.018 0.015"
            pos="-0.14 -0.18 0.01" rgba="0.6 0.6 0.65 1"/>
      <geom name="motor3" class="visual" type="cylinder" size="0.018 0.015"
            pos="-0.14 0.18 0.01" rgba="0.6 0.6 0.65 1"/>
      <geom name="motor4" class="visual" type="cylinder" size="0.018 0.015"
            pos="0.14 0.18 0.01" rgba="0.6 0.6 0.65 1"/>
      <!-- propeller discs: the front-right rotor red so the heading reads in video -->
      <geom name="prop1" class="visual" type="cylinder" size="0.13 0.002"
            pos="0.14 -0.18 0.03" rgba="0.9 0.2 0.2 0.45"/>
      <geom name="prop2" class="visual" type="cylinder" size="0.13 0.002"
            pos="-0.14 -0.18 0.03" rgba="0.2 0.2 0.2 0.45"/>
      <geom name="prop3" class="visual" type="cylinder" size="0.13 0.002"
            pos="-0.14 0.18 0.03" rgba="0.2 0.2 0.2 0.45"/>
      <geom name="prop4" class="visual" type="cylinder" size="0.13 0.002"
            pos="0.14 0.18 0.03" rgba="0.2 0.2 0.2 0.45"/>
      <geom name="collision" class="collision" type="cylinder" size="0.36 0.04"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <site name="rotor1" pos="0.14 -0.18 0" zaxis="0 0 1" size="0.01"/>
      <site name="rotor2" pos="-0.14 -0.18 0" zaxis="0 0 1" size="0.01"/>
      <site name="rotor3" pos="-0.14 0.18 0" zaxis="0 0 1" size="0.01"/>
      <site name="rotor4" pos="0.14 0.18 0" zaxis="0 0 1" size="0.01"/>
    </body>
  </worldbody>
</mujoco>
