name: tiny
sim:
  duration: 20
  control_on: 5
