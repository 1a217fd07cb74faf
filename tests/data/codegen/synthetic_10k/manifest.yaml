piezoshell_manifest: 1
stage: design
case: synthetic_10000Hz
tool: {version: 0.1.0, build_id: codegen-make-design-py}
data:
  T: 0.0001
  frequencies: [9.573, 23.333, 31.439]
  internal_model: rotation
  actuators: [A2R]
  sensors: [S2L]
  inputs: {y1: "S2L [V]"}
  outputs: {u1: "A2R [V]"}
  nx_plant: 6
  nx_ctrl: 12
  partition: {estimator: [0, 6], internal_model: [6, 12]}
  tones: [{freq_hz: 9.573, theta: 0.0060148932945630184, output: 1, states: [6, 7]}, {freq_hz: 23.333, theta: 0.014660556277242128, output: 1, states: [8, 9]}, {freq_hz: 31.439, theta: 0.0197537062872419, output: 1, states: [10, 11]}]
  closed_loop_radius: 0.99967144636636596
