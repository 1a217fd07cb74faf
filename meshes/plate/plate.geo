// plate.geo: a small cantilever plate with two piezo patches, the fast case
// for every later stage's tests (meshes/plate/plate.yaml).
// Parameters (override with gmsh -setnumber, which fe does from the case's
// geometry section): plate size Lx x Ly [m], patch size px x py, patch
// positions (lower-left corners), mesh size lc.
SetFactory("OpenCASCADE");
DefineConstant[ Lx = 0.30, Ly = 0.20, px = 0.05, py = 0.025,
                ax = 0.02, ay = 0.0875, sx = 0.02, sy = 0.0875,
                shx = 0.28, shy = 0.18, lc = 0.02 ];
Rectangle(1) = {0, 0, 0, Lx, Ly};
Rectangle(2) = {ax, ay, 0, px, py};          // actuator patch (top face)
Rectangle(3) = {sx + 0.1, sy, 0, px, py};    // sensor patch (top face)
Point(100) = {shx, shy, 0};                  // shaker
Point(101) = {Lx, Ly / 2, 0};                // measurement point P1 (tip)
f() = BooleanFragments{ Surface{1}; Delete; }{ Surface{2, 3}; Point{100, 101}; Delete; };
e = 1e-6;
act() = Surface In BoundingBox{ax - e, ay - e, -e, ax + px + e, ay + py + e, e};
sen() = Surface In BoundingBox{sx + 0.1 - e, sy - e, -e, sx + 0.1 + px + e, sy + py + e, e};
root() = Curve In BoundingBox{-e, -e, -e, e, Ly + e, e};
shk() = Point In BoundingBox{shx - e, shy - e, -e, shx + e, shy + e, e};
tip() = Point In BoundingBox{Lx - e, Ly / 2 - e, -e, Lx + e, Ly / 2 + e, e};
Physical Surface("shell") = Surface{:};
Physical Surface("A1_1") = {act()};
Physical Surface("S1_1") = {sen()};
Physical Curve("clamp") = {root()};
Physical Point("shaker") = {shk()};
Physical Point("P1") = {tip()};
Mesh.MeshSizeMax = lc;
Mesh.MeshSizeMin = lc / 4;
Mesh.RecombineAll = 1;
Mesh.Algorithm = 6;
