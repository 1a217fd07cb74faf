design:
  ? [T, R]
  : 1
