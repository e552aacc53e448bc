# Stress case of mission 2 (the paper's literal 15.3 m/s obstacle speed). Mission 2 of Ghaderi et al. (2024): four quadrotors in the 7 x 10 m "square" pass the
# obstacles of Table 2, now moving, and the leader reaches the static target (10, 30).
#
# The paper's obstacle velocity V = [-3t, 9t, 12t] read literally is 15.3 m/s, which leaves
# the arena in seconds. Decided reading: constant velocity along the unit vector of
# [-3, 9, 12] at 1.5 m/s, reflected at the arena's bounds and kept inside the flight band
# (z in 10-27 m, the obstacles' band 12-25 m widened by their radius). The literal speed is
# the stress case scenes/square_dynamic_fast.yaml. Flight altitude 15 m; spheres of 2.0 m.
name: square_dynamic_fast
description: "Mission 2 stress case, literal 15.3 m/s obstacles: square formation through moving obstacles to a static target (10, 30)"
seed: 0
timing: {duration: 60.0, dt_physics: 0.002, control_hz: 100}
arena: {lower: [-40, -60, 0], upper: [40, 45, 40]}
drones:
  leader: 0
  start: [[-3, -43, 15], [-10, -50, 15], [-3, -50, 15], [-10, -43, 15]]
formation:
  expected_final: [[10, 30, 15], [3, 20, 15], [10, 20, 15], [3, 30, 15]]
leader: {path: target, speed: 2.0}
target: {pos: [10, 30, 15]}
obstacles:
  - {radius: 2.0, pos: [-10, -40, 15], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [-10, -35, 14], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [-10, -30, 12], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [-10, -20, 15], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [-10, -10, 12], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [-10, -5, 12], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [-10, 0, 15], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [-15, 0, 20], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [-20, 0, 20], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [-20, -5, 18], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [0, -40, 25], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [0, -35, 15], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [0, -30, 15], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [0, -20, 20], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [0, -10, 20], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [0, 0, 18], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [5, 0, 18], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [10, 0, 15], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [15, 0, 15], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
  - {radius: 2.0, pos: [20, 0, 20], motion: {type: linear, velocity: [-3, 9, 12], speed: 15.3, lower: [-38, -58, 10], upper: [38, 43, 27]}}
# the paper's cascade has no speed governor (the default keeps apf.max_speed)
controller: {type: mpc, mpc: {max_speed: .inf}}
apf: {field: improved}
render: {camera: chase, fps: 30, width: 640, height: 480}
