# Mission 3 of Ghaderi et al. (2024): six quadrotors in the paper's irregular hexagon pass
# the static obstacles of Table 3 while the leader tracks a moving target.
#
# Choices where the paper is silent (see docs/missions.md): flight altitude 21 m, inside
# Table 3's band (20-22.5 m); spheres of radius 2.0 m; Table 3's rows 4 and 5 are identical
# (50, 16, 20) and are merged. The target moves at 1.0 m/s from (90, 65) to (130, 107): the
# text says it ends at (120, 107) but the leader is expected at (130, 107) with every
# follower slot placed around it, so the path ends at (130, 107).
name: hexagon_static
description: "Mission 3: hexagon formation through static obstacles, tracking a moving target"
seed: 0
timing: {duration: 100.0, dt_physics: 0.002, control_hz: 100}
arena: {lower: [0, 0, 0], upper: [160, 130, 40]}
drones:
  leader: 0
  start: [[40, 32, 21], [40, 15, 21], [30, 15, 21], [22, 22, 21], [30, 32, 21], [47, 22, 21]]
formation:
  expected_final: [[130, 107, 21], [130, 90, 21], [120, 90, 21], [112, 97, 21], [120, 107, 21], [140, 97, 21]]
leader: {path: target, speed: 2.0}
target: {pos: [90, 65, 21], motion: {type: waypoints, points: [[130, 107, 21]], speed: 1.0}}
obstacles:
  - {radius: 2.0, pos: [50, 5, 20]}
  - {radius: 2.0, pos: [50, 10, 20]}
  - {radius: 2.0, pos: [50, 15, 20]}
  - {radius: 2.0, pos: [50, 16, 20]}
  - {radius: 2.0, pos: [50, 50, 22.5]}
  - {radius: 2.0, pos: [50, 55, 22.5]}
  - {radius: 2.0, pos: [50, 60, 22.5]}
  - {radius: 2.0, pos: [50, 65, 22.5]}
  - {radius: 2.0, pos: [50, 70, 22.5]}
  - {radius: 2.0, pos: [50, 75, 22.5]}
  - {radius: 2.0, pos: [60, 40, 22.5]}
  - {radius: 2.0, pos: [50, 20, 20]}
  - {radius: 2.0, pos: [60, 50, 22.5]}
  - {radius: 2.0, pos: [60, 60, 22.5]}
# the paper's cascade has no speed governor (the default keeps apf.max_speed)
controller: {type: mpc, mpc: {max_speed: .inf}}
apf: {field: improved}
render: {camera: chase, fps: 30, width: 640, height: 480}
