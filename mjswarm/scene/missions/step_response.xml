<mujoco model="step_response">
  <compiler angle="radian"/>

  <statistic extent="32.0156" center="0 0 7.5"/>

  <visual>
    <global offwidth="1920" offheight="1080"/>
    <headlight ambient="0.35 0.35 0.35"/>
    <map zfar="2000"/>
  </visual>

  <default>
    <default class="drone0/main">
      <default class="drone0/quadrotor">
        <default class="drone0/visual">
          <geom contype="0" conaffinity="0" group="2" density="0"/>
        </default>
        <default class="drone0/collision">
          <geom conaffinity="3" group="3" rgba="0.3 0.6 1 0.15" density="0"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <texture type="skybox" colorspace="auto" name="sky" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.95 0.97 1" width="256" height="1536"/>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" rgb1="0.32 0.36 0.3" rgb2="0.4 0.44 0.37" width="256" height="256"/>
    <material name="floor" texture="grid" texuniform="true"/>
  </asset>

  <worldbody>
    <geom name="floor" size="60 60 1" type="plane" contype="2" material="floor"/>
    <camera name="overview" pos="0 0 27.7635"/>
    <light name="sun" castshadow="false" pos="0 0 100" dir="0.282216 0.188144 -0.940721" type="directional"/>
    <frame pos="0 0 5">
      <body name="drone0/body" childclass="drone0/quadrotor">
        <inertial pos="0 0 0" mass="3.23" diaginertia="0.11 0.19 0.3"/>
        <joint name="drone0/root" type="free"/>
        <geom name="drone0/hub" class="drone0/visual" size="0.07 0.03" type="cylinder" rgba="0.15 0.15 0.18 1"/>
        <geom name="drone0/canopy" class="drone0/visual" size="0.06 0.05 0.035" pos="0.02 0 0.03" type="ellipsoid" rgba="0.85 0.35 0.1 1"/>
        <geom name="drone0/arm_x" class="drone0/visual" size="0.012 0.23" quat="0.707107 0 -0.707107 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone0/arm_y" class="drone0/visual" size="0.012 0.23" quat="0.707107 0.707107 0 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone0/motor1" class="drone0/visual" size="0.022 0.02" pos="0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone0/motor2" class="drone0/visual" size="0.022 0.02" pos="0 -0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone0/motor3" class="drone0/visual" size="0.022 0.02" pos="-0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone0/motor4" class="drone0/visual" size="0.022 0.02" pos="0 0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone0/prop1" class="drone0/visual" size="0.12 0.002" pos="0.23 0 0.035" type="cylinder" rgba="0.9 0.2 0.2 0.45"/>
        <geom name="drone0/prop2" class="drone0/visual" size="0.12 0.002" pos="0 -0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone0/prop3" class="drone0/visual" size="0.12 0.002" pos="-0.23 0 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone0/prop4" class="drone0/visual" size="0.12 0.002" pos="0 0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone0/collision" class="drone0/collision" size="0.35 0.04" type="cylinder"/>
        <site name="drone0/imu" size="0.01"/>
        <site name="drone0/rotor1" size="0.01" pos="0.23 0 0"/>
        <site name="drone0/rotor2" size="0.01" pos="0 -0.23 0"/>
        <site name="drone0/rotor3" size="0.01" pos="-0.23 0 0"/>
        <site name="drone0/rotor4" size="0.01" pos="0 0.23 0"/>
      </body>
    </frame>
    <body name="swarm" pos="0 0 5" mocap="true">
      <camera name="chase" quat="0.707885 0.377588 -0.280937 -0.526688" pos="-5.26716 -1.58015 3.6881"/>
      <camera name="top" pos="0 0 6.62132"/>
    </body>
  </worldbody>

  <custom>
    <numeric name="drone0/airframe/c_T" size="1" data="3.13e-05"/>
    <numeric name="drone0/airframe/c_d" size="1" data="7.5e-07"/>
    <numeric name="drone0/airframe/J_tp" size="1" data="6e-05"/>
    <numeric name="drone0/airframe/arm_length" size="1" data="0.23"/>
    <numeric name="drone0/airframe/prop_radius" size="1" data="0.12"/>
    <numeric name="drone0/airframe/w_max" size="1" data="711.3"/>
    <numeric name="drone0/airframe/rotor_spin" size="4" data="-1 1 -1 1"/>
    <numeric name="drone0/airframe/collision_radius" size="1" data="0.35"/>
    <text name="mjswarm/mission"><![CDATA[{"apf":{"field":false},"arena":{"lower":[-10,-10,0],"upper":[10,10,15]},"controller":{"mpc":{"max_speed":Infinity},"type":"mpc"},"description":"One drone: 1 m steps in x, y, z and a 30 degree yaw step from hover","drones":{"start":[[0,0,5]]},"formation":{"offsets":[[0,0,0]]},"leader":{"path":"steps","steps":[[1,1,0,0,0],[6,1,1,0,0],[11,1,1,1,0],[16,1,1,1,30]]},"name":"step_response","render":{"camera":"chase","fps":30,"height":480,"width":640},"seed":0,"timing":{"control_hz":100,"dt_physics":0.002,"duration":21.0}}]]></text>
    <text name="mjswarm/version" data="0.2.0"/>
  </custom>
</mujoco>
