name: plate
reduce:
  fmax: -200
