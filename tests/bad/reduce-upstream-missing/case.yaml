name: plate
mesh: plate.msh
reduce:
  modes: 3
