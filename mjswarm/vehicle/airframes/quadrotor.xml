<!--
  The quadrotor of Ghaderi, Toloei & Ghasemi (2024), Table 1, as one MuJoCo body.

  This file is the single source of the airframe: the scene builder attaches the
  body below once per drone, and the controllers read mass, inertia, rotor layout
  and rotor coefficients back from the compiled model (mjswarm.airframe).

  Units SI. Body frame: x forward, y left, z up; centre of mass at the origin,
  rotors in its plane. "+" layout, rotor i at site rotor{i}:
    rotor1 +x, rotor2 -y, rotor3 -x, rotor4 +y.
  Thrust c_T w^2 along body +z at each rotor; yaw reaction c_d w^2 with the sign
  airframe/rotor_spin (U4 = c_d(-w1^2 + w2^2 - w3^2 + w4^2), the paper's eq. 5).

  Inertia: the paper prints Izz = 0.013 kg m^2, which with Ixx = 0.11 and
  Iyy = 0.19 violates the triangle inequality (Iyy > Ixx + Izz): no rigid body
  has it and MuJoCo rejects it. Izz = 0.30 (about Ixx + Iyy, as for a flat
  airframe) is the nearest physical body and is what we use.

  Maximum rotor speed: sqrt(2) x hover speed, i.e. twice the hover thrust
  (thrust-to-weight 2): w_max = 711.3 rad/s. Hover: w_h = sqrt(m g / 4 c_T)
  = 503 rad/s.

  Geometry classes: "visual" geoms (group 2) never collide; the one
  "collision" geom (group 3) is a flat cylinder that covers the rotor discs
  (radius = arm 0.23 m + propeller 0.12 m = 0.35 m).
-->
<mujoco model="quadrotor">
  <compiler angle="radian"/>
  <custom>
    <numeric name="airframe/c_T" data="3.13e-5"/>
    <numeric name="airframe/c_d" data="7.5e-7"/>
    <numeric name="airframe/J_tp" data="6e-5"/>
    <numeric name="airframe/arm_length" data="0.23"/>
    <numeric name="airframe/prop_radius" data="0.12"/>
    <numeric name="airframe/w_max" data="711.3"/>
    <numeric name="airframe/rotor_spin" data="-1 1 -1 1"/>
    <numeric name="airframe/collision_radius" data="0.35"/>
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
      <inertial pos="0 0 0" mass="3.23" diaginertia="0.11 0.19 0.30"/>
      <geom name="hub" class="visual" type="cylinder" size="0.07 0.03" rgba="0.15 0.15 0.18 1"/>
      <geom name="canopy" class="visual" type="ellipsoid" size="0.06 0.05 0.035" pos="0.02 0 0.03"
            rgba="0.85 0.35 0.1 1"/>
      <geom name="arm_x" class="visual" type="capsule" size="0.012" fromto="-0.23 0 0 0.23 0 0"
            rgba="0.2 0.2 0.22 1"/>
      <geom name="arm_y" class="visual" type="capsule" size="0.012" fromto="0 -0.23 0 0 0.23 0"
            rgba="0.2 0.2 0.22 1"/>
      <geom name="motor1" class="visual" type="cylinder" size="0.022 0.02" pos="0.23 0 0.01"
            rgba="0.6 0.6 0.65 1"/>
      <geom name="motor2" class="visual" type="cylinder" size="0.022 0.02" pos="0 -0.23 0.01"
            rgba="0.6 0.6 0.65 1"/>
      <geom name="motor3" class="visual" type="cylinder" size="0.022 0.02" pos="-0.23 0 0.01"
            rgba="0.6 0.6 0.65 1"/>
      <geom name="motor4" class="visual" type="cylinder" size="0.022 0.02" pos="0 0.23 0.01"
            rgba="0.6 0.6 0.65 1"/>
      <!-- propeller discs: front rotor red so the heading reads in video -->
      <geom name="prop1" class="visual" type="cylinder" size="0.12 0.002" pos="0.23 0 0.035"
            rgba="0.9 0.2 0.2 0.45"/>
      <geom name="prop2" class="visual" type="cylinder" size="0.12 0.002" pos="0 -0.23 0.035"
            rgba="0.2 0.2 0.2 0.45"/>
      <geom name="prop3" class="visual" type="cylinder" size="0.12 0.002" pos="-0.23 0 0.035"
            rgba="0.2 0.2 0.2 0.45"/>
      <geom name="prop4" class="visual" type="cylinder" size="0.12 0.002" pos="0 0.23 0.035"
            rgba="0.2 0.2 0.2 0.45"/>
      <geom name="collision" class="collision" type="cylinder" size="0.35 0.04"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <site name="rotor1" pos="0.23 0 0" zaxis="0 0 1" size="0.01"/>
      <site name="rotor2" pos="0 -0.23 0" zaxis="0 0 1" size="0.01"/>
      <site name="rotor3" pos="-0.23 0 0" zaxis="0 0 1" size="0.01"/>
      <site name="rotor4" pos="0 0.23 0" zaxis="0 0 1" size="0.01"/>
    </body>
  </worldbody>
</mujoco>
