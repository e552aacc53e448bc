<mujoco model="square_dynamic_fast">
  <compiler angle="radian"/>

  <statistic extent="137.931" center="0 -7.5 20"/>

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
  </default>

  <asset>
    <texture type="skybox" colorspace="auto" name="sky" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.95 0.97 1" width="256" height="1536"/>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" rgb1="0.32 0.36 0.3" rgb2="0.4 0.44 0.37" width="256" height="256"/>
    <material name="floor" texture="grid" texuniform="true"/>
  </asset>

  <worldbody>
    <geom name="floor" size="102.5 102.5 1" pos="0 -7.5 0" type="plane" contype="2" material="floor"/>
    <camera name="overview" pos="0 -7.5 145.758"/>
    <light name="sun" castshadow="false" pos="0 -7.5 100" dir="0.282216 0.188144 -0.940721" type="directional"/>
    <frame pos="-3 -43 15">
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
    <frame pos="-10 -50 15">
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
    <frame pos="-3 -50 15">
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
    <frame pos="-10 -43 15">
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
    <body name="obstacle0" pos="-10 -40 15" mocap="true">
      <geom name="obstacle0/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle1" pos="-10 -35 14" mocap="true">
      <geom name="obstacle1/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle2" pos="-10 -30 12" mocap="true">
      <geom name="obstacle2/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle3" pos="-10 -20 15" mocap="true">
      <geom name="obstacle3/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle4" pos="-10 -10 12" mocap="true">
      <geom name="obstacle4/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle5" pos="-10 -5 12" mocap="true">
      <geom name="obstacle5/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle6" pos="-10 0 15" mocap="true">
      <geom name="obstacle6/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle7" pos="-15 0 20" mocap="true">
      <geom name="obstacle7/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle8" pos="-20 0 20" mocap="true">
      <geom name="obstacle8/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle9" pos="-20 -5 18" mocap="true">
      <geom name="obstacle9/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle10" pos="0 -40 25" mocap="true">
      <geom name="obstacle10/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle11" pos="0 -35 15" mocap="true">
      <geom name="obstacle11/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle12" pos="0 -30 15" mocap="true">
      <geom name="obstacle12/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle13" pos="0 -20 20" mocap="true">
      <geom name="obstacle13/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle14" pos="0 -10 20" mocap="true">
      <geom name="obstacle14/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle15" pos="0 0 18" mocap="true">
      <geom name="obstacle15/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle16" pos="5 0 18" mocap="true">
      <geom name="obstacle16/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle17" pos="10 0 15" mocap="true">
      <geom name="obstacle17/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle18" pos="15 0 15" mocap="true">
      <geom name="obstacle18/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="obstacle19" pos="20 0 20" mocap="true">
      <geom name="obstacle19/geom" size="2" contype="2" rgba="0.85 0.45 0.2 1"/>
    </body>
    <body name="target" pos="10 30 15" mocap="true">
      <geom name="target/marker" size="0.5" contype="0" conaffinity="0" group="1" rgba="0.1 0.85 0.2 0.6"/>
    </body>
    <body name="swarm" pos="-6.5 -46.5 15" mocap="true">
      <camera name="chase" quat="0.707885 0.377588 -0.280937 -0.526688" pos="-19.9682 -5.99045 13.9819"/>
      <camera name="top" pos="0 0 25.1019"/>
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
    <text name="mjswarm/mission"><![CDATA[{"apf":{"field":"improved"},"arena":{"lower":[-40,-60,0],"upper":[40,45,40]},"controller":{"mpc":{"max_speed":Infinity},"type":"mpc"},"description":"Mission 2 stress case, literal 15.3 m/s obstacles: square formation through moving obstacles to a static target (10, 30)","drones":{"leader":0,"start":[[-3,-43,15],[-10,-50,15],[-3,-50,15],[-10,-43,15]]},"formation":{"expected_final":[[10,30,15],[3,20,15],[10,20,15],[3,30,15]]},"leader":{"path":"target","speed":2.0},"name":"square_dynamic_fast","obstacles":[{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[-10,-40,15],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[-10,-35,14],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[-10,-30,12],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[-10,-20,15],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[-10,-10,12],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[-10,-5,12],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[-10,0,15],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[-15,0,20],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[-20,0,20],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[-20,-5,18],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[0,-40,25],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[0,-35,15],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[0,-30,15],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[0,-20,20],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[0,-10,20],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[0,0,18],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[5,0,18],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[10,0,15],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[15,0,15],"radius":2.0},{"motion":{"lower":[-38,-58,10],"speed":15.3,"type":"linear","upper":[38,43,27],"velocity":[-3,9,12]},"pos":[20,0,20],"radius":2.0}],"render":{"camera":"chase","fps":30,"height":480,"width":640},"seed":0,"target":{"pos":[10,30,15]},"timing":{"control_hz":100,"dt_physics":0.002,"duration":60.0}}]]></text>
    <text name="mjswarm/version" data="0.2.0"/>
  </custom>
</mujoco>
