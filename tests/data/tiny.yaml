# A small, fast mission for tests: three drones, one moving and one static obstacle.
name: tiny
description: "test fixture"
timing: {duration: 2.0, dt_physics: 0.002, control_hz: 100}
arena: {lower: [-20, -20, 0], upper: [20, 20, 20]}
drones:
  start: [[0, 0, 5], [-3, 0, 5], [0, -3, 5]]
formation:
  offsets: [[0, 0, 0], [-3, 0, 0], [0, -3, 0]]
leader: {path: target, speed: 2.0}
target: {pos: [8, 8, 5]}
obstacles:
  - {radius: 1.0, pos: [4, 4, 5], motion: {type: linear, velocity: [0.5, 0, 0]}}
  - {shape: box, half_size: [0.5, 0.5, 0.5], pos: [-6, 6, 5]}
controller: {type: baseline}
render: {width: 160, height: 120, fps: 10}
