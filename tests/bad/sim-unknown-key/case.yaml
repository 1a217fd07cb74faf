name: tiny
sim:
  duraton: 20
  control_on: 5
