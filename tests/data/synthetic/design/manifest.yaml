piezoshell_manifest: 1
stage: design
case: synthetic
tool: {version: 0.1.0, build_id: synthetic-generate-py}
inputs:
  build_id: synthetic-generate-py
  sections: {}
  overrides: []
  files: {generate.py: "802e2af2b8411abb"}
  upstream: {reduce: "089492881ce28bdd"}
files:
  Ac.mtx: {xxh3: "e8085495fa8439a3", bytes: 2070}
  Bc.mtx: {xxh3: "dd33a66ba30de1db", bytes: 227}
  Bcu.mtx: {xxh3: "c8fe6a1b0fa0d868", bytes: 254}
  Cc.mtx: {xxh3: "91500e04a714211c", bytes: 341}
  Dc.mtx: {xxh3: "d028cfd07ca72718", bytes: 81}
  Eps.mtx: {xxh3: "6e1b79f03ab00ed2", bytes: 229}
  Gamma.mtx: {xxh3: "5f77687d90411cb6", bytes: 229}
  Gamma_a.mtx: {xxh3: "3207dd1ed6f8385a", bytes: 100}
  Gamma_d.mtx: {xxh3: "57cf6232215a8e01", bytes: 227}
  L.mtx: {xxh3: "1e744343488313f0", bytes: 359}
  Lest.mtx: {xxh3: "0fdfd85aabe1b6d6", bytes: 247}
  M.mtx: {xxh3: "48562fd1035514ae", bytes: 946}
  P.mtx: {xxh3: "8e3df77f00b77d7d", bytes: 2917}
  Phi.mtx: {xxh3: "3325bfc05fbdeb2e", bytes: 387}
  Phi_a.mtx: {xxh3: "fd375811141aab5f", bytes: 417}
  Phi_d.mtx: {xxh3: "b445b8bf3b347dc3", bytes: 861}
  analysis.yaml: {xxh3: "1bece3208eae85bb", bytes: 1277}
data:
  T: 0.001
  frequencies: [9.573, 23.333, 31.439]
  internal_model: rotation
  actuators: [A2R]
  sensors: [S2L]
  inputs: {y1: "S2L [V]"}
  outputs: {u1: "A2R [V]"}
  nx_plant: 6
  nx_ctrl: 12
  partition: {estimator: [0, 6], internal_model: [6, 12]}
  tones: [{freq_hz: 9.573, theta: 0.06014893294563018, output: 1, states: [6, 7]}, {freq_hz: 23.333, theta: 0.1466055627724213, output: 1, states: [8, 9]}, {freq_hz: 31.439, theta: 0.197537062872419, output: 1, states: [10, 11]}]
  lq: {Q: identity, R: 10.0, residual: 3.74789545849444e-12, cond: 4557893142.683961, spectral_radius: 0.9986557870225253}
  kalman: {Qw: 1.0, Rv: 1.0e-06, residual: 4.458736424358174e-12}
