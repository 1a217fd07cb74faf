name: plate
reduce:
  modes: 0
