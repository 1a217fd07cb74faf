piezoshell_manifest: 1
stage: design
case: synthetic_1000Hz
tool: {version: 0.1.0, build_id: codegen-make-design-py}
data:
  T: 0.001
  frequencies: [9.573]
  internal_model: rotation
  actuators: [A2R]
  sensors: [S2L]
  inputs: {y1: "S2L [V]"}
  outputs: {u1: "A2R [V]"}
  nx_plant: 6
  nx_ctrl: 8
  partition: {estimator: [0, 6], internal_model: [6, 8]}
  tones: [{freq_hz: 9.573, theta: 0.060148932945630181, output: 1, states: [6, 7]}]
  closed_loop_radius: 0.99853454914173445
