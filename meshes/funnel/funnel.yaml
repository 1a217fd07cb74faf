# funnel.yaml: the default case -- the flared inlet of an MRI tomograph with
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
  shaker_angle: 67.5    # off both mirror planes (shaker: below)
  lc: 0.03
  lc_patch: 0.0125
materials:
  gfrp:
    type: isotropic
    # Calibrated (issue 4, item 9; fit A of docs/calibrate.md): E, the wall
    # thickness and the bolts' axial spring kz were fitted together by
    # `piezoshell calibrate` (reduce/src/calibrate.c, Levenberg-Marquardt)
    # to 9.573, 23.333, 31.439 Hz matched to modes 1, 2, 4, recalibrated
    # from the first fit A (10474089110.45922 Pa, 5.8649 mm, 1449437.44
    # N/m) with the shaker at 67.5 deg (the point moves, gmsh re-meshes;
    # 5 iterations, 21 evaluations, max relative error 3.4e-8); fitted.yaml:
    #   materials.gfrp.E = 10650848687.791925             (start 20e9)
    #   sections.wall.layers.0.thickness = 0.005817057382517043  (start 4e-3)
    #   supports.bolts.spring.2 = 1444161.8509999458 N/m  (kz per bolt)
    # -> 9.5730, 23.3330, 23.3924, 31.4390, 43.24 Hz.  10.7 GPa is the
    # range of chopped-strand-mat GFRP (README).
    E: 10650848687.791925
    nu: 0.3
    rho: 1900
    source: "glass-fibre/epoxy, quasi-isotropic woven laminate (README)"
  sonox_p53:
    type: piezo
    s11E: 16.4e-12
    s12E: -5.74e-12
    d31: -171.0e-12
    eps33T: 1.5052e-8   # 1700 eps0
    rho: 7750
    source: "Sonox P53 data sheet not at hand: PZT-5A class data of VALIDATION.md stand in"
sections:
  wall:
    group: shell
    layers: [{material: gfrp, thickness: 0.005817057382517043}]   # fit A
    top: {axis: [0, 0, 1], axis_point: [0, 0, 0], side: outward}
patches:
  A1R_1: {material: sonox_p53, thickness: 0.2e-3}
  A1R_2: {material: sonox_p53, thickness: 0.2e-3}
  A1R_3: {material: sonox_p53, thickness: 0.2e-3}
  A1R_4: {material: sonox_p53, thickness: 0.2e-3}
  A2R_1: {material: sonox_p53, thickness: 0.2e-3}
  A2R_2: {material: sonox_p53, thickness: 0.2e-3}
  A2R_3: {material: sonox_p53, thickness: 0.2e-3}
  A2R_4: {material: sonox_p53, thickness: 0.2e-3}
  A3R_1: {material: sonox_p53, thickness: 0.2e-3}
  A3R_2: {material: sonox_p53, thickness: 0.2e-3}
  A3R_3: {material: sonox_p53, thickness: 0.2e-3}
  A3R_4: {material: sonox_p53, thickness: 0.2e-3}
  A1L_1: {material: sonox_p53, thickness: 0.2e-3}
  A1L_2: {material: sonox_p53, thickness: 0.2e-3}
  A1L_3: {material: sonox_p53, thickness: 0.2e-3}
  A1L_4: {material: sonox_p53, thickness: 0.2e-3}
  A2L_1: {material: sonox_p53, thickness: 0.2e-3}
  A2L_2: {material: sonox_p53, thickness: 0.2e-3}
  A2L_3: {material: sonox_p53, thickness: 0.2e-3}
  A2L_4: {material: sonox_p53, thickness: 0.2e-3}
  A3L_1: {material: sonox_p53, thickness: 0.2e-3}
  A3L_2: {material: sonox_p53, thickness: 0.2e-3}
  A3L_3: {material: sonox_p53, thickness: 0.2e-3}
  A3L_4: {material: sonox_p53, thickness: 0.2e-3}
  S1R_1: {material: sonox_p53, thickness: 0.2e-3}
  S2R_1: {material: sonox_p53, thickness: 0.2e-3}
  S3R_1: {material: sonox_p53, thickness: 0.2e-3}
  S1L_1: {material: sonox_p53, thickness: 0.2e-3}
  S2L_1: {material: sonox_p53, thickness: 0.2e-3}
  S3L_1: {material: sonox_p53, thickness: 0.2e-3}
channels:
  A1R: {role: actuator, patches: [A1R_1, A1R_2, A1R_3, A1R_4]}
  A2R: {role: actuator, patches: [A2R_1, A2R_2, A2R_3, A2R_4]}
  A3R: {role: actuator, patches: [A3R_1, A3R_2, A3R_3, A3R_4]}
  A1L: {role: actuator, patches: [A1L_1, A1L_2, A1L_3, A1L_4]}
  A2L: {role: actuator, patches: [A2L_1, A2L_2, A2L_3, A2L_4]}
  A3L: {role: actuator, patches: [A3L_1, A3L_2, A3L_3, A3L_4]}
  S1R: {role: sensor, patches: [S1R_1], output: voltage}
  S2R: {role: sensor, patches: [S2R_1], output: voltage}
  S3R: {role: sensor, patches: [S3R_1], output: voltage}
  S1L: {role: sensor, patches: [S1L_1], output: voltage}
  S2L: {role: sensor, patches: [S2L_1], output: voltage}
  S3L: {role: sensor, patches: [S3L_1], output: voltage}
# The four bolts: held laterally and in rotation, compliant axially (kz per
# bolt node, fit A).  The funnel's axial mode on its mounts follows kz
# alone; the 9.6 Hz mode and the 23 Hz pair follow the wall (E, h).
supports:
  bolts: {group: mounts, fix: [ux, uy, rx, ry, rz],
          spring: [0, 0, 1444161.8509999458, 0, 0, 0]}
# The shaker: a radial force at shaker_pos 0.9, shaker_angle 67.5 deg
# (geometry), off both mirror planes of the rig.  On the y-z plane (90 deg,
# the first choice) it drove only modes even in x: of the n = 3 pair the
# member with its nodes at the patch columns, and the 31.4 Hz mode (sin 2t)
# not at all, so the three-sine experiment did not excite the design's
# third mode (README "Why no symmetric change can work").  An exciter is
# placed off symmetry planes and nodal lines so that it drives every mode
# of interest.  The angle was chosen by an OPEN-LOOP criterion: the angle
# (30-90 deg in 7.5-15 deg steps) that maximizes the weakest of the three
# shaker -> S2L gains at f1, f2, f3, each relative to its best angle
# (README table: 0.71, 1.00, 0.78 at 67.5 deg).  The closed-loop numbers
# (sim metrics) were not used to pick it; but trial closed-loop runs at 60
# and 75 deg had been made before the criterion was written down (README
# says which), so it was not chosen blind.  Fit A was recalibrated there
# (materials above).
shaker: {point: shaker, direction: [0.38268343236509, 0.92387953251129, 0]}
measurements:
  P1: {direction: [1, 0, 0]}
  P2: {direction: [0, 1, 0]}
  P3: {direction: [-1, 0, 0]}
  P4: {direction: [0, -1, 0]}
# FOUR modes below 35 Hz (fit A): 9.573, 23.333, 23.392 and 31.439 Hz.  The
# square four-bolt pattern keeps the 23 Hz pair degenerate (its partner at
# 23.39 Hz is mode 3), and nothing in funnel.geo breaks that symmetry, so
# the paper's three modes are modes 1, 2, 4 (issue 4: "the design uses the
# three the paper names").  The design model holds those three
# (mode_list); the truth model keeps every mode below truth_fmax, the
# partner included.
# Fit A's point bolts are not mesh-converged (f1 9.573 -> 9.272 Hz from lc
# 0.03 to 0.014): keep lc = 0.03.  README: the finite-mount fit E
# (mount_width, mount_nodes, lc_mount; 1.0% over the same meshes) and the
# symmetry-breaking tries (mount_spread, mount_shift1..4) that did not
# reach three modes below 35 Hz.
reduce: {mode_list: [1, 2, 4], participation_modes: 5, damping: 0.01, truth_fmax: 200}
# The paper's three-frequency design (Sec. 3): additional dynamics at f1, f2,
# f3 as one rotation block per tone (design order 6 + 6 = 12), Q = I(12x12),
# R = 10, actuator A2R with sensor S2L, sampled at 1 kHz (32x the highest
# tone; docs/design.md).  Qw: shaker force variance [N^2]; Rv: the sensor
# noise variance the estimator assumes [V^2].
# Rv = 1e-2, not the ADC's (1e-3 V)^2: with the estimator that fast, the
# loop spills over on the truth model (closed-loop spectral radius 1.0215
# at 94 Hz; 1.086 with the shaker at 90 deg; design.truth_check refuses
# it), since the order-12 design model leaves out the 23.392 Hz partner of
# the 23.333 Hz mode and everything above 31.4 Hz.  The slower estimator
# (Rv = 1e-2) gives truth radius 0.999776.  A richer design model
# (reduce.fmax: 50 instead of mode_list, order 16) was stable with Rv =
# 1e-6 with the shaker at 90 deg, but is not with the shaker at 67.5 deg
# (1.0643 at 157 Hz; with Rv = 1e-2: 0.999765); docs/design.md 'Spillover'.
design: {T: 1.0e-3, actuators: [A2R], sensors: [S2L],
         frequencies: [9.573, 23.333, 31.439], internal_model: rotation,
         Q: identity, R: 10, Qw: 1.0, Rv: 1.0e-2}
codegen: {numeric: fixed, coef_bits: 32, state_bits: 32, prefix: ctrl}
hardware:
  dac: {range: [-10, 10], bits: 16}
  amplifier: {gain: 20, limit: 200}        # patch V per DAC V; patch V limit
  sensor_conditioning: {gain: 1.0}
  adc: {range: [-10, 10], bits: 16, noise_rms: 1.0e-3}
  disturbance: {amplitude_max: 1.0}        # the shaker's bound [N]
# Control off for 5 s, then on (as the paper's Fig. 5); the sum of the three
# sines at the design frequencies (Fig. 7), 0.1 N each: the open-loop sensor
# signals then stay inside the +-10 V ADC range (at 1 N each they exceed it
# and the loop rightly goes to its safe state) and the control inside the
# 200 V patch limit.
sim:
  duration: 12
  control_on: 5
  excitation:
    - {sine: 9.573, amplitude: 0.1}
    - {sine: 23.333, amplitude: 0.1}
    - {sine: 31.439, amplitude: 0.1}
