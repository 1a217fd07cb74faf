// scordelis.geo: Scordelis-Lo roof, quarter model (MacNeal & Harder 1985).
// Cylinder of radius R about the x axis, half-angle 40 deg from the vertical
// z, half length L/2 = 25 along x; N x N quadrilaterals.
DefineConstant[ R = 25, half_length = 25, N = 16 ];
phi = 40 * Pi / 180;
Point(1) = {0, 0, 0};
Point(2) = {0, 0, R};
Point(3) = {0, R * Sin(phi), R * Cos(phi)};
Circle(1) = {2, 1, 3};
Transfinite Curve{1} = N + 1;
out[] = Extrude {half_length, 0, 0} { Curve{1}; Layers{N}; Recombine; };
// out[0]: the arc at x = L/2, out[1]: the surface; the straight edges are
// found by their bounding boxes
e = 1e-6;
crown[] = Curve In BoundingBox{-e, -e, R - e, half_length + e, e, R + e};
free[] = Curve In BoundingBox{-e, R * Sin(phi) - e, R * Cos(phi) - e,
                              half_length + e, R * Sin(phi) + e, R * Cos(phi) + e};
Physical Surface("shell") = {out[1]};
Physical Curve("diaphragm") = {1};
Physical Curve("sym_x") = {out[0]};
Physical Curve("crown") = {crown[]};
Physical Curve("free_edge") = {free[]};
pA[] = Point In BoundingBox{half_length - 1e-6, R * Sin(phi) - 1e-6, R * Cos(phi) - 1e-6,
                            half_length + 1e-6, R * Sin(phi) + 1e-6, R * Cos(phi) + 1e-6};
Physical Point("A") = {pA[]};
