design:
  R: !!float 10
