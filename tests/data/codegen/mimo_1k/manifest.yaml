piezoshell_manifest: 1
stage: design
case: synthetic_1000Hz
tool: {version: 0.1.0, build_id: codegen-make-design-py}
data:
  T: 0.001
  frequencies: [9.573, 23.333, 31.439]
  internal_model: rotation
  actuators: [A2R, A1L]
  sensors: [S2L, S1L]
  inputs: {y1: "S2L [V]", y2: "S1L [V]"}
  outputs: {u1: "A2R [V]", u2: "A1L [V]"}
  nx_plant: 6
  nx_ctrl: 18
  partition: {estimator: [0, 6], internal_model: [6, 18]}
  tones: [{freq_hz: 9.573, theta: 0.060148932945630181, output: 1, states: [6, 7]}, {freq_hz: 23.333, theta: 0.14660556277242129, output: 1, states: [8, 9]}, {freq_hz: 31.439, theta: 0.19753706287241901, output: 1, states: [10, 11]}, {freq_hz: 9.573, theta: 0.060148932945630181, output: 2, states: [12, 13]}, {freq_hz: 23.333, theta: 0.14660556277242129, output: 2, states: [14, 15]}, {freq_hz: 31.439, theta: 0.19753706287241901, output: 2, states: [16, 17]}]
  closed_loop_radius: 0.99999058734342638
