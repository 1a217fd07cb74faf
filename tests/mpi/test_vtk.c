/* test_vtk.c: piezoshell-mpi's VTK output read by VTK itself (issue 8).
 *
 * The plate case (meshes/plate) on 2 ranks with --shapes; then
 * tests/mpi/vtk_check.py reads modes.pvtu and every modes/mode_<k>.pvtu
 * with VTK's vtkXMLPUnstructuredGridReader (ParaView's reader of these
 * files: the zlib-compressed appended pieces) and requires the mode
 * values to equal the program's Phi_m.petsc bit for bit (through
 * dofmap.mtx), the cells to add up to the mesh's, and each "displacement"
 * to be its mode scaled to a largest translation of 1 (1e-14).  The
 * python module vtk is a tool of the test set (Debian python3-vtk9 and
 * python3-numpy, which scripts/install-deps.sh --all installs for the
 * system's /usr/bin/python3; or `pip install vtk` for python3): the
 * first of python3 and /usr/bin/python3 that imports vtk and numpy runs
 * the check; with neither the test is skipped (exit 77), and test_reduce
 * decodes the same pieces with its own reader (mpi_compare.c) in every
 * build. */
#include <stdio.h>
#include <stdlib.h>

#include "pz_test.h"
#include "mpi_compare.h"

static char out[1 << 16];
static const char *py;              /* the interpreter that has vtk      */

static void test_vtk_reads(void **state)
{
    char dir[2048], cmd[8192];
    int rc;
    (void)state;
    snprintf(dir, sizeof dir, "%s", pz_test_tmpdir("mpi_vtk"));
    mpit_mpi(pz_test_src("meshes/plate/plate.yaml"), dir, 2, 1, "");
    snprintf(cmd, sizeof cmd, "%s %s %s/reduce", py,
             pz_test_src("tests/mpi/vtk_check.py"), dir);
    rc = mpit_run(cmd, out, sizeof out);
    print_message("%s", out);
    if (rc != 0) fail_msg("%s: exit %d\n%s", cmd, rc, out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_vtk_reads)};
    static const char *const cands[] = {"python3", "/usr/bin/python3"};
    for (size_t i = 0; i < sizeof cands / sizeof cands[0] && py == NULL; i++) {
        char probe[256];
        snprintf(probe, sizeof probe, "%s -c 'import vtk, numpy' > /dev/null"
                 " 2>&1", cands[i]);
        if (system(probe) == 0) py = cands[i];
    }
    if (py == NULL) {
        fprintf(stderr, "neither python3 nor /usr/bin/python3 has the modules"
                " vtk and numpy (Debian python3-vtk9 python3-numpy, or pip "
                "install vtk): skipped\n");
        return 77;
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}
