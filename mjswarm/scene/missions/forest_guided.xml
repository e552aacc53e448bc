<mujoco model="forest_guided">
  <compiler angle="radian"/>

  <statistic extent="141.774" center="0 40 20"/>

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
    <default class="drone6/main">
      <default class="drone6/quadrotor">
        <default class="drone6/visual">
          <geom contype="0" conaffinity="0" group="2" density="0"/>
        </default>
        <default class="drone6/collision">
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
    <geom name="floor" size="105 105 1" pos="0 40 0" type="plane" contype="2" material="floor"/>
    <camera name="overview" pos="0 40 152.699"/>
    <light name="sun" castshadow="false" pos="0 40 100" dir="0.282216 0.188144 -0.940721" type="directional"/>
    <frame pos="0 5 4">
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
    <frame pos="-3 5 4">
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
    <frame pos="-1.5 7.59808 4">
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
    <frame pos="-1.5 2.40192 4">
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
    <frame pos="1.5 7.59808 4">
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
    <frame pos="1.5 2.40192 4">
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
    <frame pos="3 5 4">
      <body name="drone6/body" childclass="drone6/quadrotor">
        <inertial pos="0 0 0" mass="3.23" diaginertia="0.11 0.19 0.3"/>
        <joint name="drone6/root" type="free"/>
        <geom name="drone6/hub" class="drone6/visual" size="0.07 0.03" type="cylinder" rgba="0.15 0.15 0.18 1"/>
        <geom name="drone6/canopy" class="drone6/visual" size="0.06 0.05 0.035" pos="0.02 0 0.03" type="ellipsoid" rgba="0.85 0.35 0.1 1"/>
        <geom name="drone6/arm_x" class="drone6/visual" size="0.012 0.23" quat="0.707107 0 -0.707107 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone6/arm_y" class="drone6/visual" size="0.012 0.23" quat="0.707107 0.707107 0 0" type="capsule" rgba="0.2 0.2 0.22 1"/>
        <geom name="drone6/motor1" class="drone6/visual" size="0.022 0.02" pos="0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone6/motor2" class="drone6/visual" size="0.022 0.02" pos="0 -0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone6/motor3" class="drone6/visual" size="0.022 0.02" pos="-0.23 0 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone6/motor4" class="drone6/visual" size="0.022 0.02" pos="0 0.23 0.01" type="cylinder" rgba="0.6 0.6 0.65 1"/>
        <geom name="drone6/prop1" class="drone6/visual" size="0.12 0.002" pos="0.23 0 0.035" type="cylinder" rgba="0.9 0.2 0.2 0.45"/>
        <geom name="drone6/prop2" class="drone6/visual" size="0.12 0.002" pos="0 -0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone6/prop3" class="drone6/visual" size="0.12 0.002" pos="-0.23 0 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone6/prop4" class="drone6/visual" size="0.12 0.002" pos="0 0.23 0.035" type="cylinder" rgba="0.2 0.2 0.2 0.45"/>
        <geom name="drone6/collision" class="drone6/collision" size="0.35 0.04" type="cylinder"/>
        <site name="drone6/imu" size="0.01"/>
        <site name="drone6/rotor1" size="0.01" pos="0.23 0 0"/>
        <site name="drone6/rotor2" size="0.01" pos="0 -0.23 0"/>
        <site name="drone6/rotor3" size="0.01" pos="-0.23 0 0"/>
        <site name="drone6/rotor4" size="0.01" pos="0 0.23 0"/>
      </body>
    </frame>
    <body name="obstacle0" pos="-6.9064 17.0487 15" mocap="true">
      <geom name="obstacle0/geom" size="0.30924 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle1" pos="9.39811 60.6378 15" mocap="true">
      <geom name="obstacle1/geom" size="0.154132 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle2" pos="6.8849 42.1812 15" mocap="true">
      <geom name="obstacle2/geom" size="0.301659 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle3" pos="9.47561 15.1369 15" mocap="true">
      <geom name="obstacle3/geom" size="0.383768 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle4" pos="-13.9924 51.4828 15" mocap="true">
      <geom name="obstacle4/geom" size="0.364351 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle5" pos="10.8954 42.0731 15" mocap="true">
      <geom name="obstacle5/geom" size="0.193914 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle6" pos="-2.31938 16.416 15" mocap="true">
      <geom name="obstacle6/geom" size="0.224928 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle7" pos="5.11873 47.3595 15" mocap="true">
      <geom name="obstacle7/geom" size="0.181071 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle8" pos="-3.48967 64.8605 15" mocap="true">
      <geom name="obstacle8/geom" size="0.303846 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle9" pos="-3.33236 21.7548 15" mocap="true">
      <geom name="obstacle9/geom" size="0.322112 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle10" pos="0.76063 30.5121 15" mocap="true">
      <geom name="obstacle10/geom" size="0.330372 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle11" pos="11.6846 61.7022 15" mocap="true">
      <geom name="obstacle11/geom" size="0.271459 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle12" pos="-4.86266 34.581 15" mocap="true">
      <geom name="obstacle12/geom" size="0.298575 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle13" pos="-8.18527 46.1594 15" mocap="true">
      <geom name="obstacle13/geom" size="0.372569 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle14" pos="9.97932 54.3549 15" mocap="true">
      <geom name="obstacle14/geom" size="0.171004 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle15" pos="11.2945 17.9284 15" mocap="true">
      <geom name="obstacle15/geom" size="0.209842 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle16" pos="-10.4916 37.517 15" mocap="true">
      <geom name="obstacle16/geom" size="0.234029 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle17" pos="-9.04461 19.5377 15" mocap="true">
      <geom name="obstacle17/geom" size="0.251138 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle18" pos="-6.03912 48.5997 15" mocap="true">
      <geom name="obstacle18/geom" size="0.295083 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle19" pos="13.2634 33.2555 15" mocap="true">
      <geom name="obstacle19/geom" size="0.199879 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle20" pos="3.87324 61.3577 15" mocap="true">
      <geom name="obstacle20/geom" size="0.176374 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle21" pos="13.6377 39.9948 15" mocap="true">
      <geom name="obstacle21/geom" size="0.260094 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle22" pos="3.6064 64.7548 15" mocap="true">
      <geom name="obstacle22/geom" size="0.256307 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle23" pos="-1.19865 52.8864 15" mocap="true">
      <geom name="obstacle23/geom" size="0.387236 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle24" pos="0.879365 54.2893 15" mocap="true">
      <geom name="obstacle24/geom" size="0.274356 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle25" pos="7.03451 50.5571 15" mocap="true">
      <geom name="obstacle25/geom" size="0.253664 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle26" pos="-11.552 51.4508 15" mocap="true">
      <geom name="obstacle26/geom" size="0.383015 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle27" pos="14.0378 15.7353 15" mocap="true">
      <geom name="obstacle27/geom" size="0.381856 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle28" pos="14.4359 62.8605 15" mocap="true">
      <geom name="obstacle28/geom" size="0.36591 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle29" pos="14.1789 59.4968 15" mocap="true">
      <geom name="obstacle29/geom" size="0.187191 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle30" pos="-0.600362 26.6186 15" mocap="true">
      <geom name="obstacle30/geom" size="0.355593 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle31" pos="12.7059 28.3065 15" mocap="true">
      <geom name="obstacle31/geom" size="0.35047 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle32" pos="-1.71742 61.5509 15" mocap="true">
      <geom name="obstacle32/geom" size="0.284734 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle33" pos="6.96019 45.7187 15" mocap="true">
      <geom name="obstacle33/geom" size="0.160128 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle34" pos="6.57659 15.7996 15" mocap="true">
      <geom name="obstacle34/geom" size="0.157091 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle35" pos="0.382762 61.4552 15" mocap="true">
      <geom name="obstacle35/geom" size="0.339488 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle36" pos="-2.09104 63.3031 15" mocap="true">
      <geom name="obstacle36/geom" size="0.236077 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle37" pos="-7.23406 27.0838 15" mocap="true">
      <geom name="obstacle37/geom" size="0.290558 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle38" pos="-8.22392 21.2277 15" mocap="true">
      <geom name="obstacle38/geom" size="0.37203 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle39" pos="2.58369 42.7045 15" mocap="true">
      <geom name="obstacle39/geom" size="0.222083 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle40" pos="9.54363 46.3253 15" mocap="true">
      <geom name="obstacle40/geom" size="0.253224 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle41" pos="-3.91787 42.6306 15" mocap="true">
      <geom name="obstacle41/geom" size="0.389769 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle42" pos="10.4487 22.2737 15" mocap="true">
      <geom name="obstacle42/geom" size="0.298481 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle43" pos="-2.53848 56.4902 15" mocap="true">
      <geom name="obstacle43/geom" size="0.355677 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle44" pos="-4.04862 18.9315 15" mocap="true">
      <geom name="obstacle44/geom" size="0.152489 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle45" pos="-11.1955 58.2389 15" mocap="true">
      <geom name="obstacle45/geom" size="0.38595 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle46" pos="-3.57688 36.4887 15" mocap="true">
      <geom name="obstacle46/geom" size="0.164866 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle47" pos="14.2939 53.7846 15" mocap="true">
      <geom name="obstacle47/geom" size="0.272212 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle48" pos="-6.9049 58.156 15" mocap="true">
      <geom name="obstacle48/geom" size="0.227214 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle49" pos="-5.52169 24.1356 15" mocap="true">
      <geom name="obstacle49/geom" size="0.398729 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle50" pos="9.37006 48.3945 15" mocap="true">
      <geom name="obstacle50/geom" size="0.370025 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle51" pos="12.7714 52.4124 15" mocap="true">
      <geom name="obstacle51/geom" size="0.389603 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle52" pos="6.43856 23.3526 15" mocap="true">
      <geom name="obstacle52/geom" size="0.317515 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle53" pos="12.3077 43.07 15" mocap="true">
      <geom name="obstacle53/geom" size="0.248889 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle54" pos="-9.17611 41.3011 15" mocap="true">
      <geom name="obstacle54/geom" size="0.294584 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle55" pos="-12.3319 64.0971 15" mocap="true">
      <geom name="obstacle55/geom" size="0.280859 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle56" pos="-14.8077 53.6325 15" mocap="true">
      <geom name="obstacle56/geom" size="0.292849 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle57" pos="2.6961 30.9841 15" mocap="true">
      <geom name="obstacle57/geom" size="0.394566 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle58" pos="5.1758 24.7554 15" mocap="true">
      <geom name="obstacle58/geom" size="0.196877 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle59" pos="-12.367 34.7546 15" mocap="true">
      <geom name="obstacle59/geom" size="0.33147 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle60" pos="12.4597 21.3702 15" mocap="true">
      <geom name="obstacle60/geom" size="0.341479 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle61" pos="-0.102849 23.1772 15" mocap="true">
      <geom name="obstacle61/geom" size="0.308517 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle62" pos="-5.45948 50.544 15" mocap="true">
      <geom name="obstacle62/geom" size="0.318433 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle63" pos="2.36276 24.8617 15" mocap="true">
      <geom name="obstacle63/geom" size="0.173186 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle64" pos="-0.334619 64.4348 15" mocap="true">
      <geom name="obstacle64/geom" size="0.352034 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle65" pos="-3.54556 31.2773 15" mocap="true">
      <geom name="obstacle65/geom" size="0.358747 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle66" pos="8.43572 39.2768 15" mocap="true">
      <geom name="obstacle66/geom" size="0.398507 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle67" pos="8.89918 26.2664 15" mocap="true">
      <geom name="obstacle67/geom" size="0.230572 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle68" pos="9.63309 64.0914 15" mocap="true">
      <geom name="obstacle68/geom" size="0.325946 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle69" pos="-0.715588 58.1893 15" mocap="true">
      <geom name="obstacle69/geom" size="0.378459 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle70" pos="-6.18227 53.3826 15" mocap="true">
      <geom name="obstacle70/geom" size="0.325392 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle71" pos="-0.714991 36.427 15" mocap="true">
      <geom name="obstacle71/geom" size="0.168435 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle72" pos="2.58901 21.1345 15" mocap="true">
      <geom name="obstacle72/geom" size="0.255934 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle73" pos="5.52151 56.1891 15" mocap="true">
      <geom name="obstacle73/geom" size="0.383442 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle74" pos="2.4996 17.0109 15" mocap="true">
      <geom name="obstacle74/geom" size="0.3742 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle75" pos="2.07078 56.2979 15" mocap="true">
      <geom name="obstacle75/geom" size="0.327872 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle76" pos="-9.86936 34.5837 15" mocap="true">
      <geom name="obstacle76/geom" size="0.237639 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle77" pos="-1.82313 44.419 15" mocap="true">
      <geom name="obstacle77/geom" size="0.338262 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle78" pos="6.78371 29.0041 15" mocap="true">
      <geom name="obstacle78/geom" size="0.18184 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle79" pos="4.38135 45.5669 15" mocap="true">
      <geom name="obstacle79/geom" size="0.329188 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle80" pos="-7.60782 43.7189 15" mocap="true">
      <geom name="obstacle80/geom" size="0.168429 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle81" pos="2.69882 49.8108 15" mocap="true">
      <geom name="obstacle81/geom" size="0.188002 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle82" pos="-4.74772 26.9472 15" mocap="true">
      <geom name="obstacle82/geom" size="0.375277 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle83" pos="2.54948 38.8294 15" mocap="true">
      <geom name="obstacle83/geom" size="0.355448 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle84" pos="-12.8202 15.8946 15" mocap="true">
      <geom name="obstacle84/geom" size="0.214038 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle85" pos="-9.26669 63.7766 15" mocap="true">
      <geom name="obstacle85/geom" size="0.294993 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle86" pos="-1.43734 34.733 15" mocap="true">
      <geom name="obstacle86/geom" size="0.176869 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle87" pos="-12.5157 32.6372 15" mocap="true">
      <geom name="obstacle87/geom" size="0.331439 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle88" pos="13.3507 23.1285 15" mocap="true">
      <geom name="obstacle88/geom" size="0.198507 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle89" pos="9.66411 34.5647 15" mocap="true">
      <geom name="obstacle89/geom" size="0.363013 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle90" pos="-8.93496 61.8953 15" mocap="true">
      <geom name="obstacle90/geom" size="0.249188 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle91" pos="-14.853 31.146 15" mocap="true">
      <geom name="obstacle91/geom" size="0.173694 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle92" pos="2.59135 62.9205 15" mocap="true">
      <geom name="obstacle92/geom" size="0.193278 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle93" pos="14.4152 43.7278 15" mocap="true">
      <geom name="obstacle93/geom" size="0.329128 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle94" pos="3.94475 32.8182 15" mocap="true">
      <geom name="obstacle94/geom" size="0.372122 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle95" pos="-8.20499 53.8772 15" mocap="true">
      <geom name="obstacle95/geom" size="0.282071 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle96" pos="7.8146 20.4914 15" mocap="true">
      <geom name="obstacle96/geom" size="0.317976 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle97" pos="2.56439 51.6443 15" mocap="true">
      <geom name="obstacle97/geom" size="0.323496 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle98" pos="-1.11397 29.3384 15" mocap="true">
      <geom name="obstacle98/geom" size="0.280006 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle99" pos="14.1551 48.5575 15" mocap="true">
      <geom name="obstacle99/geom" size="0.198871 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle100" pos="-7.25177 22.8068 15" mocap="true">
      <geom name="obstacle100/geom" size="0.268986 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle101" pos="4.08851 54.4423 15" mocap="true">
      <geom name="obstacle101/geom" size="0.199556 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle102" pos="8.19794 56.0613 15" mocap="true">
      <geom name="obstacle102/geom" size="0.166856 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle103" pos="-6.17771 28.856 15" mocap="true">
      <geom name="obstacle103/geom" size="0.249584 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle104" pos="4.12263 48.7884 15" mocap="true">
      <geom name="obstacle104/geom" size="0.238837 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle105" pos="-3.38115 46.1951 15" mocap="true">
      <geom name="obstacle105/geom" size="0.28957 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle106" pos="-14.5879 36.6946 15" mocap="true">
      <geom name="obstacle106/geom" size="0.185751 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle107" pos="9.91894 27.9774 15" mocap="true">
      <geom name="obstacle107/geom" size="0.344008 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle108" pos="-9.02088 36.6132 15" mocap="true">
      <geom name="obstacle108/geom" size="0.188074 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle109" pos="-5.51985 40.4032 15" mocap="true">
      <geom name="obstacle109/geom" size="0.367108 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle110" pos="2.04552 46.4229 15" mocap="true">
      <geom name="obstacle110/geom" size="0.31834 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle111" pos="-9.90035 22.4908 15" mocap="true">
      <geom name="obstacle111/geom" size="0.373854 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle112" pos="-12.7068 41.7116 15" mocap="true">
      <geom name="obstacle112/geom" size="0.180476 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle113" pos="-8.31626 29.0914 15" mocap="true">
      <geom name="obstacle113/geom" size="0.238977 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle114" pos="-5.30839 61.3779 15" mocap="true">
      <geom name="obstacle114/geom" size="0.170935 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle115" pos="11.8642 37.9837 15" mocap="true">
      <geom name="obstacle115/geom" size="0.268154 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle116" pos="-0.446185 50.4351 15" mocap="true">
      <geom name="obstacle116/geom" size="0.33878 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle117" pos="6.63497 48.8302 15" mocap="true">
      <geom name="obstacle117/geom" size="0.151544 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle118" pos="5.07611 15.3299 15" mocap="true">
      <geom name="obstacle118/geom" size="0.17882 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle119" pos="6.25498 26.5461 15" mocap="true">
      <geom name="obstacle119/geom" size="0.244366 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle120" pos="-10.897 48.1842 15" mocap="true">
      <geom name="obstacle120/geom" size="0.257343 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle121" pos="-7.74291 51.604 15" mocap="true">
      <geom name="obstacle121/geom" size="0.196206 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle122" pos="-11.4868 27.3671 15" mocap="true">
      <geom name="obstacle122/geom" size="0.339117 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle123" pos="8.68634 24.3702 15" mocap="true">
      <geom name="obstacle123/geom" size="0.300416 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle124" pos="-3.69882 39.71 15" mocap="true">
      <geom name="obstacle124/geom" size="0.229055 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle125" pos="-12.8577 54.0653 15" mocap="true">
      <geom name="obstacle125/geom" size="0.392612 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle126" pos="13.8678 37.943 15" mocap="true">
      <geom name="obstacle126/geom" size="0.25498 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle127" pos="-14.084 18.3055 15" mocap="true">
      <geom name="obstacle127/geom" size="0.387534 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle128" pos="8.86098 31.5907 15" mocap="true">
      <geom name="obstacle128/geom" size="0.294105 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle129" pos="11.7109 40.5045 15" mocap="true">
      <geom name="obstacle129/geom" size="0.365103 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle130" pos="4.50592 28.7103 15" mocap="true">
      <geom name="obstacle130/geom" size="0.362964 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle131" pos="12.8853 24.9823 15" mocap="true">
      <geom name="obstacle131/geom" size="0.199706 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle132" pos="2.92037 57.9222 15" mocap="true">
      <geom name="obstacle132/geom" size="0.290397 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle133" pos="6.49824 60.6053 15" mocap="true">
      <geom name="obstacle133/geom" size="0.389084 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle134" pos="-9.78515 53.1086 15" mocap="true">
      <geom name="obstacle134/geom" size="0.246288 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle135" pos="-11.0159 40.8417 15" mocap="true">
      <geom name="obstacle135/geom" size="0.363624 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle136" pos="14.6301 35.7719 15" mocap="true">
      <geom name="obstacle136/geom" size="0.254908 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle137" pos="14.611 55.8695 15" mocap="true">
      <geom name="obstacle137/geom" size="0.158602 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle138" pos="8.17849 52.8681 15" mocap="true">
      <geom name="obstacle138/geom" size="0.211821 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle139" pos="-12.3092 60.6273 15" mocap="true">
      <geom name="obstacle139/geom" size="0.353604 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle140" pos="-11.6476 23.0604 15" mocap="true">
      <geom name="obstacle140/geom" size="0.153515 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle141" pos="-14.6427 61.4954 15" mocap="true">
      <geom name="obstacle141/geom" size="0.238419 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle142" pos="-6.88084 33.7821 15" mocap="true">
      <geom name="obstacle142/geom" size="0.209877 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle143" pos="4.73947 50.8302 15" mocap="true">
      <geom name="obstacle143/geom" size="0.170884 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle144" pos="14.859 57.9218 15" mocap="true">
      <geom name="obstacle144/geom" size="0.259767 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle145" pos="-9.18246 49.3957 15" mocap="true">
      <geom name="obstacle145/geom" size="0.305227 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle146" pos="2.2662 36.2309 15" mocap="true">
      <geom name="obstacle146/geom" size="0.37077 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle147" pos="-14.8854 48.2979 15" mocap="true">
      <geom name="obstacle147/geom" size="0.360946 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle148" pos="4.74759 35.5629 15" mocap="true">
      <geom name="obstacle148/geom" size="0.156122 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle149" pos="10.2727 43.8659 15" mocap="true">
      <geom name="obstacle149/geom" size="0.320571 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle150" pos="2.47507 53.491 15" mocap="true">
      <geom name="obstacle150/geom" size="0.268806 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle151" pos="-6.11521 36.447 15" mocap="true">
      <geom name="obstacle151/geom" size="0.377259 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle152" pos="3.87242 26.2582 15" mocap="true">
      <geom name="obstacle152/geom" size="0.384952 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle153" pos="10.6555 20.3421 15" mocap="true">
      <geom name="obstacle153/geom" size="0.356906 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle154" pos="-14.6098 56.3881 15" mocap="true">
      <geom name="obstacle154/geom" size="0.245002 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle155" pos="-5.7946 43.0404 15" mocap="true">
      <geom name="obstacle155/geom" size="0.214143 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle156" pos="-11.7066 29.8128 15" mocap="true">
      <geom name="obstacle156/geom" size="0.263649 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle157" pos="-14.3944 26.816 15" mocap="true">
      <geom name="obstacle157/geom" size="0.342296 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle158" pos="-1.28687 21.3086 15" mocap="true">
      <geom name="obstacle158/geom" size="0.364567 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle159" pos="-8.53616 57.4156 15" mocap="true">
      <geom name="obstacle159/geom" size="0.217044 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle160" pos="-0.951493 31.8426 15" mocap="true">
      <geom name="obstacle160/geom" size="0.364759 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle161" pos="9.73933 37.715 15" mocap="true">
      <geom name="obstacle161/geom" size="0.235238 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle162" pos="-10.605 17.6408 15" mocap="true">
      <geom name="obstacle162/geom" size="0.300456 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle163" pos="-0.922775 42.7375 15" mocap="true">
      <geom name="obstacle163/geom" size="0.357996 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle164" pos="-14.5994 45.1859 15" mocap="true">
      <geom name="obstacle164/geom" size="0.376671 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle165" pos="1.1773 15.4934 15" mocap="true">
      <geom name="obstacle165/geom" size="0.298548 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle166" pos="-12.5336 46.8189 15" mocap="true">
      <geom name="obstacle166/geom" size="0.302477 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle167" pos="-4.73775 56.2101 15" mocap="true">
      <geom name="obstacle167/geom" size="0.391623 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle168" pos="7.44543 17.5168 15" mocap="true">
      <geom name="obstacle168/geom" size="0.311588 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle169" pos="11.6999 31.7365 15" mocap="true">
      <geom name="obstacle169/geom" size="0.150479 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle170" pos="13.0728 18.0799 15" mocap="true">
      <geom name="obstacle170/geom" size="0.304143 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle171" pos="-3.77619 49.7633 15" mocap="true">
      <geom name="obstacle171/geom" size="0.226879 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle172" pos="1.37841 58.8839 15" mocap="true">
      <geom name="obstacle172/geom" size="0.209263 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle173" pos="-5.07295 32.3708 15" mocap="true">
      <geom name="obstacle173/geom" size="0.274509 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle174" pos="5.85276 36.9097 15" mocap="true">
      <geom name="obstacle174/geom" size="0.326455 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle175" pos="-5.28649 46.1597 15" mocap="true">
      <geom name="obstacle175/geom" size="0.358675 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle176" pos="-11.8346 44.6101 15" mocap="true">
      <geom name="obstacle176/geom" size="0.298653 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle177" pos="1.07976 48.638 15" mocap="true">
      <geom name="obstacle177/geom" size="0.339462 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle178" pos="0.505906 33.6489 15" mocap="true">
      <geom name="obstacle178/geom" size="0.150934 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="obstacle179" pos="-6.01 38.3806 15" mocap="true">
      <geom name="obstacle179/geom" size="0.29202 15" type="cylinder" contype="2" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="target" pos="0 80 4" mocap="true">
      <geom name="target/marker" size="0.5" contype="0" conaffinity="0" group="1" rgba="0.1 0.85 0.2 0.6"/>
    </body>
    <body name="swarm" pos="0 5 4" mocap="true">
      <camera name="chase" quat="0.707885 0.377588 -0.280937 -0.526688" pos="-11.0286 -3.30857 7.72228"/>
      <camera name="top" pos="0 0 13.864"/>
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
    <numeric name="drone6/airframe/c_T" size="1" data="3.13e-05"/>
    <numeric name="drone6/airframe/c_d" size="1" data="7.5e-07"/>
    <numeric name="drone6/airframe/J_tp" size="1" data="6e-05"/>
    <numeric name="drone6/airframe/arm_length" size="1" data="0.23"/>
    <numeric name="drone6/airframe/prop_radius" size="1" data="0.12"/>
    <numeric name="drone6/airframe/w_max" size="1" data="711.3"/>
    <numeric name="drone6/airframe/rotor_spin" size="4" data="-1 1 -1 1"/>
    <numeric name="drone6/airframe/collision_radius" size="1" data="0.35"/>
    <text name="mjswarm/mission"><![CDATA[{"apf":{"field":"improved"},"arena":{"lower":[-40.0,-15.0,0.0],"upper":[40.0,95.0,40.0]},"controller":{"type":"mpc"},"description":"A 7-drone hexagon at 1.5 m/s through 180 trunks, 0.120 per m^2, >= 1.2 m between surfaces (scripts: mjswarm.experiments.worlds.forest, seed 0), by the guided planner","drones":{"leader":0,"start":[[0.0,5.0,4.0],[-3.0,5.0,4.0],[-1.4999999999999993,7.598076211353316,4.0],[-1.5000000000000013,2.401923788646685,4.0],[1.5000000000000004,7.598076211353316,4.0],[1.5000000000000004,2.401923788646684,4.0],[3.0,5.0,4.0]]},"formation":{"shape":{"name":"hexagon","spacing":3.0}},"leader":{"path":"target","speed":1.5},"name":"forest_guided","obstacles":[{"half_height":15.0,"pos":[-6.90639858708389,17.048676196809733,15.0],"radius":0.3092404218303636,"shape":"cylinder"},{"half_height":15.0,"pos":[9.398107176008171,60.63777886388608,15.0],"radius":0.15413190888213227,"shape":"cylinder"},{"half_height":15.0,"pos":[6.884896829519953,42.181249573271145,15.0],"radius":0.30165894394179493,"shape":"cylinder"},{"half_height":15.0,"pos":[9.475606623645966,15.136925008507404,15.0],"radius":0.38376810594694205,"shape":"cylinder"},{"half_height":15.0,"pos":[-13.992432740836069,51.4827723214972,15.0],"radius":0.3643510691468923,"shape":"cylinder"},{"half_height":15.0,"pos":[10.895367670496597,42.07306101245459,15.0],"radius":0.19391390515063975,"shape":"cylinder"},{"half_height":15.0,"pos":[-2.319383364070246,16.415983557273147,15.0],"radius":0.2249279726343462,"shape":"cylinder"},{"half_height":15.0,"pos":[5.118732440808909,47.359475578712505,15.0],"radius":0.18107081912489098,"shape":"cylinder"},{"half_height":15.0,"pos":[-3.4896733721434963,64.86049678946054,15.0],"radius":0.3038462778703135,"shape":"cylinder"},{"half_height":15.0,"pos":[-3.332357280626887,21.75482525112056,15.0],"radius":0.32211168264273504,"shape":"cylinder"},{"half_height":15.0,"pos":[0.760629674271776,30.512093777947783,15.0],"radius":0.33037208504852045,"shape":"cylinder"},{"half_height":15.0,"pos":[11.684635030470009,61.70217579781249,15.0],"radius":0.27145883970794726,"shape":"cylinder"},{"half_height":15.0,"pos":[-4.862663234786002,34.58095002640806,15.0],"radius":0.29857500754992417,"shape":"cylinder"},{"half_height":15.0,"pos":[-8.185272193998609,46.15935723430212,15.0],"radius":0.3725685880011981,"shape":"cylinder"},{"half_height":15.0,"pos":[9.979324429601935,54.35491537443417,15.0],"radius":0.1710038358955962,"shape":"cylinder"},{"half_height":15.0,"pos":[11.294526924321115,17.928401740259716,15.0],"radius":0.20984236074823803,"shape":"cylinder"},{"half_height":15.0,"pos":[-10.491615993154827,37.516968332464344,15.0],"radius":0.2340292651364151,"shape":"cylinder"},{"half_height":15.0,"pos":[-9.04460866472234,19.537652280956095,15.0],"radius":0.251137959955382,"shape":"cylinder"},{"half_height":15.0,"pos":[-6.039116015432322,48.599743897817966,15.0],"radius":0.29508309649671266,"shape":"cylinder"},{"half_height":15.0,"pos":[13.263393315194936,33.255508412241426,15.0],"radius":0.19987886099205332,"shape":"cylinder"},{"half_height":15.0,"pos":[3.873244546191277,61.35772765339337,15.0],"radius":0.17637381989255738,"shape":"cylinder"},{"half_height":15.0,"pos":[13.637714810722116,39.99479068438235,15.0],"radius":0.260094288678946,"shape":"cylinder"},{"half_height":15.0,"pos":[3.6064035604613345,64.7548252617662,15.0],"radius":0.25630715621226885,"shape":"cylinder"},{"half_height":15.0,"pos":[-1.1986458207271173,52.88644226541457,15.0],"radius":0.3872359187344413,"shape":"cylinder"},{"half_height":15.0,"pos":[0.8793648059031121,54.289285035690376,15.0],"radius":0.27435567387190474,"shape":"cylinder"},{"half_height":15.0,"pos":[7.034507153661881,50.55714389948749,15.0],"radius":0.2536639623389177,"shape":"cylinder"},{"half_height":15.0,"pos":[-11.552021001572843,51.45075585381547,15.0],"radius":0.38301492165334455,"shape":"cylinder"},{"half_height":15.0,"pos":[14.037785697739391,15.735315248268464,15.0],"radius":0.38185598215614,"shape":"cylinder"},{"half_height":15.0,"pos":[14.435851201990328,62.860508980548175,15.0],"radius":0.36591002256139393,"shape":"cylinder"},{"half_height":15.0,"pos":[14.17886441468865,59.49677778602603,15.0],"radius":0.18719100305812447,"shape":"cylinder"},{"half_height":15.0,"pos":[-0.6003622857650353,26.618645981965194,15.0],"radius":0.3555934568857676,"shape":"cylinder"},{"half_height":15.0,"pos":[12.705904793504086,28.30651361461463,15.0],"radius":0.35047014467957693,"shape":"cylinder"},{"half_height":15.0,"pos":[-1.7174151307640546,61.55086579905775,15.0],"radius":0.28473360190554675,"shape":"cylinder"},{"half_height":15.0,"pos":[6.960185869696822,45.718662347449836,15.0],"radius":0.16012767779710865,"shape":"cylinder"},{"half_height":15.0,"pos":[6.57659318480221,15.799586476178598,15.0],"radius":0.15709134127838026,"shape":"cylinder"},{"half_height":15.0,"pos":[0.3827616978623425,61.45521103985031,15.0],"radius":0.339487750589107,"shape":"cylinder"},{"half_height":15.0,"pos":[-2.0910380415650014,63.30310403920351,15.0],"radius":0.2360774947010313,"shape":"cylinder"},{"half_height":15.0,"pos":[-7.234062204872033,27.08378570471725,15.0],"radius":0.29055796055711425,"shape":"cylinder"},{"half_height":15.0,"pos":[-8.223917147480268,21.227735291764176,15.0],"radius":0.3720295801647949,"shape":"cylinder"},{"half_height":15.0,"pos":[2.5836919443819824,42.70452510866339,15.0],"radius":0.2220826892518944,"shape":"cylinder"},{"half_height":15.0,"pos":[9.54362912912731,46.325323120987676,15.0],"radius":0.25322408567022314,"shape":"cylinder"},{"half_height":15.0,"pos":[-3.917867667249574,42.63057552606436,15.0],"radius":0.38976941067436055,"shape":"cylinder"},{"half_height":15.0,"pos":[10.448736248251798,22.27367690932659,15.0],"radius":0.2984810504032921,"shape":"cylinder"},{"half_height":15.0,"pos":[-2.538478878863261,56.49019926390514,15.0],"radius":0.35567657004537545,"shape":"cylinder"},{"half_height":15.0,"pos":[-4.048615267251881,18.931501858281994,15.0],"radius":0.15248864020182298,"shape":"cylinder"},{"half_height":15.0,"pos":[-11.195486932162567,58.238914770038704,15.0],"radius":0.3859503567355227,"shape":"cylinder"},{"half_height":15.0,"pos":[-3.576884750673317,36.488703058928834,15.0],"radius":0.1648660379000846,"shape":"cylinder"},{"half_height":15.0,"pos":[14.293869658081338,53.784559405091414,15.0],"radius":0.27221238670836606,"shape":"cylinder"},{"half_height":15.0,"pos":[-6.904896434975996,58.15601020946589,15.0],"radius":0.22721434067981525,"shape":"cylinder"},{"half_height":15.0,"pos":[-5.521693638968994,24.135618946328123,15.0],"radius":0.39872933704022945,"shape":"cylinder"},{"half_height":15.0,"pos":[9.370061943337621,48.39447027856756,15.0],"radius":0.37002453032601745,"shape":"cylinder"},{"half_height":15.0,"pos":[12.77143731643256,52.412425165087704,15.0],"radius":0.389603407944488,"shape":"cylinder"},{"half_height":15.0,"pos":[6.438556099642582,23.35264643911361,15.0],"radius":0.31751546232873396,"shape":"cylinder"},{"half_height":15.0,"pos":[12.307672986481641,43.070038377511146,15.0],"radius":0.248889318276219,"shape":"cylinder"},{"half_height":15.0,"pos":[-9.176106813276192,41.30111243089376,15.0],"radius":0.29458397873156816,"shape":"cylinder"},{"half_height":15.0,"pos":[-12.33193079261184,64.09713465633531,15.0],"radius":0.28085868184873,"shape":"cylinder"},{"half_height":15.0,"pos":[-14.807733520070695,53.63246006126943,15.0],"radius":0.2928489001139436,"shape":"cylinder"},{"half_height":15.0,"pos":[2.6961008496285146,30.984081814133248,15.0],"radius":0.3945664284600364,"shape":"cylinder"},{"half_height":15.0,"pos":[5.17579901750608,24.755369922840252,15.0],"radius":0.19687692893194622,"shape":"cylinder"},{"half_height":15.0,"pos":[-12.366963397215397,34.75458541789838,15.0],"radius":0.3314702159439442,"shape":"cylinder"},{"half_height":15.0,"pos":[12.459718803352978,21.370150452445316,15.0],"radius":0.3414792794347181,"shape":"cylinder"},{"half_height":15.0,"pos":[-0.10284918603441007,23.177170809824013,15.0],"radius":0.3085174948368608,"shape":"cylinder"},{"half_height":15.0,"pos":[-5.45947836462606,50.543993163297245,15.0],"radius":0.3184333594318184,"shape":"cylinder"},{"half_height":15.0,"pos":[2.362755099705076,24.861747364793427,15.0],"radius":0.17318636888084518,"shape":"cylinder"},{"half_height":15.0,"pos":[-0.33461891612220285,64.43476666839098,15.0],"radius":0.35203418795339203,"shape":"cylinder"},{"half_height":15.0,"pos":[-3.5455566010128354,31.277280805035222,15.0],"radius":0.35874705098960014,"shape":"cylinder"},{"half_height":15.0,"pos":[8.435715062291347,39.27675693897939,15.0],"radius":0.39850669280249607,"shape":"cylinder"},{"half_height":15.0,"pos":[8.899175482381636,26.266422093783255,15.0],"radius":0.23057168118495794,"shape":"cylinder"},{"half_height":15.0,"pos":[9.633092651839164,64.0914161435897,15.0],"radius":0.32594644231669945,"shape":"cylinder"},{"half_height":15.0,"pos":[-0.7155878409374079,58.18931205485425,15.0],"radius":0.3784594169182907,"shape":"cylinder"},{"half_height":15.0,"pos":[-6.182272320763271,53.38261349917368,15.0],"radius":0.3253921415154682,"shape":"cylinder"},{"half_height":15.0,"pos":[-0.7149911034901315,36.42698040714619,15.0],"radius":0.16843525334945147,"shape":"cylinder"},{"half_height":15.0,"pos":[2.58901060772353,21.134533008803672,15.0],"radius":0.25593436074261183,"shape":"cylinder"},{"half_height":15.0,"pos":[5.521513442250992,56.18906791963858,15.0],"radius":0.38344222748921064,"shape":"cylinder"},{"half_height":15.0,"pos":[2.4996014077042794,17.010911045230035,15.0],"radius":0.37420030806593996,"shape":"cylinder"},{"half_height":15.0,"pos":[2.070775627900744,56.29786110851996,15.0],"radius":0.3278717060294395,"shape":"cylinder"},{"half_height":15.0,"pos":[-9.869356799379776,34.58373997269514,15.0],"radius":0.23763870284197203,"shape":"cylinder"},{"half_height":15.0,"pos":[-1.823132044250805,44.419005471460736,15.0],"radius":0.3382624974664191,"shape":"cylinder"},{"half_height":15.0,"pos":[6.783705328019408,29.00412009332497,15.0],"radius":0.18183961798041776,"shape":"cylinder"},{"half_height":15.0,"pos":[4.381350706990645,45.566934213760064,15.0],"radius":0.32918767014093203,"shape":"cylinder"},{"half_height":15.0,"pos":[-7.607820928470733,43.718902404896596,15.0],"radius":0.16842910815613438,"shape":"cylinder"},{"half_height":15.0,"pos":[2.698817779485921,49.81075530517283,15.0],"radius":0.18800197563063425,"shape":"cylinder"},{"half_height":15.0,"pos":[-4.747720493815942,26.947185584564032,15.0],"radius":0.3752770233557091,"shape":"cylinder"},{"half_height":15.0,"pos":[2.54948040677035,38.82942108528852,15.0],"radius":0.35544800068255367,"shape":"cylinder"},{"half_height":15.0,"pos":[-12.820249540550371,15.894571044848764,15.0],"radius":0.21403750535697308,"shape":"cylinder"},{"half_height":15.0,"pos":[-9.266691796197755,63.77664892134102,15.0],"radius":0.2949925451410237,"shape":"cylinder"},{"half_height":15.0,"pos":[-1.4373363501867473,34.732989853548,15.0],"radius":0.1768693070965368,"shape":"cylinder"},{"half_height":15.0,"pos":[-12.51574272310516,32.637170784820256,15.0],"radius":0.33143942126296744,"shape":"cylinder"},{"half_height":15.0,"pos":[13.350739449138796,23.12848623766591,15.0],"radius":0.1985068637251983,"shape":"cylinder"},{"half_height":15.0,"pos":[9.664114771933203,34.5646878539054,15.0],"radius":0.3630130831156938,"shape":"cylinder"},{"half_height":15.0,"pos":[-8.934957180735461,61.89525543179946,15.0],"radius":0.2491879717883563,"shape":"cylinder"},{"half_height":15.0,"pos":[-14.853017550342733,31.146040183198917,15.0],"radius":0.17369416959029174,"shape":"cylinder"},{"half_height":15.0,"pos":[2.5913506439513334,62.920466758969596,15.0],"radius":0.19327840925511636,"shape":"cylinder"},{"half_height":15.0,"pos":[14.415239255354589,43.727832454451985,15.0],"radius":0.32912830864145176,"shape":"cylinder"},{"half_height":15.0,"pos":[3.9447455178484994,32.818227318828576,15.0],"radius":0.37212247172787505,"shape":"cylinder"},{"half_height":15.0,"pos":[-8.204988129529092,53.87720619408527,15.0],"radius":0.28207061001424827,"shape":"cylinder"},{"half_height":15.0,"pos":[7.814597959957503,20.491394303195445,15.0],"radius":0.3179757008694226,"shape":"cylinder"},{"half_height":15.0,"pos":[2.5643875728186565,51.64430384293576,15.0],"radius":0.32349613578662384,"shape":"cylinder"},{"half_height":15.0,"pos":[-1.1139657261218474,29.33844327242676,15.0],"radius":0.28000631430116196,"shape":"cylinder"},{"half_height":15.0,"pos":[14.155122498333363,48.5575390144698,15.0],"radius":0.19887062824414908,"shape":"cylinder"},{"half_height":15.0,"pos":[-7.251767997673894,22.80677406953462,15.0],"radius":0.2689862175250817,"shape":"cylinder"},{"half_height":15.0,"pos":[4.088509607983795,54.442257781741894,15.0],"radius":0.1995560077098706,"shape":"cylinder"},{"half_height":15.0,"pos":[8.197937941238045,56.06133030389612,15.0],"radius":0.1668559301210674,"shape":"cylinder"},{"half_height":15.0,"pos":[-6.177709194951467,28.856044471847888,15.0],"radius":0.24958388777455884,"shape":"cylinder"},{"half_height":15.0,"pos":[4.122629377145444,48.788372097373,15.0],"radius":0.23883729529317407,"shape":"cylinder"},{"half_height":15.0,"pos":[-3.381152548443781,46.195139096956716,15.0],"radius":0.28956973699375854,"shape":"cylinder"},{"half_height":15.0,"pos":[-14.587864241505642,36.69456121749657,15.0],"radius":0.18575052106607012,"shape":"cylinder"},{"half_height":15.0,"pos":[9.918943238152771,27.977445306938904,15.0],"radius":0.34400791311119516,"shape":"cylinder"},{"half_height":15.0,"pos":[-9.02088272679,36.6132482173133,15.0],"radius":0.18807374071220348,"shape":"cylinder"},{"half_height":15.0,"pos":[-5.519850427192775,40.4032098378145,15.0],"radius":0.3671077886043074,"shape":"cylinder"},{"half_height":15.0,"pos":[2.0455242570519587,46.42293989394542,15.0],"radius":0.31833990780628696,"shape":"cylinder"},{"half_height":15.0,"pos":[-9.900346455917617,22.490777293773103,15.0],"radius":0.3738541939079595,"shape":"cylinder"},{"half_height":15.0,"pos":[-12.706829372453491,41.71155118018703,15.0],"radius":0.18047555533382656,"shape":"cylinder"},{"half_height":15.0,"pos":[-8.316256934146436,29.09140531673629,15.0],"radius":0.23897655487932262,"shape":"cylinder"},{"half_height":15.0,"pos":[-5.3083892068254634,61.37794047329813,15.0],"radius":0.17093508097419474,"shape":"cylinder"},{"half_height":15.0,"pos":[11.864217214429441,37.98374766385125,15.0],"radius":0.2681543822083706,"shape":"cylinder"},{"half_height":15.0,"pos":[-0.44618472931078834,50.43511307161919,15.0],"radius":0.33877952664003175,"shape":"cylinder"},{"half_height":15.0,"pos":[6.634973583505261,48.830223162228975,15.0],"radius":0.15154420719606954,"shape":"cylinder"},{"half_height":15.0,"pos":[5.0761116714015415,15.32992618903524,15.0],"radius":0.1788197382696286,"shape":"cylinder"},{"half_height":15.0,"pos":[6.254984498601274,26.54610476891385,15.0],"radius":0.2443658578831085,"shape":"cylinder"},{"half_height":15.0,"pos":[-10.896981455468609,48.184186966448856,15.0],"radius":0.25734267332369065,"shape":"cylinder"},{"half_height":15.0,"pos":[-7.74291086558595,51.604004168494214,15.0],"radius":0.19620600361959956,"shape":"cylinder"},{"half_height":15.0,"pos":[-11.486807758452214,27.367061020242794,15.0],"radius":0.3391167775899028,"shape":"cylinder"},{"half_height":15.0,"pos":[8.686339408751461,24.370163646456053,15.0],"radius":0.300416026058064,"shape":"cylinder"},{"half_height":15.0,"pos":[-3.698818445979521,39.709960294101734,15.0],"radius":0.22905546691911668,"shape":"cylinder"},{"half_height":15.0,"pos":[-12.857742088395517,54.06526326141507,15.0],"radius":0.39261235168712677,"shape":"cylinder"},{"half_height":15.0,"pos":[13.867841847442627,37.94302844907915,15.0],"radius":0.2549797078006437,"shape":"cylinder"},{"half_height":15.0,"pos":[-14.084037852493335,18.305512928660974,15.0],"radius":0.38753375302807935,"shape":"cylinder"},{"half_height":15.0,"pos":[8.860984068162736,31.590695932925186,15.0],"radius":0.2941050453232621,"shape":"cylinder"},{"half_height":15.0,"pos":[11.710862348505387,40.504450374235184,15.0],"radius":0.3651030837197312,"shape":"cylinder"},{"half_height":15.0,"pos":[4.505922565058061,28.71034784766621,15.0],"radius":0.3629643434014034,"shape":"cylinder"},{"half_height":15.0,"pos":[12.885345411809666,24.982250669059372,15.0],"radius":0.1997064500913947,"shape":"cylinder"},{"half_height":15.0,"pos":[2.9203687073040925,57.92217136497558,15.0],"radius":0.2903966760187858,"shape":"cylinder"},{"half_height":15.0,"pos":[6.49823501196806,60.60526304920076,15.0],"radius":0.3890836648556547,"shape":"cylinder"},{"half_height":15.0,"pos":[-9.785154701291178,53.10858315301938,15.0],"radius":0.2462880810565681,"shape":"cylinder"},{"half_height":15.0,"pos":[-11.015861188071355,40.841746838201736,15.0],"radius":0.3636244259113868,"shape":"cylinder"},{"half_height":15.0,"pos":[14.630126089802182,35.77192916465674,15.0],"radius":0.25490826898698676,"shape":"cylinder"},{"half_height":15.0,"pos":[14.611000306798726,55.86950715389532,15.0],"radius":0.15860173391950613,"shape":"cylinder"},{"half_height":15.0,"pos":[8.178490511494875,52.8681006178561,15.0],"radius":0.2118211850970815,"shape":"cylinder"},{"half_height":15.0,"pos":[-12.309203333508403,60.62729537268274,15.0],"radius":0.3536035769999163,"shape":"cylinder"},{"half_height":15.0,"pos":[-11.647565540908673,23.060390855332585,15.0],"radius":0.15351477128722796,"shape":"cylinder"},{"half_height":15.0,"pos":[-14.642707849769465,61.495376183183915,15.0],"radius":0.23841942800485347,"shape":"cylinder"},{"half_height":15.0,"pos":[-6.8808434866482955,33.7821162852627,15.0],"radius":0.20987723886806534,"shape":"cylinder"},{"half_height":15.0,"pos":[4.739471827172299,50.83024603577382,15.0],"radius":0.17088435524740794,"shape":"cylinder"},{"half_height":15.0,"pos":[14.858994101635833,57.92176627770936,15.0],"radius":0.25976705262809097,"shape":"cylinder"},{"half_height":15.0,"pos":[-9.18246156395236,49.3957260694517,15.0],"radius":0.30522722460498786,"shape":"cylinder"},{"half_height":15.0,"pos":[2.2661952909071594,36.230884746731675,15.0],"radius":0.3707695003739994,"shape":"cylinder"},{"half_height":15.0,"pos":[-14.885373726025293,48.297870349410545,15.0],"radius":0.3609460873610067,"shape":"cylinder"},{"half_height":15.0,"pos":[4.747592348739321,35.562884724171404,15.0],"radius":0.15612211504949577,"shape":"cylinder"},{"half_height":15.0,"pos":[10.272721630210068,43.86592926224134,15.0],"radius":0.3205707232845036,"shape":"cylinder"},{"half_height":15.0,"pos":[2.4750675520557337,53.491015575040954,15.0],"radius":0.2688061560730059,"shape":"cylinder"},{"half_height":15.0,"pos":[-6.115206910968382,36.447002929289425,15.0],"radius":0.3772594591904979,"shape":"cylinder"},{"half_height":15.0,"pos":[3.8724236862453125,26.25815487273855,15.0],"radius":0.3849521595357769,"shape":"cylinder"},{"half_height":15.0,"pos":[10.655512808015033,20.34206883466508,15.0],"radius":0.3569060481820432,"shape":"cylinder"},{"half_height":15.0,"pos":[-14.609769798753442,56.388145991557266,15.0],"radius":0.24500197415831412,"shape":"cylinder"},{"half_height":15.0,"pos":[-5.794600726352257,43.04035266795171,15.0],"radius":0.21414317564510693,"shape":"cylinder"},{"half_height":15.0,"pos":[-11.706583891466789,29.812797751967146,15.0],"radius":0.2636487827301148,"shape":"cylinder"},{"half_height":15.0,"pos":[-14.39440640970842,26.816033177075553,15.0],"radius":0.3422956226286889,"shape":"cylinder"},{"half_height":15.0,"pos":[-1.2868698921354191,21.30860975428139,15.0],"radius":0.3645671258589943,"shape":"cylinder"},{"half_height":15.0,"pos":[-8.53615548535051,57.415640745383904,15.0],"radius":0.21704400519991485,"shape":"cylinder"},{"half_height":15.0,"pos":[-0.9514925485756045,31.84264478061967,15.0],"radius":0.3647589545553655,"shape":"cylinder"},{"half_height":15.0,"pos":[9.739326067019032,37.7149513769895,15.0],"radius":0.23523846622100772,"shape":"cylinder"},{"half_height":15.0,"pos":[-10.604995319379604,17.640836187189976,15.0],"radius":0.30045622005881917,"shape":"cylinder"},{"half_height":15.0,"pos":[-0.9227747083927245,42.73748502219114,15.0],"radius":0.3579955107922659,"shape":"cylinder"},{"half_height":15.0,"pos":[-14.599351540965358,45.18587349267101,15.0],"radius":0.3766714327828139,"shape":"cylinder"},{"half_height":15.0,"pos":[1.1772976111967601,15.493367985375775,15.0],"radius":0.2985475186311418,"shape":"cylinder"},{"half_height":15.0,"pos":[-12.53357522181524,46.81889377224709,15.0],"radius":0.3024768540559938,"shape":"cylinder"},{"half_height":15.0,"pos":[-4.73774868112859,56.210122041446475,15.0],"radius":0.39162316874962594,"shape":"cylinder"},{"half_height":15.0,"pos":[7.445433607258476,17.516814159777077,15.0],"radius":0.31158830601789356,"shape":"cylinder"},{"half_height":15.0,"pos":[11.699867404261472,31.73652792341472,15.0],"radius":0.15047933938194252,"shape":"cylinder"},{"half_height":15.0,"pos":[13.072823616850446,18.07992724486964,15.0],"radius":0.30414338843571065,"shape":"cylinder"},{"half_height":15.0,"pos":[-3.7761933618652535,49.76334575202939,15.0],"radius":0.2268791768042658,"shape":"cylinder"},{"half_height":15.0,"pos":[1.3784093141503035,58.88386288821383,15.0],"radius":0.20926301921855187,"shape":"cylinder"},{"half_height":15.0,"pos":[-5.072946058094521,32.37082133248711,15.0],"radius":0.27450920479900376,"shape":"cylinder"},{"half_height":15.0,"pos":[5.85275608665188,36.909703803115235,15.0],"radius":0.32645521510499065,"shape":"cylinder"},{"half_height":15.0,"pos":[-5.286493736416922,46.15968967852869,15.0],"radius":0.3586748232017371,"shape":"cylinder"},{"half_height":15.0,"pos":[-11.83462737603718,44.610114589999476,15.0],"radius":0.29865346266516835,"shape":"cylinder"},{"half_height":15.0,"pos":[1.0797587465007012,48.63802753078692,15.0],"radius":0.339461765818337,"shape":"cylinder"},{"half_height":15.0,"pos":[0.5059055306773192,33.648888821104315,15.0],"radius":0.15093368250659556,"shape":"cylinder"},{"half_height":15.0,"pos":[-6.010001695855214,38.38060282129999,15.0],"radius":0.29201959510708103,"shape":"cylinder"}],"planner":{"type":"guided"},"render":{"camera":"chase","fps":30,"height":480,"width":640},"seed":0,"target":{"pos":[0.0,80.0,4.0]},"timing":{"control_hz":100,"dt_physics":0.002,"duration":120.0}}]]></text>
    <text name="mjswarm/version" data="0.2.0"/>
  </custom>
</mujoco>
