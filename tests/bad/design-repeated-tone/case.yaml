name: tiny
mesh: plate.msh
design:
  T: 1.0e-3
  actuators: [A2R]
  sensors: [S2L]
  frequencies: [9.573, 23.333, 9.573]
