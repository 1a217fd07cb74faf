design:
  R: *weight
