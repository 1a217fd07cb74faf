mesh: plate.geo
desing:
  T: 1.0e-3
