a:
  &t T: 1
