mesh: plate.geo
design:
  R: 10
  frequencies: [1, 2]
