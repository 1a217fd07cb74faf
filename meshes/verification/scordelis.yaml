# scordelis.yaml: Scordelis-Lo roof for `piezoshell static` (MacNeal &
# Harder 1985): vertical displacement at the midpoint of the free edge
# (point A) 0.3024 (deep-shell value; MacNeal-Harder quote 0.3086).
# Consistent, unit-free values as in the source.
name: scordelis
mesh: scordelis.geo
geometry: {N: 16}
materials:
  roof: {type: isotropic, E: 4.32e8, nu: 0.0, rho: 1.0}
sections:
  roof:
    group: shell
    layers: [{material: roof, thickness: 0.25}]
    top: {axis: [1, 0, 0], side: outward}
supports:
  diaphragm: {group: diaphragm, fix: [uy, uz]}
  symmetry_x: {group: sym_x, fix: [ux, ry, rz]}
  symmetry_crown: {group: crown, fix: [uy, rx, rz]}
static:
  loads: [{type: area, q: 90.0, direction: [0, 0, -1]}]
  report: [A]
