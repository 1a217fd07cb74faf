name: tiny
desing:
  T: 1.0e-3
