# The paper's experiments on the synthetic stand-in model
# (tests/data/synthetic: 3 modes at the funnel's f1..f3, 20-mode truth),
# used by runtime/paper/paper.sh until the funnel case exists.  Each
# experiment overrides design.frequencies, design.sensors and
# sim.excitation (see paper.sh).  Q = I and R = 10 as in the paper.
name: synthetic
# no mesh behind the synthetic model: fe and reduce are not run (paper.sh
# copies tests/data/synthetic/reduce); the key is required by the case check
mesh: none.msh
design: {T: 1.0e-3, actuators: [A2R], sensors: [S2L],
         frequencies: [9.573, 23.333, 31.439], Q: identity, R: 10}
codegen: {numeric: fixed, coef_bits: 32, state_bits: 32, prefix: ctrl}
hardware:
  dac: {range: [-10, 10], bits: 16}
  amplifier: {gain: 20, limit: 200}
  adc: {range: [-10, 10], bits: 16, noise_rms: 1.0e-3}
  disturbance: {amplitude_max: 3.0}
sim:
  duration: 12
  control_on: 5
  excitation:
    - {sine: 9.573, amplitude: 1.0}
