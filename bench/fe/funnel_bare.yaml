# funnel_bare.yaml (bench/fe): the funnel without patches, for the
# CalculiX peer run (ccx_funnel.sh).  From meshes/funnel/funnel.yaml: -- the flared inlet of an MRI tomograph with
# six actuator channels of four patches and six single-patch sensors
# (meshes/funnel/README.md: geometry, materials, sources).
name: funnel
mesh: funnel.geo
geometry:
  r_narrow: 0.33        # bore end, 0.66 m across
  r_wide: 0.55          # wide end, 1.1 m across
  length: 0.40
  flare: 0.0            # no lip at the wide end
  flare_length: 0.05
  pos1: 0.2             # the three meridional positions of the groups
  pos2: 0.5
  pos3: 0.8
  angle_R: 0            # right side at +x, left side at -x
  angle_L: 180
  n_mounts: 4           # four bolts at the narrow rim, 45 deg off the sides
  mount_pos: 0.0
  mount_phase: 45
  shaker_pos: 0.9
  shaker_angle: 90
  lc: 0.03
  lc_patch: 0.0125
materials:
  gfrp:
    type: isotropic
    E: 20.0e9
    nu: 0.3
    rho: 1900
    source: "glass-fibre/epoxy, quasi-isotropic woven laminate (README)"
sections:
  wall:
    group: shell
    layers: [{material: gfrp, thickness: 4.0e-3}]
    top: {axis: [0, 0, 1], axis_point: [0, 0, 0], side: outward}
supports:
  bolts: {group: mounts, fix: [all]}
shaker: {point: shaker, direction: [0, 1, 0]}
measurements:
  P1: {direction: [1, 0, 0]}
  P2: {direction: [0, 1, 0]}
  P3: {direction: [-1, 0, 0]}
  P4: {direction: [0, -1, 0]}
reduce: {modes: 6, damping: 0.01, truth_fmax: 60}
