// square.geo: test mesh for the Gmsh reader (tests/fe/test_mesh.c).
// Two 1 x 1 squares side by side: the left one quads, the right one
// triangles; groups: shell (both), patch (right), edge (x = 0), tip (2,1).
lc = 0.25;
Point(1) = {0, 0, 0, lc}; Point(2) = {1, 0, 0, lc}; Point(3) = {2, 0, 0, lc};
Point(4) = {2, 1, 0, lc}; Point(5) = {1, 1, 0, lc}; Point(6) = {0, 1, 0, lc};
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 5};
Line(5) = {5, 6}; Line(6) = {6, 1}; Line(7) = {2, 5};
Curve Loop(1) = {1, 7, 5, 6}; Plane Surface(1) = {1};
Curve Loop(2) = {2, 3, 4, -7}; Plane Surface(2) = {2};
Transfinite Curve{1, 7, 5, 6} = 5; Transfinite Surface{1}; Recombine Surface{1};
Physical Surface("shell") = {1, 2};
Physical Surface("patch") = {2};
Physical Curve("edge") = {6};
Physical Point("tip") = {4};
