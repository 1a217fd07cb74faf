/* test_modeview.c: mode pictures (reduce/modeview.h) on a hand-made
 * mesh.vtu in fe's format: two quadrilaterals and a triangle on 7 nodes
 * with sparse tags.
 *
 * Oracles: the reader returns the numbers written (coordinates at %.17g
 * read back exactly); Phi mapped through a hand-made dofmap puts each
 * translation on its node and drops the rotations; the files written read
 * back with the same reader (our VTU is fe's grid plus arrays), hold the
 * values written (largest translation 1 in the per-mode files), and are the
 * same bytes when written twice; the collection names one file per mode.
 * Every fault of the mesh file and of the dofmap is refused with its line
 * or row; the allocation-failure loop covers the reader.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pz_test.h"
#include "core/stage.h"
#include "reduce/modeview.h"

/* 7 nodes, tags 10 20 ... 70; quads (0 1 4 3), (1 2 5 4), triangle (3 4 6) */
static const char *head =
    "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" "
    "version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n"
    "<Piece NumberOfPoints=\"7\" NumberOfCells=\"3\">\n<Points>\n"
    "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n"
    "0 0 0\n1 0 0\n2 0 0\n0 1 0\n1 1 0\n2 1 0.10000000000000001\n"
    "0.5 2 0\n</DataArray>\n</Points>\n<Cells>\n";
static const char *cells =
    "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n"
    "0 1 4 3 \n1 2 5 4 \n3 4 6 \n</DataArray>\n"
    "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n4\n8\n11\n"
    "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
    "\n9\n9\n5\n</DataArray>\n</Cells>\n";
static const char *tail =
    "<CellData Scalars=\"section\">\n<DataArray type=\"Int64\" Name=\"section\""
    " format=\"ascii\">\n0\n0\n1\n</DataArray>\n<DataArray type=\"Int64\""
    " Name=\"patch_top\" format=\"ascii\">\n-1\n0\n-1\n</DataArray>\n"
    "</CellData>\n<PointData Scalars=\"node_tag\">\n<DataArray type=\"Int64\""
    " Name=\"node_tag\" format=\"ascii\">\n10\n20\n30\n40\n50\n60\n70\n"
    "</DataArray>\n</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";

/* the test folder, cleared once (pz_test_tmpdir clears at every call) */
static const char *tmp(void)
{
    static char dir[512];
    if (dir[0] == '\0')
        snprintf(dir, sizeof dir, "%s", pz_test_tmpdir("modeview"));
    return dir;
}

static const char *write_mesh(const char *name, const char *h, const char *ce,
                              const char *t)
{
    static char path[1100];
    char *buf = malloc(strlen(h) + strlen(ce) + strlen(t) + 1);
    assert_non_null(buf);
    strcpy(buf, h);
    strcat(buf, ce);
    strcat(buf, t);
    snprintf(path, sizeof path, "%s/%s", tmp(), name);
    pz_test_write(path, buf);
    free(buf);
    return path;
}

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *b;
    long n;
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    b = malloc((size_t)n + 1);
    assert_non_null(b);
    *len = fread(b, 1, (size_t)n, f);
    b[*len] = '\0';
    fclose(f);
    return b;
}

static void test_read(void **state)
{
    pz_ctx *c = *state;
    rd_vtu_mesh *m = NULL;
    assert_int_equal(rd_vtu_mesh_read(c, write_mesh("mesh.vtu", head, cells,
                                                    tail), &m), PZ_OK);
    assert_int_equal(m->nnode, 7);
    assert_int_equal(m->ncell, 3);
    assert_true(m->xyz[3 * 5 + 2] == 0.1);               /* read exactly */
    assert_int_equal(m->ntag[6], 70);
    assert_int_equal((int)m->off[3], 11);
    assert_int_equal((int)m->conn[10], 6);
    assert_int_equal(m->type[2], 5);
    assert_int_equal(m->ncd, 2);
    assert_string_equal(m->cd_name[1], "patch_top");
    assert_int_equal((int)m->cd[1][1], 0);
    rd_vtu_mesh_free(c, &m);
    assert_null(m);
}

/* dofmap: every node has ux uy uz rx (tags 10..70), except node 30 (fixed
 * entirely); Phi(d, i) = 100 i + d (distinct values) */
static void make_dofs(pz_ctx *c, int r, pz_mat **dm, pz_mat **Phi)
{
    int d = 0;
    assert_int_equal(pz_mat_new(c, 24, 2, dm), PZ_OK);
    for (int p = 0; p < 7; p++) {
        if (p == 2) continue;
        for (int k = 1; k <= 4; k++, d++) {
            PZ_AT(*dm, d, 0) = 10.0 * (p + 1);
            PZ_AT(*dm, d, 1) = k;
        }
    }
    assert_int_equal(d, 24);
    assert_int_equal(pz_mat_new(c, 24, r, Phi), PZ_OK);
    for (int i = 0; i < r; i++)
        for (d = 0; d < 24; d++) PZ_AT(*Phi, d, i) = 100.0 * i + d;
}

static void test_map_and_write(void **state)
{
    pz_ctx *c = *state;
    rd_vtu_mesh *m = NULL, *back = NULL;
    pz_mat *dm = NULL, *Phi = NULL, *U = NULL;
    const double f[2] = {9.573, 23.333};
    const int num[2] = {1, 2};
    char dir[800], path[1200], *a, *b;
    size_t la, lb;
    int npng = -1;

    assert_int_equal(rd_vtu_mesh_read(c, write_mesh("mesh.vtu", head, cells,
                                                    tail), &m), PZ_OK);
    make_dofs(c, 2, &dm, &Phi);
    assert_int_equal(rd_modes_on_mesh(c, m, dm, "dofmap.mtx", Phi, &U), PZ_OK);
    assert_int_equal(U->m, 21);
    assert_int_equal(U->n, 2);
    /* node 40 (index 3) is the 3rd node in the dofmap: rows 8..11 */
    assert_true(PZ_AT(U, 9, 0) == 8.0 && PZ_AT(U, 10, 0) == 9.0 &&
                PZ_AT(U, 11, 1) == 110.0);
    /* node 30 fixed: zero */
    assert_true(PZ_AT(U, 6, 1) == 0.0 && PZ_AT(U, 8, 1) == 0.0);

    snprintf(dir, sizeof dir, "%s/out1", tmp());
    assert_int_equal(pz_mkdirs(c, dir), PZ_OK);
    assert_int_equal(rd_modes_view_write(c, dir, m, U, f, num, 0, &npng), PZ_OK);
    assert_int_equal(npng, 0);
    /* our files are fe's grid plus arrays: they read back */
    snprintf(path, sizeof path, "%s/modes.vtu", dir);
    assert_int_equal(rd_vtu_mesh_read(c, path, &back), PZ_OK);
    assert_int_equal(back->nnode, 7);
    assert_int_equal(back->ncd, 2);
    for (int k = 0; k < 21; k++) assert_true(back->xyz[k] == m->xyz[k]);
    rd_vtu_mesh_free(c, &back);
    a = slurp(path, &la);
    /* mode 2 at node 40 (index 3): 108 109 110 */
    assert_non_null(strstr(a, "Name=\"mode_2\" NumberOfComponents=\"3\""));
    assert_non_null(strstr(a, "\n108 109 110\n"));
    assert_non_null(strstr(a, "Name=\"freq_hz\" NumberOfTuples=\"2\""
                              " format=\"ascii\">\n9.5730000000000004\n"));
    free(a);
    /* per-mode file: the largest translation is 1 (node 70: 120 121 122) */
    snprintf(path, sizeof path, "%s/modes/mode_2.vtu", dir);
    assert_int_equal(rd_vtu_mesh_read(c, path, &back), PZ_OK);
    rd_vtu_mesh_free(c, &back);
    a = slurp(path, &la);
    {
        double s = 1.0 / sqrt(120.0 * 120 + 121.0 * 121 + 122.0 * 122);
        char want[128];
        snprintf(want, sizeof want, "\n%.9g %.9g %.9g\n", 120 * s, 121 * s,
                 122 * s);
        assert_non_null(strstr(a, want));
        assert_non_null(strstr(a, "Name=\"displacement\""));
    }
    free(a);
    snprintf(path, sizeof path, "%s/modes.pvd", dir);
    a = slurp(path, &la);
    assert_non_null(strstr(a, "type=\"Collection\""));
    assert_non_null(strstr(a, "timestep=\"1\" group=\"\" part=\"0\""
                              " file=\"modes/mode_1.vtu\""));
    assert_non_null(strstr(a, "file=\"modes/mode_2.vtu\""));
    free(a);

    /* the same bytes again */
    snprintf(dir, sizeof dir, "%s/out2", tmp());
    assert_int_equal(pz_mkdirs(c, dir), PZ_OK);
    assert_int_equal(rd_modes_view_write(c, dir, m, U, f, num, 0, NULL), PZ_OK);
    snprintf(path, sizeof path, "%s/out1/modes.vtu", tmp());
    a = slurp(path, &la);
    snprintf(path, sizeof path, "%s/modes.vtu", dir);
    b = slurp(path, &lb);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    free(a);
    free(b);

    /* the pictures' data: each of the 9 edges once (the quads share 1-4,
     * quad and triangle 3-4), sorted by point pair, as gnuplot vectors */
    snprintf(dir, sizeof dir, "%s/out3", tmp());
    assert_int_equal(pz_mkdirs(c, dir), PZ_OK);
    {
        int have_gp = system("command -v gnuplot > /dev/null 2>&1") == 0;
        int st = rd_modes_view_write(c, dir, m, U, f, num, 6, &npng);
        assert_int_equal(st, have_gp ? PZ_OK : PZ_WARNING);
        c->status = PZ_OK;
        assert_int_equal(npng, have_gp ? 2 : 0);
    }
    snprintf(path, sizeof path, "%s/modes/mesh.dat", dir);
    a = slurp(path, &la);
    {
        int lines = 0;
        for (size_t i = 0; i < la; i++) lines += a[i] == '\n';
        assert_int_equal(lines, 1 + 9);
    }
    /* first edge 0-1: from (0 0 0) by (1 0 0); last 4-6: (1 1 0) to (0.5 2 0) */
    assert_non_null(strstr(a, "\n0 0 0 1 0 0 0.0000\n"));
    {
        const char *last = "\n1 1 0 -0.5 1 0 0.0000\n";
        assert_true(la > strlen(last) &&
                    strcmp(a + la - strlen(last), last) == 0);
    }
    free(a);

    /* pictures, when gnuplot is here */
    if (system("command -v gnuplot > /dev/null 2>&1") == 0) {
        snprintf(path, sizeof path, "%s/mode_2.png", dir);
        a = slurp(path, &la);
        assert_true(la > 1000 && memcmp(a, "\x89PNG", 4) == 0);
        free(a);
        snprintf(path, sizeof path, "%s/modes/modes.gp", dir);
        a = slurp(path, &la);
        assert_non_null(strstr(a, "mode 2: 23.3330 Hz"));
        free(a);
    }
    pz_mat_free(c, &U);
    pz_mat_free(c, &dm);
    pz_mat_free(c, &Phi);
    rd_vtu_mesh_free(c, &m);
}

static void test_bad_mesh(void **state)
{
    pz_ctx *c = *state;
    rd_vtu_mesh *m = NULL;
    char h2[2048], c2[2048], t2[2048];
    const char *p;

    assert_status_msg(c, rd_vtu_mesh_read(c, write_mesh("b0.vtu", "<?xml?>\n",
                                                       "", ""), &m),
                      PZ_ERR_INPUT, "b0.vtu:1:|UnstructuredGrid");
    pz_ctx_clear(c);
    /* a point coordinate missing */
    snprintf(h2, sizeof h2, "%s", head);
    *strstr(h2, "0.5 2 0\n") = '\0';
    strcat(h2, "0.5 2\n</DataArray>\n</Points>\n<Cells>\n");
    assert_status_msg(c, rd_vtu_mesh_read(c, write_mesh("b1.vtu", h2, cells,
                                                       tail), &m),
                      PZ_ERR_INPUT, "b1.vtu:6:|Points|20 values, 21 expected");
    pz_ctx_clear(c);
    /* a NaN coordinate */
    snprintf(h2, sizeof h2, "%s", head);
    memcpy(strstr(h2, "0.5 2 0"), "nan", 3);
    assert_status_msg(c, rd_vtu_mesh_read(c, write_mesh("b2.vtu", h2, cells,
                                                       tail), &m),
                      PZ_ERR_INPUT, "b2.vtu:13:|not a finite number");
    pz_ctx_clear(c);
    /* binary data */
    snprintf(h2, sizeof h2, "%s", head);
    memcpy(strstr(h2, "format=\"ascii\""), "format=\"binar\"", 14);
    assert_status_msg(c, rd_vtu_mesh_read(c, write_mesh("b3.vtu", h2, cells,
                                                       tail), &m),
                      PZ_ERR_INPUT, "b3.vtu:6:|only format=\"ascii\"");
    pz_ctx_clear(c);
    /* a point index out of range */
    snprintf(c2, sizeof c2, "%s", cells);
    memcpy(strstr(c2, "3 4 6"), "3 4 7", 5);
    assert_status_msg(c, rd_vtu_mesh_read(c, write_mesh("b4.vtu", head, c2,
                                                       tail), &m),
                      PZ_ERR_INPUT, "b4.vtu:16:|index 7 out of range");
    pz_ctx_clear(c);
    /* offsets that decrease */
    snprintf(c2, sizeof c2, "%s", cells);
    memcpy(strstr(c2, "\n8\n"), "\n3\n", 3);
    assert_status_msg(c, rd_vtu_mesh_read(c, write_mesh("b5.vtu", head, c2,
                                                       tail), &m),
                      PZ_ERR_INPUT, "b5.vtu:16:|offsets must increase");
    pz_ctx_clear(c);
    /* no node_tag */
    snprintf(t2, sizeof t2, "%s", tail);
    memcpy(strstr(t2, "node_tag\" format"), "node_tax", 8);
    assert_status_msg(c, rd_vtu_mesh_read(c, write_mesh("b6.vtu", head, cells,
                                                       t2), &m),
                      PZ_ERR_INPUT, "b6.vtu:|no PointData node_tag array");
    pz_ctx_clear(c);
    /* a node tag that is not an integer */
    snprintf(t2, sizeof t2, "%s", tail);
    memcpy(strstr(t2, "\n60\n"), "\n6x\n", 4);
    assert_status_msg(c, rd_vtu_mesh_read(c, write_mesh("b7.vtu", head, cells,
                                                       t2), &m),
                      PZ_ERR_INPUT, "b7.vtu:|'6x|not an integer");
    pz_ctx_clear(c);
    /* a missing file */
    p = "/nonexistent/mesh.vtu";
    assert_true(rd_vtu_mesh_read(c, p, &m) < 0);
    assert_null(m);
    pz_ctx_clear(c);
}

static void test_bad_dofmap(void **state)
{
    pz_ctx *c = *state;
    rd_vtu_mesh *m = NULL;
    pz_mat *dm = NULL, *Phi = NULL, *U = NULL, *small = NULL;

    assert_int_equal(rd_vtu_mesh_read(c, write_mesh("mesh.vtu", head, cells,
                                                    tail), &m), PZ_OK);
    make_dofs(c, 1, &dm, &Phi);
    PZ_AT(dm, 5, 0) = 35;                      /* a tag the mesh lacks */
    assert_status_msg(c, rd_modes_on_mesh(c, m, dm, "fe/dofmap.mtx", Phi, &U),
                      PZ_ERR_INPUT, "fe/dofmap.mtx: row 6:|node tag 35|not in"
                      " the mesh");
    pz_ctx_clear(c);
    assert_null(U);
    PZ_AT(dm, 5, 0) = 20;
    PZ_AT(dm, 5, 1) = 7;                       /* component 7 */
    assert_status_msg(c, rd_modes_on_mesh(c, m, dm, "fe/dofmap.mtx", Phi, &U),
                      PZ_ERR_INPUT, "row 6: (20, 7)|component 1-6");
    pz_ctx_clear(c);
    PZ_AT(dm, 5, 1) = 1;                       /* node 20 ux twice */
    assert_status_msg(c, rd_modes_on_mesh(c, m, dm, "fe/dofmap.mtx", Phi, &U),
                      PZ_ERR_INPUT, "row 6: node 20 component 1 appears twice");
    pz_ctx_clear(c);
    assert_int_equal(pz_mat_new(c, 24, 1, &small), PZ_OK);
    assert_status_msg(c, rd_modes_on_mesh(c, m, small, "fe/dofmap.mtx", Phi, &U),
                      PZ_ERR_INPUT, "fe/dofmap.mtx is 24 x 1|n x 2");
    pz_ctx_clear(c);
    pz_mat_free(c, &small);
    pz_mat_free(c, &dm);
    pz_mat_free(c, &Phi);
    rd_vtu_mesh_free(c, &m);
}

/* the k-th allocation fails, k = 0, 1, ...: no leak, no crash (the dofmap
 * and Phi are made by the test's own allocator, outside the loop) */
static pz_mat *g_dm, *g_Phi;

static int read_once(pz_ctx *c, void *data)
{
    rd_vtu_mesh *m = NULL;
    pz_mat *U = NULL;
    int st = rd_vtu_mesh_read(c, (const char *)data, &m);
    if (st == PZ_OK) st = rd_modes_on_mesh(c, m, g_dm, "dofmap.mtx", g_Phi, &U);
    pz_mat_free(c, &U);
    rd_vtu_mesh_free(c, &m);
    return st;
}

static void test_alloc_failures(void **state)
{
    pz_ctx *c = *state;
    char path[1024];
    snprintf(path, sizeof path, "%s", write_mesh("mesh.vtu", head, cells, tail));
    make_dofs(c, 1, &g_dm, &g_Phi);
    assert_true(pz_test_alloc_loop(read_once, path) > 0);
    pz_mat_free(c, &g_dm);
    pz_mat_free(c, &g_Phi);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_read, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_map_and_write, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_bad_mesh, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_bad_dofmap, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_alloc_failures, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
