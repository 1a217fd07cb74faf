name: plate
mesh: plate.msh
reduce:
  fmax: -200
