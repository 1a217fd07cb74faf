name: plate
mesh: plate.msh
materials:
  alu: {type: isotropic, E: 70.0e9, nu: 0.33, rho: 2700}
sections:
  wall: {group: wall, layers: [{material: alu, thickness: 2.0e-3}]}
