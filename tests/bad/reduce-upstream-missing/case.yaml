name: plate
reduce:
  modes: 3
