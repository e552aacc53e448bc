# Step responses of the MPC cascade from hover (the paper's Figs. 4-5): one drone, 1 m
# steps in x, then y, then z, then a 30 degree yaw step, each held for 5 s. The roll and
# pitch steps of Fig. 4 act on the attitude loop alone: scripts/step_response.py runs them
# on this same scene (mjswarm.experiments.steps.attitude_step).
name: step_response
description: "One drone: 1 m steps in x, y, z and a 30 degree yaw step from hover"
seed: 0
timing: {duration: 21.0, dt_physics: 0.002, control_hz: 100}
arena: {lower: [-10, -10, 0], upper: [10, 10, 15]}
drones:
  start: [[0, 0, 5]]
formation:
  offsets: [[0, 0, 0]]
leader:
  path: steps
  steps: [[1, 1, 0, 0, 0], [6, 1, 1, 0, 0], [11, 1, 1, 1, 0], [16, 1, 1, 1, 30]]
# the paper's cascade has no speed governor (the default keeps apf.max_speed)
controller: {type: mpc, mpc: {max_speed: .inf}}
apf: {field: off}
render: {camera: chase, fps: 30, width: 640, height: 480}
