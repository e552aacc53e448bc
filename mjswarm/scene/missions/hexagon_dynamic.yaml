# Mission 4 of Ghaderi et al. (2024): six quadrotors in the paper's irregular
# hexagon pass moving obstacles (Table 3) and the leader reaches a static target.
#
# Choices where the paper is silent (see docs/missions.md):
# - flight altitude 21 m, inside Table 3's obstacle band (20-22.5 m);
# - obstacle radius 2.0 m (spheres); Table 3's rows 4 and 5 are identical
#   (50, 16, 20): merged into one obstacle;
# - motion (the paper gives none): each obstacle swings along y, across the
#   swarm's north-east path, +-6 m with a 24 s period, phases staggered by
#   obstacle so that neighbours do not move as one wall.
name: hexagon_dynamic
description: "Mission 4: hexagon formation through moving obstacles to a static target (90, 70)"
seed: 0
timing: {duration: 60.0, dt_physics: 0.002, control_hz: 100}
arena: {lower: [0, -10, 0], upper: [150, 120, 40]}
drones:
  leader: 0
  start: [[40, 40, 21], [40, 20, 21], [30, 20, 21], [20, 30, 21], [30, 40, 21], [47, 30, 21]]
formation:
  expected_final: [[90, 70, 21], [90, 50, 21], [80, 50, 21], [70, 60, 21], [80, 70, 21], [97, 60, 21]]
leader: {path: target, speed: 2.0}
target: {pos: [90, 70, 21]}
obstacles:
  - {radius: 2.0, pos: [50, 5, 20],    motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 0}}
  - {radius: 2.0, pos: [50, 10, 20],   motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 90}}
  - {radius: 2.0, pos: [50, 15, 20],   motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 180}}
  - {radius: 2.0, pos: [50, 16, 20],   motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 270}}
  - {radius: 2.0, pos: [50, 50, 22.5], motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 45}}
  - {radius: 2.0, pos: [50, 55, 22.5], motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 135}}
  - {radius: 2.0, pos: [50, 60, 22.5], motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 225}}
  - {radius: 2.0, pos: [50, 65, 22.5], motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 315}}
  - {radius: 2.0, pos: [50, 70, 22.5], motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 0}}
  - {radius: 2.0, pos: [50, 75, 22.5], motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 90}}
  - {radius: 2.0, pos: [60, 40, 22.5], motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 180}}
  - {radius: 2.0, pos: [50, 20, 20],   motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 270}}
  - {radius: 2.0, pos: [60, 50, 22.5], motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 45}}
  - {radius: 2.0, pos: [60, 60, 22.5], motion: {type: periodic, amplitude: [0, 6, 0], period: 24, phase_deg: 135}}
# the paper's cascade has no speed governor (the default keeps apf.max_speed)
controller: {type: mpc, mpc: {max_speed: .inf}}
apf: {field: improved}
render: {camera: chase, fps: 30, width: 640, height: 480}
