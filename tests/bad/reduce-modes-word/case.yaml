name: plate
mesh: plate.msh
reduce:
  modes: three
