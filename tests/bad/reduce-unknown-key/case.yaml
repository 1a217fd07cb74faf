name: plate
mesh: plate.msh
reduce:
  mode: 3
