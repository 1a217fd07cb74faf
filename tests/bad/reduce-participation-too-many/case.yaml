name: plate
mesh: plate.msh
reduce:
  participation_modes: 100
