<!--
  Bitcraze Crazyflie 2.x nano quadrotor as one MuJoCo body (mission key
  drones.airframe: cf2).

  Sources (numbers only; the geometry below is the project's own primitives):
  - Mass 0.027 kg and principal inertia [2.3951e-5, 2.3951e-5, 3.2347e-5] kg m^2:
    MuJoCo Menagerie, bitcraze_crazyflie_2/cf2.xml (its body "cf2" inertial).
  - Thrust and torque coefficients: J. Foerster, "System Identification of the
    Crazyflie 2.0 Nano Quadrocopter", BSc thesis, ETH Zurich (IDSC), 2015:
    k_f = 3.16e-10 N/rpm^2, k_m = 7.94e-12 N m/rpm^2. In rad/s
    (1 rpm = 2 pi / 60 rad/s, so N/rpm^2 x (60 / 2 pi)^2 = N s^2):
    c_T = 3.16e-10 x 91.189 = 2.8816e-8 N s^2,
    c_d = 7.94e-12 x 91.189 = 7.2404e-10 N m s^2 (c_d / c_T = 0.02513 m).
  - Rotor drag k_d = 9.1785e-7 N/((rad/s)(m/s)): Foerster's identified linear drag
    K_xy (force = K_xy (sum_i w_i) v, w in rad/s), i.e. per rotor w_i k_d v_xy, the
    form of airframe/rotor_drag. k_z and k_h: the paper airframe's dimensionless
    ratios k_z R / c_T = 4.17, k_h R^2 / c_T = 6.09 (docs/physics.md) at c_T, R below.
  - Motor time constant 0.145 s up and down: 1 / 6.89 s^-1, the identified first-order
    thrust dynamics coefficient (thrust_dyn_coef) of the utiasDSL/crazyflow cf2x_L250
    model (Crazyflie 2.x with its stock motors and propellers).
  - Maximum rotor speed: thrust-to-weight 2.25 (gym-pybullet-drones' cf2x, Panerati et
    al. 2021, with the same k_f): w_max = sqrt(2.25 m g / (4 c_T)) = 2273.9 rad/s
    (21714 rpm); hover w_h = sqrt(m g / (4 c_T)) = 1515.9 rad/s.
  - Rotor inertia J_tp = 5e-8 kg m^2: estimate, a 0.25 g propeller as a 47 mm rod
    (m L^2 / 12 = 4.6e-8) plus the coreless motor's rotor.
  - Body drag 0.5 rho C_D A, C_D = 1.0 (as for the paper's airframe), areas the visual
    geoms below project: side 1.4e-3 m^2, top 2.2e-3 m^2.

  Layout "x", body x forward, y left, z up, centre of mass at the origin, rotors in
  its plane at (+-0.0325, +-0.0325) m (arm 0.046 m, Crazyflie 2.x motor spacing):
    rotor1 front-right, rotor2 back-right, rotor3 back-left, rotor4 front-left,
  the Crazyflie's M1..M4. M1 and M3 turn counter-clockwise seen from above (reaction
  -z on the body, spin -1), M2 and M4 clockwise (+1).

  Collision: one flat cylinder over the rotor discs, radius arm 0.046 m + propeller
  radius 0.0235 m = 0.0695 m, rounded up to 0.07 m.
-->
<mujoco model="cf2">
  <compiler angle="radian"/>
  <custom>
    <numeric name="airframe/c_T" data="2.8816e-8"/>
    <numeric name="airframe/c_d" data="7.2404e-10"/>
    <numeric name="airframe/J_tp" data="5e-8"/>
    <numeric name="airframe/arm_length" data="0.046"/>
    <numeric name="airframe/prop_radius" data="0.0235"/>
    <numeric name="airframe/w_max" data="2273.9"/>
    <numeric name="airframe/rotor_spin" data="-1 1 -1 1"/>
    <numeric name="airframe/collision_radius" data="0.07"/>
    <numeric name="airframe/motor_tau" data="0.145 0.145"/>
    <numeric name="airframe/body_drag" data="8.6e-4 8.6e-4 1.35e-3"/>
    <numeric name="airframe/rotor_drag" data="9.1785e-7 5.113e-6"/>
    <numeric name="airframe/translational_lift" data="3.178e-4"/>
    <!-- the floor's reach for missions that give none: the drones' own (apf.agent_influence,
         the paper's 1.5 m scaled by the collision radii, 0.07 / 0.35), not the obstacles'
         scaled 0.7 m: indoor flight holds 0.5-2 m above the floor, which then lifts no one
         above 0.43 m -->
    <numeric name="airframe/apf_floor_influence" data="0.3"/>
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
      <inertial pos="0 0 0" mass="0.027" diaginertia="2.3951e-5 2.3951e-5 3.2347e-5"/>
      <geom name="hub" class="visual" type="box" size="0.015 0.015 0.002" rgba="0.15 0.15 0.18 1"/>
      <geom name="canopy" class="visual" type="box" size="0.012 0.009 0.003" pos="0 0 0.005"
            rgba="0.85 0.35 0.1 1"/>
      <geom name="arm_x" class="visual" type="capsule" size="0.003"
            fromto="-0.0325 0.0325 0 0.0325 -0.0325 0" rgba="0.2 0.2 0.22 1"/>
      <geom name="arm_y" class="visual" type="capsule" size="0.003"
            fromto="-0.0325 -0.0325 0 0.0325 0.0325 0" rgba="0.2 0.2 0.22 1"/>
      <geom name="motor1" class="visual" type="cylinder" size="0.0035 0.005"
            pos="0.0325 -0.0325 0.002" rgba="0.6 0.6 0.65 1"/>
      <geom name="motor2" class="visual" type="cylinder" size="0.0035 0.005"
            pos="-0.0325 -0.0325 0.002" rgba="0.6 0.6 0.65 1"/>
      <geom name="motor3" class="visual" type="cylinder" size="0.0035 0.005"
            pos="-0.0325 0.0325 0.002" rgba="0.6 0.6 0.65 1"/>
      <geom name="motor4" class="visual" type="cylinder" size="0.0035 0.005"
            pos="0.0325 0.0325 0.002" rgba="0.6 0.6 0.65 1"/>
      <!-- propeller discs: front-right rotor red so the heading reads in video -->
      <geom name="prop1" class="visual" type="cylinder" size="0.0235 0.0005"
            pos="0.0325 -0.0325 0.008" rgba="0.9 0.2 0.2 0.45"/>
      <geom name="prop2" class="visual" type="cylinder" size="0.0235 0.0005"
            pos="-0.0325 -0.0325 0.008" rgba="0.2 0.2 0.2 0.45"/>
      <geom name="prop3" class="visual" type="cylinder" size="0.0235 0.0005"
            pos="-0.0325 0.0325 0.008" rgba="0.2 0.2 0.2 0.45"/>
      <geom name="prop4" class="visual" type="cylinder" size="0.0235 0.0005"
            pos="0.0325 0.0325 0.008" rgba="0.2 0.2 0.2 0.45"/>
      <geom name="collision" class="collision" type="cylinder" size="0.07 0.01"/>
      <site name="imu" pos="0 0 0" size="0.002"/>
      <site name="rotor1" pos="0.0325 -0.0325 0" zaxis="0 0 1" size="0.002"/>
      <site name="rotor2" pos="-0.0325 -0.0325 0" zaxis="0 0 1" size="0.002"/>
      <site name="rotor3" pos="-0.0325 0.0325 0" zaxis="0 0 1" size="0.002"/>
      <site name="rotor4" pos="0.0325 0.0325 0" zaxis="0 0 1" size="0.002"/>
    </body>
  </worldbody>
</mujoco>
