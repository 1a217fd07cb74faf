design:
  T: 1.0e-3
	R: 10
