name: tiny
mesh: plate.msh
codegen: {numeric: fixed, coef_bits: 32, state_bits: 32, prefix: ctrl}
