# plate.yaml: a small cantilever plate (300 x 200 x 2 mm aluminium, clamped
# along x = 0) with one actuator patch and one sensor patch (50 x 25 x
# 0.2 mm, PZT-5A class data of VALIDATION.md), a shaker near the free
# corner and one measurement point at the tip.  The fast case for the tests
# of every stage (docs/fe.md).
name: plate
mesh: plate.geo
geometry: {Lx: 0.30, Ly: 0.20, lc: 0.02}
materials:
  aluminium: {type: isotropic, E: 70.0e9, nu: 0.33, rho: 2700,
              source: "handbook values for 6061-T6"}
  pzt5a:
    type: piezo
    s11E: 16.4e-12
    s12E: -5.74e-12
    d31: -171.0e-12
    eps33T: 1.5052e-8          # 1700 eps0
    rho: 7750
    source: "PZT-5A class data, VALIDATION.md"
sections:
  plate:
    group: shell
    layers: [{material: aluminium, thickness: 2.0e-3}]
    top: {direction: [0, 0, 1]}
patches:
  A1_1: {material: pzt5a, thickness: 0.2e-3, side: top, poling: outward}
  S1_1: {material: pzt5a, thickness: 0.2e-3, side: top, poling: outward}
channels:
  A1: {role: actuator, patches: [A1_1]}
  S1: {role: sensor, patches: [S1_1], output: voltage}
supports:
  root: {group: clamp, fix: [all]}
shaker: {point: shaker, direction: [0, 0, 1]}
measurements:
  P1: {direction: [0, 0, 1]}
reduce: {modes: 3, damping: 0.01}
# The later stages, so that the plate runs the whole pipeline in seconds
# (a fast case for tests): one tone at the first mode, 2 kHz sampling.
# Rv = 1e-2 V^2 (a slow estimator): with Rv = 1e-6 the loop is unstable
# against the truth model, whose static correction (the patch-to-patch
# feedthrough of the truncated modes) the design model leaves out
# (design.truth_check, docs/design.md 'Spillover').
design: {T: 5.0e-4, actuators: [A1], sensors: [S1], frequencies: [19.1],
         Q: identity, R: 10, Qw: 1.0, Rv: 1.0e-2}
codegen: {numeric: fixed, coef_bits: 32, state_bits: 32, prefix: plate}
hardware:
  adc: {range: [-10, 10], bits: 16, noise_rms: 1.0e-3}
  disturbance: {amplitude_max: 1.0}
sim:
  duration: 8
  control_on: 3
  excitation:
    - {sine: 19.1, amplitude: 0.1}
