name: plate
reduce:
  mode: 3
