name: tiny
mesh: plate.msh
design:
  T: fast
  actuators: [A2R]
  sensors: [S2L]
  frequencies: [9.573]
