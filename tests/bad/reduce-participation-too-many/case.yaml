name: plate
reduce:
  participation_modes: 100
