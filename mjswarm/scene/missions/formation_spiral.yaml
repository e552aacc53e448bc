# Formation flight on a climbing spiral: a leader and five followers in a hexagon keep
# their slots in the leader's yaw frame while the leader circles at 2 m/s, climbing
# 0.2 m/s. The slots turn with the leader: outer followers fly v_L + lambda psi'.
#
# Our choices: radius 25 m, hexagon of radius 5 m around a point 5 m behind the leader,
# start altitude 8 m. The followers start 1-1.5 m off their slots.
name: formation_spiral
description: "Leader + five followers in a hexagon on a climbing spiral at 2 m/s"
seed: 0
timing: {duration: 75.0, dt_physics: 0.002, control_hz: 100}
arena: {lower: [-40, -40, 0], upper: [40, 40, 40]}
drones:
  leader: 0
  start: [[25, 0, 8], [30, -1.5, 8], [30.5, -8.5, 8], [25.5, -11.5, 8], [19.5, -8, 8], [20, -1.5, 8]]
  start_yaw_deg: 90
formation:
  offsets: [[0, 0, 0], [-2.5, -4.33, 0], [-7.5, -4.33, 0], [-10, 0, 0], [-7.5, 4.33, 0], [-2.5, 4.33, 0]]
leader:
  path: spiral
  speed: 2.0
  yaw: heading
  radius: 25.0
  climb_rate: 0.2
  start_angle: 0.0
# the paper's cascade has no speed governor (the default keeps apf.max_speed)
controller: {type: mpc, mpc: {max_speed: .inf}}
apf: {field: improved}
render: {camera: chase, fps: 30, width: 640, height: 480}
