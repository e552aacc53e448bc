<mujoco model="formation_spiral">
  <compiler angle="radian"/>

  <statistic extent="120" center="0 0 20"/>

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
    <default class="drone1/main">
      <default class="drone1/quadrotor">
        <default class="drone1/visual">
          <geom contype="0" conaffinity="0" group="2" density="0"/>
        </default>
        <default class="drone1/collision">
          <geom conaffinity="3" group="3" rgba="0.3 0.6 1 0.15" density="0"/>
        </default>
      </default>
    </default>
    <default class="drone2/main">
      <default class="drone2/quadrotor">
        <default class="drone2/visual">
          <geom contype="0" conaffinity="0" group="2" density="0"/>
        </default>
        <default class="drone2/collision">
          <geom conaffinity="3" group="3" rgba="0.3 0.6 1 0.15" density="0"/>
        </default>
      </default>
    </default>
    <default class="drone3/main">
      <default class="drone3/quadrotor">
        <default class="drone3/visual">
          <geom contype="0" conaffinity="0" group="2" density="0"/>
        </default>
        <default class="drone3/collision">
          <geom conaffinity="3" group="3" rgba="0.3 0.6 1 0.15" density="0"/>
        </default>
      </default>
    </default>
    <default class="drone4/main">
      <default class="drone4/quadrotor">
        <default class="drone4/visual">
          <geom contype="0" conaffinity="0" group="2" density="0"/>
        </default>
        <default class="drone4/collision">
          <geom conaffinity="3" group="3" rgba="0.3 0.6 1 0.15" density="0"/>
        </default>
      </default>
    </default>
    <default class="drone5/main">
      <default class="drone5/quadrotor">
        <default class="drone5/visual">
          <geom contype="0" conaffinity="0" group="2" density="0"/>
        </default>
        <default class="drone5/collision">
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
    <geom name="floor" size="90 90 1" type="plane" contype="2" material="floor"/>
    <camera name="overview" pos="0 0 111.054"/>
    <light name="sun" castshadow="false" pos="0 0 100" dir="0.282216 0.188144 -0.940721" type="directional"/>
    <frame pos="25 0 8" quat="0.707107 0 0 0.707107">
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
    <frame pos="30 -1.5 8" quat="0.707107 0 0 0.707107">
      <body name="drone1/body" childclass="drone1/quadrotor">
        <inertial pos="0 0 0" mass="3.23" diaginertia="0.11 0.19 0.3"/>
        <joint name="drone1/root" type="free"/>
        <geom name="drone1/hub" class="drone1/visual" size="0.07 0.03" type="cylinder" rgba="0.15 0.15 0.18 1"/>
        <geom name="drone1/canopy" class="drone1/visual" size="0.06 0.05 0.035" pos="0.02 0 0.03" type="ellipsoid" rgba="0.85 0.35 0.1 1"/>
        <geom name="drone1/arm_x" class="drone1/visual" size="0.012 0.23" quat="0.707107 0 -0.707107 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone1/arm_y" class="drone1/visual" size="0.012 0.23" quat="0.707107 0.707107 0 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone1/motor1" class="drone1/visual" size="0.022 0.02" pos="0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone1/motor2" class="drone1/visual" size="0.022 0.02" pos="0 -0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone1/motor3" class="drone1/visual" size="0.022 0.02" pos="-0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone1/motor4" class="drone1/visual" size="0.022 0.02" pos="0 0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone1/prop1" class="drone1/visual" size="0.12 0.002" pos="0.23 0 0.035" type="cylinder" rgba="0.9 0.2 0.2 0.45"/>
        <geom name="drone1/prop2" class="drone1/visual" size="0.12 0.002" pos="0 -0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone1/prop3" class="drone1/visual" size="0.12 0.002" pos="-0.23 0 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone1/prop4" class="drone1/visual" size="0.12 0.002" pos="0 0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone1/collision" class="drone1/collision" size="0.35 0.04" type="cylinder"/>
        <site name="drone1/imu" size="0.01"/>
        <site name="drone1/rotor1" size="0.01" pos="0.23 0 0"/>
        <site name="drone1/rotor2" size="0.01" pos="0 -0.23 0"/>
        <site name="drone1/rotor3" size="0.01" pos="-0.23 0 0"/>
        <site name="drone1/rotor4" size="0.01" pos="0 0.23 0"/>
      </body>
    </frame>
    <frame pos="30.5 -8.5 8" quat="0.707107 0 0 0.707107">
      <body name="drone2/body" childclass="drone2/quadrotor">
        <inertial pos="0 0 0" mass="3.23" diaginertia="0.11 0.19 0.3"/>
        <joint name="drone2/root" type="free"/>
        <geom name="drone2/hub" class="drone2/visual" size="0.07 0.03" type="cylinder" rgba="0.15 0.15 0.18 1"/>
        <geom name="drone2/canopy" class="drone2/visual" size="0.06 0.05 0.035" pos="0.02 0 0.03" type="ellipsoid" rgba="0.85 0.35 0.1 1"/>
        <geom name="drone2/arm_x" class="drone2/visual" size="0.012 0.23" quat="0.707107 0 -0.707107 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone2/arm_y" class="drone2/visual" size="0.012 0.23" quat="0.707107 0.707107 0 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone2/motor1" class="drone2/visual" size="0.022 0.02" pos="0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone2/motor2" class="drone2/visual" size="0.022 0.02" pos="0 -0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone2/motor3" class="drone2/visual" size="0.022 0.02" pos="-0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone2/motor4" class="drone2/visual" size="0.022 0.02" pos="0 0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone2/prop1" class="drone2/visual" size="0.12 0.002" pos="0.23 0 0.035" type="cylinder" rgba="0.9 0.2 0.2 0.45"/>
        <geom name="drone2/prop2" class="drone2/visual" size="0.12 0.002" pos="0 -0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone2/prop3" class="drone2/visual" size="0.12 0.002" pos="-0.23 0 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone2/prop4" class="drone2/visual" size="0.12 0.002" pos="0 0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone2/collision" class="drone2/collision" size="0.35 0.04" type="cylinder"/>
        <site name="drone2/imu" size="0.01"/>
        <site name="drone2/rotor1" size="0.01" pos="0.23 0 0"/>
        <site name="drone2/rotor2" size="0.01" pos="0 -0.23 0"/>
        <site name="drone2/rotor3" size="0.01" pos="-0.23 0 0"/>
        <site name="drone2/rotor4" size="0.01" pos="0 0.23 0"/>
      </body>
    </frame>
    <frame pos="25.5 -11.5 8" quat="0.707107 0 0 0.707107">
      <body name="drone3/body" childclass="drone3/quadrotor">
        <inertial pos="0 0 0" mass="3.23" diaginertia="0.11 0.19 0.3"/>
        <joint name="drone3/root" type="free"/>
        <geom name="drone3/hub" class="drone3/visual" size="0.07 0.03" type="cylinder" rgba="0.15 0.15 0.18 1"/>
        <geom name="drone3/canopy" class="drone3/visual" size="0.06 0.05 0.035" pos="0.02 0 0.03" type="ellipsoid" rgba="0.85 0.35 0.1 1"/>
        <geom name="drone3/arm_x" class="drone3/visual" size="0.012 0.23" quat="0.707107 0 -0.707107 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone3/arm_y" class="drone3/visual" size="0.012 0.23" quat="0.707107 0.707107 0 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone3/motor1" class="drone3/visual" size="0.022 0.02" pos="0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone3/motor2" class="drone3/visual" size="0.022 0.02" pos="0 -0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone3/motor3" class="drone3/visual" size="0.022 0.02" pos="-0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone3/motor4" class="drone3/visual" size="0.022 0.02" pos="0 0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone3/prop1" class="drone3/visual" size="0.12 0.002" pos="0.23 0 0.035" type="cylinder" rgba="0.9 0.2 0.2 0.45"/>
        <geom name="drone3/prop2" class="drone3/visual" size="0.12 0.002" pos="0 -0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone3/prop3" class="drone3/visual" size="0.12 0.002" pos="-0.23 0 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone3/prop4" class="drone3/visual" size="0.12 0.002" pos="0 0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone3/collision" class="drone3/collision" size="0.35 0.04" type="cylinder"/>
        <site name="drone3/imu" size="0.01"/>
        <site name="drone3/rotor1" size="0.01" pos="0.23 0 0"/>
        <site name="drone3/rotor2" size="0.01" pos="0 -0.23 0"/>
        <site name="drone3/rotor3" size="0.01" pos="-0.23 0 0"/>
        <site name="drone3/rotor4" size="0.01" pos="0 0.23 0"/>
      </body>
    </frame>
    <frame pos="19.5 -8 8" quat="0.707107 0 0 0.707107">
      <body name="drone4/body" childclass="drone4/quadrotor">
        <inertial pos="0 0 0" mass="3.23" diaginertia="0.11 0.19 0.3"/>
        <joint name="drone4/root" type="free"/>
        <geom name="drone4/hub" class="drone4/visual" size="0.07 0.03" type="cylinder" rgba="0.15 0.15 0.18 1"/>
        <geom name="drone4/canopy" class="drone4/visual" size="0.06 0.05 0.035" pos="0.02 0 0.03" type="ellipsoid" rgba="0.85 0.35 0.1 1"/>
        <geom name="drone4/arm_x" class="drone4/visual" size="0.012 0.23" quat="0.707107 0 -0.707107 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone4/arm_y" class="drone4/visual" size="0.012 0.23" quat="0.707107 0.707107 0 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone4/motor1" class="drone4/visual" size="0.022 0.02" pos="0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone4/motor2" class="drone4/visual" size="0.022 0.02" pos="0 -0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone4/motor3" class="drone4/visual" size="0.022 0.02" pos="-0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone4/motor4" class="drone4/visual" size="0.022 0.02" pos="0 0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone4/prop1" class="drone4/visual" size="0.12 0.002" pos="0.23 0 0.035" type="cylinder" rgba="0.9 0.2 0.2 0.45"/>
        <geom name="drone4/prop2" class="drone4/visual" size="0.12 0.002" pos="0 -0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone4/prop3" class="drone4/visual" size="0.12 0.002" pos="-0.23 0 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone4/prop4" class="drone4/visual" size="0.12 0.002" pos="0 0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone4/collision" class="drone4/collision" size="0.35 0.04" type="cylinder"/>
        <site name="drone4/imu" size="0.01"/>
        <site name="drone4/rotor1" size="0.01" pos="0.23 0 0"/>
        <site name="drone4/rotor2" size="0.01" pos="0 -0.23 0"/>
        <site name="drone4/rotor3" size="0.01" pos="-0.23 0 0"/>
        <site name="drone4/rotor4" size="0.01" pos="0 0.23 0"/>
      </body>
    </frame>
    <frame pos="20 -1.5 8" quat="0.707107 0 0 0.707107">
      <body name="drone5/body" childclass="drone5/quadrotor">
        <inertial pos="0 0 0" mass="3.23" diaginertia="0.11 0.19 0.3"/>
        <joint name="drone5/root" type="free"/>
        <geom name="drone5/hub" class="drone5/visual" size="0.07 0.03" type="cylinder" rgba="0.15 0.15 0.18 1"/>
        <geom name="drone5/canopy" class="drone5/visual" size="0.06 0.05 0.035" pos="0.02 0 0.03" type="ellipsoid" rgba="0.85 0.35 0.1 1"/>
        <geom name="drone5/arm_x" class="drone5/visual" size="0.012 0.23" quat="0.707107 0 -0.707107 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone5/arm_y" class="drone5/visual" size="0.012 0.23" quat="0.707107 0.707107 0 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone5/motor1" class="drone5/visual" size="0.022 0.02" pos="0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone5/motor2" class="drone5/visual" size="0.022 0.02" pos="0 -0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone5/motor3" class="drone5/visual" size="0.022 0.02" pos="-0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone5/motor4" class="drone5/visual" size="0.022 0.02" pos="0 0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone5/prop1" class="drone5/visual" size="0.12 0.002" pos="0.23 0 0.035" type="cylinder" rgba="0.9 0.2 0.2 0.45"/>
        <geom name="drone5/prop2" class="drone5/visual" size="0.12 0.002" pos="0 -0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone5/prop3" class="drone5/visual" size="0.12 0.002" pos="-0.23 0 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone5/prop4" class="drone5/visual" size="0.12 0.002" pos="0 0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone5/collision" class="drone5/collision" size="0.35 0.04" type="cylinder"/>
        <site name="drone5/imu" size="0.01"/>
        <site name="drone5/rotor1" size="0.01" pos="0.23 0 0"/>
        <site name="drone5/rotor2" size="0.01" pos="0 -0.23 0"/>
        <site name="drone5/rotor3" size="0.01" pos="-0.23 0 0"/>
        <site name="drone5/rotor4" size="0.01" pos="0 0.23 0"/>
      </body>
    </frame>
    <body name="swarm" pos="25.0833 -5.16667 8" mocap="true">
      <camera name="chase" quat="0.707885 0.377588 -0.280937 -0.526688" pos="-20.7081 -6.21244 14.5"/>
      <camera name="top" pos="0 0 26.0321"/>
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
    <numeric name="drone1/airframe/c_T" size="1" data="3.13e-05"/>
    <numeric name="drone1/airframe/c_d" size="1" data="7.5e-07"/>
    <numeric name="drone1/airframe/J_tp" size="1" data="6e-05"/>
    <numeric name="drone1/airframe/arm_length" size="1" data="0.23"/>
    <numeric name="drone1/airframe/prop_radius" size="1" data="0.12"/>
    <numeric name="drone1/airframe/w_max" size="1" data="711.3"/>
    <numeric name="drone1/airframe/rotor_spin" size="4" data="-1 1 -1 1"/>
    <numeric name="drone1/airframe/collision_radius" size="1" data="0.35"/>
    <numeric name="drone2/airframe/c_T" size="1" data="3.13e-05"/>
    <numeric name="drone2/airframe/c_d" size="1" data="7.5e-07"/>
    <numeric name="drone2/airframe/J_tp" size="1" data="6e-05"/>
    <numeric name="drone2/airframe/arm_length" size="1" data="0.23"/>
    <numeric name="drone2/airframe/prop_radius" size="1" data="0.12"/>
    <numeric name="drone2/airframe/w_max" size="1" data="711.3"/>
    <numeric name="drone2/airframe/rotor_spin" size="4" data="-1 1 -1 1"/>
    <numeric name="drone2/airframe/collision_radius" size="1" data="0.35"/>
    <numeric name="drone3/airframe/c_T" size="1" data="3.13e-05"/>
    <numeric name="drone3/airframe/c_d" size="1" data="7.5e-07"/>
    <numeric name="drone3/airframe/J_tp" size="1" data="6e-05"/>
    <numeric name="drone3/airframe/arm_length" size="1" data="0.23"/>
    <numeric name="drone3/airframe/prop_radius" size="1" data="0.12"/>
    <numeric name="drone3/airframe/w_max" size="1" data="711.3"/>
    <numeric name="drone3/airframe/rotor_spin" size="4" data="-1 1 -1 1"/>
    <numeric name="drone3/airframe/collision_radius" size="1" data="0.35"/>
    <numeric name="drone4/airframe/c_T" size="1" data="3.13e-05"/>
    <numeric name="drone4/airframe/c_d" size="1" data="7.5e-07"/>
    <numeric name="drone4/airframe/J_tp" size="1" data="6e-05"/>
    <numeric name="drone4/airframe/arm_length" size="1" data="0.23"/>
    <numeric name="drone4/airframe/prop_radius" size="1" data="0.12"/>
    <numeric name="drone4/airframe/w_max" size="1" data="711.3"/>
    <numeric name="drone4/airframe/rotor_spin" size="4" data="-1 1 -1 1"/>
    <numeric name="drone4/airframe/collision_radius" size="1" data="0.35"/>
    <numeric name="drone5/airframe/c_T" size="1" data="3.13e-05"/>
    <numeric name="drone5/airframe/c_d" size="1" data="7.5e-07"/>
    <numeric name="drone5/airframe/J_tp" size="1" data="6e-05"/>
    <numeric name="drone5/airframe/arm_length" size="1" data="0.23"/>
    <numeric name="drone5/airframe/prop_radius" size="1" data="0.12"/>
    <numeric name="drone5/airframe/w_max" size="1" data="711.3"/>
    <numeric name="drone5/airframe/rotor_spin" size="4" data="-1 1 -1 1"/>
    <numeric name="drone5/airframe/collision_radius" size="1" data="0.35"/>
    <text name="mjswarm/mission"><![CDATA[{"apf":{"field":"improved"},"arena":{"lower":[-40,-40,0],"upper":[40,40,40]},"controller":{"mpc":{"max_speed":Infinity},"type":"mpc"},"description":"Leader + five followers in a hexagon on a climbing spiral at 2 m/s","drones":{"leader":0,"start":[[25,0,8],[30,-1.5,8],[30.5,-8.5,8],[25.5,-11.5,8],[19.5,-8,8],[20,-1.5,8]],"start_yaw_deg":90},"formation":{"offsets":[[0,0,0],[-2.5,-4.33,0],[-7.5,-4.33,0],[-10,0,0],[-7.5,4.33,0],[-2.5,4.33,0]]},"leader":{"climb_rate":0.2,"path":"spiral","radius":25.0,"speed":2.0,"start_angle":0.0,"yaw":"heading"},"name":"formation_spiral","render":{"camera":"chase","fps":30,"height":480,"width":640},"seed":0,"timing":{"control_hz":100,"dt_physics":0.002,"duration":75.0}}]]></text>
    <text name="mjswarm/version" data="0.2.0"/>
  </custom>
</mujoco>
