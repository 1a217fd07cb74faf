name: tiny
"desi\ngn": {T: 1.0e-3}
