name: plate
reduce:
  modes: three
