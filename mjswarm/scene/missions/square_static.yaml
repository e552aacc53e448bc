# Mission 1 of Ghaderi et al. (2024): four quadrotors in a square formation pass the
# static obstacles of Table 2 and the leader reaches the static target (7, 20).
#
# Choices where the paper is silent (see docs/missions.md): flight altitude 15 m, inside
# Table 2's obstacle band (12-25 m); obstacles are spheres of radius 2.0 m. The paper prints
# a follower start as (-10, 50); the square and mission 2 show it is (-10, -50).
name: square_static
description: "Mission 1: square formation through static obstacles to a static target (7, 20)"
seed: 0
timing: {duration: 60.0, dt_physics: 0.002, control_hz: 100}
arena: {lower: [-40, -60, 0], upper: [40, 45, 40]}
drones:
  leader: 0
  start: [[-3, -43, 15], [-10, -50, 15], [-3, -50, 15], [-10, -43, 15]]
formation:
  expected_final: [[7, 20, 15], [-3, 10, 15], [7, 10, 15], [-3, 20, 15]]
leader: {path: target, speed: 2.0}
target: {pos: [7, 20, 15]}
obstacles:
  - {radius: 2.0, pos: [-10, -40, 15]}
  - {radius: 2.0, pos: [-10, -35, 14]}
  - {radius: 2.0, pos: [-10, -30, 12]}
  - {radius: 2.0, pos: [-10, -20, 15]}
  - {radius: 2.0, pos: [-10, -10, 12]}
  - {radius: 2.0, pos: [-10, -5, 12]}
  - {radius: 2.0, pos: [-10, 0, 15]}
  - {radius: 2.0, pos: [-15, 0, 20]}
  - {radius: 2.0, pos: [-20, 0, 20]}
  - {radius: 2.0, pos: [-20, -5, 18]}
  - {radius: 2.0, pos: [0, -40, 25]}
  - {radius: 2.0, pos: [0, -35, 15]}
  - {radius: 2.0, pos: [0, -30, 15]}
  - {radius: 2.0, pos: [0, -20, 20]}
  - {radius: 2.0, pos: [0, -10, 20]}
  - {radius: 2.0, pos: [0, 0, 18]}
  - {radius: 2.0, pos: [5, 0, 18]}
  - {radius: 2.0, pos: [10, 0, 15]}
  - {radius: 2.0, pos: [15, 0, 15]}
  - {radius: 2.0, pos: [20, 0, 20]}
# the paper's cascade has no speed governor (the default keeps apf.max_speed)
controller: {type: mpc, mpc: {max_speed: .inf}}
apf: {field: improved}
render: {camera: chase, fps: 30, width: 640, height: 480}
