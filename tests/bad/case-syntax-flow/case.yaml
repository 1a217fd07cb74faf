name: tiny
design: {T: 1.0e-3, frequencies: [9.573, 23.3}
