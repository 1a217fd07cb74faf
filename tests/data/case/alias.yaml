mesh: plate.geo
design:
  T: &t 1.0e-3
  R: *t
