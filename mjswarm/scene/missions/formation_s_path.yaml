# Formation flight on the paper's S-shaped path (Figs. 6-8): a leader and five followers
# keep their slots in the leader's yaw frame while the leader flies an S at 2 m/s. The
# slots turn with the leader, so on each bend the outer followers fly faster.
#
# Our choices (the paper gives no numbers): one S of 120 m along x with a 15 m amplitude,
# a V of five followers 5 m apart, flight altitude 10 m. The followers start 1-2 m off
# their slots to show the consensus law bringing them in.
name: formation_s_path
description: "Leader + five followers in a V on the paper's S-shaped path at 2 m/s"
seed: 0
timing: {duration: 75.0, dt_physics: 0.002, control_hz: 100}
arena: {lower: [-20, -40, 0], upper: [140, 40, 30]}
drones:
  leader: 0
  start: [[0, 0, 10], [-4.5, 3, 10], [-4, -4.5, 10], [-8, 7, 10], [-7.5, -6.5, 10], [-11, 0, 11]]
formation:
  offsets: [[0, 0, 0], [-4, 4, 0], [-4, -4, 0], [-8, 8, 0], [-8, -8, 0], [-10, 0, 0]]
leader:
  path: s_path
  speed: 2.0
  yaw: heading
  length: 120.0
  amplitude: 15.0
  wavelength: 120.0
# the paper's cascade has no speed governor (the default keeps apf.max_speed)
controller: {type: mpc, mpc: {max_speed: .inf}}
apf: {field: improved}
render: {camera: chase, fps: 30, width: 640, height: 480}
