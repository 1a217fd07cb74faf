name: plate
mesh: plate.msh
reduce:
  modes: 0
