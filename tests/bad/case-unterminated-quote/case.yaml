name: "tiny
design: {T: 1.0e-3}
