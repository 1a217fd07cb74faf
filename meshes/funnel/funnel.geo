// funnel.geo: the flared inlet of an MRI bore, a conical shell of revolution
// about the z axis with six actuator groups of four piezo patches and six
// sensor patches (meshes/funnel/README.md has the geometry and its sources).
//
// Parameters (fe passes the case's geometry section with -setnumber):
//   r_narrow, r_wide  radii of the narrow (z = 0) and wide (z = length)
//                     ends [m]; length [m] along the axis
//   flare, flare_length  an optional lip at the wide end: extra radius and
//                     axial length [m] (flare = 0: no lip)
//   patch_l, patch_w  patch size along the meridian and around [m]
//   gap               gap between the patches of a group [m]
//   pos1 pos2 pos3    meridional positions 1, 2, 3 of the groups (fraction
//                     of the cone's meridian from the narrow end)
//   angle_R angle_L   angular positions of the right and left sides [deg]
//   n_mounts, mount_pos, mount_phase  discrete mounts: n points at meridian
//                     fraction mount_pos (0: the narrow rim), the first at
//                     mount_phase [deg], equally spaced
//   mount_spread      uneven spacing [deg]: bolt k (0-based) moves by
//                     +mount_spread (k even) or -mount_spread (k odd), so
//                     four bolts form a rectangle instead of a square
//   mount_shift1..mount_shift4  a further shift of bolt 1..4 alone [deg]
//                     (bolt k at mount_phase + k 360 / n_mounts + spread
//                     + shift); both break the square pattern's symmetry
//   mount_width       0: each mount is one node; > 0 (with mount_pos = 0):
//                     each mount is an arc of the narrow rim of this length
//                     [m] (the bolt's footprint: a mount model that does not
//                     soften with mesh refinement)
//   mount_nodes       nodes on each mount arc (mount_width > 0), fixed
//                     whatever lc, so that springs given per node sum to
//                     the same mount stiffness on every mesh
//   lc_mount          element size at the ends of the mount arcs [m]
//                     (0: lc); fixed, the mesh near the mounts does not
//                     change when lc does
//   shaker_pos, shaker_angle  the shaker point (meridian fraction, deg)
//   lc, lc_patch      element size on the shell and on the patches [m]
//   recombination     gmsh's quad recombination (Mesh.RecombinationAlgorithm):
//                     1 blossom (gmsh's default, the case's meshes), 0
//                     simple: the blossom matching grows faster than the
//                     mesh (at lc = 0.0028, 1.1e6 DOF, more than 8 minutes
//                     against 12 s), so the large benchmark meshes use 0
SetFactory("OpenCASCADE");
DefineConstant[ r_narrow = 0.33, r_wide = 0.55, length = 0.40,
                flare = 0.0, flare_length = 0.05,
                patch_l = 0.05, patch_w = 0.025, gap = 0.005,
                pos1 = 0.2, pos2 = 0.5, pos3 = 0.8,
                angle_R = 0, angle_L = 180,
                n_mounts = 4, mount_pos = 0.0, mount_phase = 45,
                mount_spread = 0, mount_shift1 = 0, mount_shift2 = 0,
                mount_shift3 = 0, mount_shift4 = 0,
                mount_width = 0.0, mount_nodes = 3, lc_mount = 0,
                shaker_pos = 0.9, shaker_angle = 90,
                lc = 0.03, lc_patch = 0.0125, recombination = 1 ];
Geometry.Tolerance = 1e-9;
Lm = Sqrt((r_wide - r_narrow)^2 + length^2);   // meridian length [m]
dr = (r_wide - r_narrow) / Lm;                 // dr/ds
dz = length / Lm;                              // dz/ds

// the cone: the meridian in the xz plane revolved about z
Point(1) = {r_narrow, 0, 0};
Point(2) = {r_wide, 0, length};
Line(1) = {1, 2};
cone[] = Extrude {{0, 0, 1}, {0, 0, 0}, 2 * Pi} { Curve{1}; };
shells[] = {cone[1]};
If (flare > 0)
  p3 = newp;
  Point(p3) = {r_wide + flare, 0, length + flare_length};
  l2 = newl;
  Line(l2) = {2, p3};
  lip[] = Extrude {{0, 0, 1}, {0, 0, 0}, 2 * Pi} { Curve{l2}; };
  shells[] += {lip[1]};
EndIf

// one patch: meridian arc lengths [s0, s1], angles [t0, t0 + dt] (rad)
Macro MakePatch
  pt = newp;
  Point(pt) = {r_narrow + dr * s0, 0, dz * s0};
  pt2 = newp;
  Point(pt2) = {r_narrow + dr * s1, 0, dz * s1};
  ln = newl;
  Line(ln) = {pt, pt2};
  ex[] = Extrude {{0, 0, 1}, {0, 0, 0}, dt} { Curve{ln}; };
  Rotate {{0, 0, 1}, {0, 0, 0}, t0} { Surface{ex[1]}; }
  patch_surf[] += {ex[1]};
  bb[] = BoundingBox Surface{ex[1]};
  patch_bb[] += {bb[]};
Return

patch_surf[] = {}; patch_bb[] = {};
names_pos[] = {pos1, pos2, pos3};
For side In {0 : 1}
  th = (side == 0 ? angle_R : angle_L) * Pi / 180;
  For g In {0 : 2}
    sc = names_pos[g] * Lm;                     // group centre (arc length)
    // four actuator patches: 2 along the meridian x 2 around
    For row In {0 : 1}
      s0 = (row == 0) ? sc - gap / 2 - patch_l : sc + gap / 2;
      s1 = s0 + patch_l;
      rc = r_narrow + dr * (s0 + s1) / 2;      // patch centre radius
      dt = patch_w / rc;                        // 25 mm of arc at rc
      For col In {0 : 1}
        t0 = (col == 0) ? th - gap / 2 / rc - dt : th + gap / 2 / rc;
        Call MakePatch;
      EndFor
    EndFor
    // the sensor: beside the group, at its meridional centre
    s0 = sc - patch_l / 2; s1 = s0 + patch_l;
    rc = r_narrow + dr * sc;
    dt = patch_w / rc;
    t0 = th + gap / 2 / rc + patch_w / rc + gap / rc;
    Call MakePatch;
  EndFor
EndFor

// points: mounts, shaker, measurement points P1..P4 on the cone
// the bolt angles [rad]
shift[] = {mount_shift1, mount_shift2, mount_shift3, mount_shift4};
mang[] = {};
For k In {0 : n_mounts - 1}
  sh = (k < 4) ? shift[k] : 0;
  sp = (k % 2 == 0) ? mount_spread : -mount_spread;
  mang[] += {(mount_phase + k * 360 / n_mounts + sp + sh) * Pi / 180};
EndFor
pts[] = {};
If (mount_width <= 0)
  For k In {0 : n_mounts - 1}
    a = mang[k];
    s = mount_pos * Lm;
    Point(1000 + k) = {(r_narrow + dr * s) * Cos(a), (r_narrow + dr * s) * Sin(a), dz * s};
    pts[] += {1000 + k};
  EndFor
EndIf
// the ends of the rim arcs of wide mounts (one curve each)
If (mount_width > 0)
  For k In {0 : n_mounts - 1}
    a = mang[k];
    da = mount_width / 2 / r_narrow;
    Point(1050 + 2 * k) = {r_narrow * Cos(a - da), r_narrow * Sin(a - da), 0};
    Point(1051 + 2 * k) = {r_narrow * Cos(a + da), r_narrow * Sin(a + da), 0};
    pts[] += {1050 + 2 * k, 1051 + 2 * k};
  EndFor
EndIf
a = shaker_angle * Pi / 180; s = shaker_pos * Lm;
Point(1100) = {(r_narrow + dr * s) * Cos(a), (r_narrow + dr * s) * Sin(a), dz * s};
meas_pos[] = {0.95, 0.95, 0.95, 0.5};
meas_ang[] = {0, 90, 180, 270};
For k In {0 : 3}
  a = meas_ang[k] * Pi / 180; s = meas_pos[k] * Lm;
  Point(1200 + k) = {(r_narrow + dr * s) * Cos(a), (r_narrow + dr * s) * Sin(a), dz * s};
EndFor

all[] = BooleanFragments{ Surface{shells[]}; Delete; }{ Surface{patch_surf[]}; Point{pts[], 1100, 1200, 1201, 1202, 1203}; Delete; };

e = 1e-6;
For side In {0 : 1}
  For g In {0 : 2}
    For k In {0 : 4}
      i = (side * 3 + g) * 5 + k;
      s[] = Surface In BoundingBox{patch_bb[6*i] - e, patch_bb[6*i+1] - e, patch_bb[6*i+2] - e,
                                   patch_bb[6*i+3] + e, patch_bb[6*i+4] + e, patch_bb[6*i+5] + e};
      If (k < 4 && side == 0)
        Physical Surface(Sprintf("A%gR_%g", g + 1, k + 1)) = {s[]};
      EndIf
      If (k < 4 && side == 1)
        Physical Surface(Sprintf("A%gL_%g", g + 1, k + 1)) = {s[]};
      EndIf
      If (k == 4 && side == 0)
        Physical Surface(Sprintf("S%gR_1", g + 1)) = {s[]};
      EndIf
      If (k == 4 && side == 1)
        Physical Surface(Sprintf("S%gL_1", g + 1)) = {s[]};
      EndIf
      patch_all[] += {s[]};
    EndFor
  EndFor
EndFor
Physical Surface("shell") = Surface{:};
If (mount_width > 0)
  arcs[] = {};
  For k In {0 : n_mounts - 1}
    a = mang[k];
    da = mount_width / 2 / r_narrow;
    xs[] = {r_narrow * Cos(a - da), r_narrow * Cos(a), r_narrow * Cos(a + da)};
    ys[] = {r_narrow * Sin(a - da), r_narrow * Sin(a), r_narrow * Sin(a + da)};
    x0 = Min(Min(xs[0], xs[1]), xs[2]); x1 = Max(Max(xs[0], xs[1]), xs[2]);
    y0 = Min(Min(ys[0], ys[1]), ys[2]); y1 = Max(Max(ys[0], ys[1]), ys[2]);
    arcs[] += Curve In BoundingBox{x0 - 1e-5, y0 - 1e-5, -1e-5, x1 + 1e-5, y1 + 1e-5, 1e-5};
  EndFor
  Physical Curve("mounts") = {arcs[]};
  Transfinite Curve{arcs[]} = mount_nodes;
Else
  Physical Point("mounts") = {1000 : 1000 + n_mounts - 1};
EndIf
Physical Point("shaker") = {1100};
For k In {0 : 3}
  Physical Point(Sprintf("P%g", k + 1)) = {1200 + k};
EndFor

MeshSize{ PointsOf{ Surface{patch_all[]}; } } = lc_patch;
// lc_mount at the mount arcs, growing to lc over 0.1 m (a Threshold field,
// so that the size does not run along the whole rim)
If (mount_width > 0 && lc_mount > 0)
  Field[1] = Distance;
  Field[1].CurvesList = {arcs[]};
  Field[2] = Threshold;
  Field[2].InField = 1;
  Field[2].SizeMin = lc_mount;
  Field[2].SizeMax = lc;
  Field[2].DistMin = mount_width / 2;
  Field[2].DistMax = 0.1;
  Background Field = 2;
EndIf
Mesh.MeshSizeMax = lc;
Mesh.MeshSizeExtendFromBoundary = 1;
Mesh.RecombineAll = 1;
Mesh.RecombinationAlgorithm = recombination;
Mesh.Algorithm = 6;
