# A small, valid case for the core case-file tests (tests/core/test_case.c).
# Keys follow the test registry in test_case.c, not a real stage.
name: plate
description: "a plate: tests only"
mesh: plate.geo
materials:
  gfrp: {type: isotropic, E: 20.0e9, nu: 0.3, rho: 1900}
  steel:
    type: isotropic
    E: 210e9
    nu: 0.29
    rho: 7850
design:
  T: 1.0e-3
  R: 10
  frequencies: [9.573, 23.333, 31.439]
  actuators: [A2R]
  Q: identity
  enabled: yes
sim:
  duration: 20
  excitation:
    - {sine: 9.573, amplitude: 1.0}
    - sine: 23.333
codegen: {numeric: fixed, coef_bits: 32}
hardware:
  dac: {range: [-10, 10], bits: 16}
