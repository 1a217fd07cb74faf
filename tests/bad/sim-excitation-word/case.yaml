name: tiny
sim:
  duration: 20
  control_on: 5
  excitation: [{sine: fast, amplitude: 1.0}]
