#!/usr/bin/env python3
"""vtk_check.py REDUCE_DIR: read piezoshell-mpi's VTK output with VTK's own
readers (what ParaView uses: vtkXMLPUnstructuredGridReader on the .pvtu
masters, which reads the zlib-compressed appended pieces) and check it
against the program's Phi_m.petsc and dofmap.mtx (docs/mpi.md):

  - modes.pvtu: the pieces' cells add up to data.backend.nelem, the point
    data node_tag and mode_<k> for every mode of modes.pvd, and each
    mode_<k> value equals Phi_m.petsc's (bit for bit: both are the same
    doubles) at the row of (node tag, component) in dofmap.mtx, 0 at
    fixed DOFs;
  - modes.pvd: one DataSet per mode, file modes/mode_<k>.pvtu, whose
    "displacement" is mode_<k> scaled to a largest translation of 1.

Exit 0 when all hold, 1 with a message otherwise, 77 when the python
module vtk is absent (an optional tool: `pip install vtk`).
"""
import os
import re
import struct
import sys
import xml.etree.ElementTree as ET

try:
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    import numpy as np
except ImportError:
    print("vtk_check: python3 module vtk (or numpy) not available")
    sys.exit(77)


def fail(msg):
    print("vtk_check: " + msg)
    sys.exit(1)


def read_pvtu(path):
    r = vtk.vtkXMLPUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    if r.GetErrorCode() != 0:
        fail("%s: VTK reader error %d" % (path, r.GetErrorCode()))
    g = r.GetOutput()
    if g is None or g.GetNumberOfPoints() == 0:
        fail("%s: VTK read no points" % path)
    return g


def read_dofmap(path):
    rows = []
    with open(path) as f:
        lines = [l for l in f if not l.startswith("%")]
    m, n = map(int, lines[0].split())
    vals = [float(x) for l in lines[1:] for x in l.split()]
    if n != 2 or len(vals) != 2 * m:
        fail("%s: not n x 2" % path)
    tags = vals[:m]            # column-major (Matrix Market array)
    comps = vals[m:]
    return [(int(t), int(c)) for t, c in zip(tags, comps)]


def read_petsc(path, n):
    data = open(path, "rb").read()
    out, pos = [], 0
    while pos < len(data):
        cls, k = struct.unpack(">ii", data[pos:pos + 8])
        if cls != 1211214 or k != n:
            fail("%s: vector header %d %d" % (path, cls, k))
        out.append(np.frombuffer(data[pos + 8:pos + 8 + 8 * n], ">f8")
                   .astype("<f8"))
        pos += 8 + 8 * n
    return out


def main():
    d = sys.argv[1]
    dm = read_dofmap(os.path.join(d, "dofmap.mtx"))
    phi = read_petsc(os.path.join(d, "Phi_m.petsc"), len(dm))
    row = {(t, c): i for i, (t, c) in enumerate(dm)}
    pvd = ET.parse(os.path.join(d, "modes.pvd")).getroot()
    sets = pvd.findall("./Collection/DataSet")
    numbers = [int(s.get("timestep")) for s in sets]
    if len(sets) != len(phi):
        fail("modes.pvd: %d data sets, Phi_m.petsc %d vectors"
             % (len(sets), len(phi)))
    man = open(os.path.join(d, "manifest.yaml")).read()
    nelem = int(re.search(r"\bnelem: (\d+)", man).group(1))
    g = read_pvtu(os.path.join(d, "modes.pvtu"))
    if g.GetNumberOfCells() != nelem:
        fail("modes.pvtu: %d cells, the mesh %d" % (g.GetNumberOfCells(),
                                                    nelem))
    tag = vtk_to_numpy(g.GetPointData().GetArray("node_tag"))
    worst = 0
    for j, k in enumerate(numbers):
        a = g.GetPointData().GetArray("mode_%d" % k)
        if a is None:
            fail("modes.pvtu: no mode_%d" % k)
        u = vtk_to_numpy(a)
        want = np.array([[phi[j][row[(int(t), c)]] if (int(t), c) in row
                          else 0.0 for c in (1, 2, 3)] for t in tag])
        if not np.array_equal(u, want):
            fail("modes.pvtu mode_%d: differs from Phi_m.petsc by %.3g"
                 % (k, abs(u - want).max()))
        s = sets[j].get("file")
        h = read_pvtu(os.path.join(d, s))
        disp = vtk_to_numpy(h.GetPointData().GetArray("displacement"))
        htag = vtk_to_numpy(h.GetPointData().GetArray("node_tag"))
        wmap = {int(t): i for i, t in enumerate(tag)}
        ref = np.array([u[wmap[int(t)]] for t in htag])
        umax = np.sqrt((ref ** 2).sum(axis=1)).max()
        err = abs(disp - ref / umax).max()
        worst = max(worst, err)
        if err > 1e-14 or abs(np.sqrt((disp ** 2).sum(axis=1)).max() - 1) > 1e-12:
            fail("%s: displacement is not mode_%d scaled to 1 (%.3g)"
                 % (s, k, err))
    print("vtk_check: VTK %s read %s: %d points, %d cells, %d modes equal to "
          "Phi_m.petsc; displacement files within %.2g"
          % (vtk.vtkVersion.GetVTKVersion(), d, g.GetNumberOfPoints(),
             g.GetNumberOfCells(), len(numbers), worst))


main()
