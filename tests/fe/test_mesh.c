/* test_mesh.c: the Gmsh reader (fe/src/mesh.c).
 *
 * Oracles: the same geometry meshed by gmsh in MSH 4.1, 2.2 and 4.1 binary
 * must give the same nodes, elements and groups; hand-written files with known contents;
 * every malformed input refused with PZ_ERR_INPUT and a message naming the
 * line and the item (Gmsh reference manual, "MSH file format").
 */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fe/mesh.h"

static int have_gmsh(void)
{
    return system("gmsh --version >/dev/null 2>&1") == 0;
}

/* Mesh tests/fe/data/square.geo with gmsh into dir/name in format fmt. */
static const char *gen_square(const char *dir, const char *fmt)
{
    static char out[4096];
    char cmd[9000];
    int bin = strcmp(fmt, "msh41bin") == 0;
    snprintf(out, sizeof(out), "%s/square_%s.msh", dir, fmt);
    snprintf(cmd, sizeof(cmd), "gmsh -2 '%s' -format %s %s -o '%s' "
             ">/dev/null 2>&1", pz_test_src("tests/fe/data/square.geo"),
             bin ? "msh41" : fmt, bin ? "-bin" : "", out);
    if (system(cmd) != 0) fail_msg("gmsh failed: %s", cmd);
    return out;
}

static int count_type(const fe_mesh *m, int type)
{
    int k, n = 0;
    for (k = 0; k < m->nelem; k++) n += m->etype[k] == type;
    return n;
}

static void check_square(const fe_mesh *m)
{
    const fe_group *shell = fe_mesh_group(m, "shell");
    const fe_group *patch = fe_mesh_group(m, "patch");
    const fe_group *edge = fe_mesh_group(m, "edge");
    const fe_group *tip = fe_mesh_group(m, "tip");
    int k;
    assert_non_null(shell);
    assert_non_null(patch);
    assert_non_null(edge);
    assert_non_null(tip);
    assert_int_equal(shell->dim, 2);
    assert_int_equal(edge->dim, 1);
    assert_int_equal(tip->dim, 0);
    /* left square: 4 x 4 transfinite quads */
    assert_int_equal(count_type(m, FE_QUAD4), 16);
    assert_true(count_type(m, FE_TRI3) > 0);
    assert_int_equal(shell->nelem, 16 + count_type(m, FE_TRI3));
    assert_int_equal(patch->nelem, count_type(m, FE_TRI3));
    /* edge x = 0: 4 segments, 5 nodes, all at x = 0 (nodes from the
     * elements' connectivity, not from the entity's node block) */
    assert_int_equal(edge->nelem, 4);
    assert_int_equal(edge->nnode, 5);
    for (k = 0; k < edge->nnode; k++)
        assert_close(m->xyz[3 * edge->node[k]], 0.0, 0, 1e-14);
    assert_int_equal(tip->nnode, 1);
    assert_close(m->xyz[3 * tip->node[0]], 2.0, 0, 1e-14);
    assert_close(m->xyz[3 * tip->node[0] + 1], 1.0, 0, 1e-14);
    /* the patch's nodes all have x >= 1 */
    for (k = 0; k < patch->nnode; k++)
        assert_true(m->xyz[3 * patch->node[k]] > 1.0 - 1e-12);
}

static void test_gmsh_41_and_22(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    fe_mesh *a = NULL, *b = NULL, *d = NULL;
    const char *dir;
    char p41[4096], p22[4096], pbin[4096];
    int k;
    if (!have_gmsh()) skip();
    dir = pz_test_tmpdir("gmsh");
    snprintf(p41, sizeof(p41), "%s", gen_square(dir, "msh41"));
    snprintf(p22, sizeof(p22), "%s", gen_square(dir, "msh22"));
    snprintf(pbin, sizeof(pbin), "%s", gen_square(dir, "msh41bin"));
    assert_int_equal(fe_mesh_read(c, p41, &a), PZ_OK);
    assert_int_equal(fe_mesh_read(c, p22, &b), PZ_OK);
    assert_int_equal(fe_mesh_read(c, pbin, &d), PZ_OK);
    check_square(a);
    check_square(b);
    check_square(d);
    /* binary 4.1: the same nodes (ASCII has 16 digits), connectivity */
    assert_int_equal(d->nnode, a->nnode);
    assert_int_equal(d->nelem, a->nelem);
    for (k = 0; k < 3 * a->nnode; k++)
        assert_close(d->xyz[k], a->xyz[k], 1e-15, 1e-15);
    for (k = 0; k < a->eptr[a->nelem]; k++)
        assert_int_equal(d->enode[k], a->enode[k]);
    fe_mesh_free(c, &d);
    {   /* a binary file cut short */
        FILE *f = fopen(pbin, "rb");
        char *buf = (char *)malloc(1 << 20);
        size_t n;
        assert_non_null(f);
        assert_non_null(buf);
        n = fread(buf, 1, 1 << 20, f);
        fclose(f);
        assert_status_msg(c, fe_mesh_parse(c, "cut.msh", buf, n / 2, &d),
                          PZ_ERR_INPUT, "cut.msh|binary|truncated");
        assert_null(d);
        pz_ctx_clear(c);
        free(buf);
    }
    assert_int_equal(a->nnode, b->nnode);
    for (k = 0; k < a->nnode; k++) {
        int j = fe_mesh_node_index(b, a->ntag[k]);
        assert_true(j >= 0);
        assert_close(a->xyz[3 * k], b->xyz[3 * j], 0, 1e-15);
        assert_close(a->xyz[3 * k + 1], b->xyz[3 * j + 1], 0, 1e-15);
    }
    fe_mesh_free(c, &a);
    fe_mesh_free(c, &b);
    assert_null(a);
}

/* A hand-written 2.2 file: sparse tags, an element listed twice for two
 * physical groups (as Gmsh 2.2 writes it), an unnamed physical group. */
static const char *msh22 =
    "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"
    "$PhysicalNames\n2\n2 7 \"wall\"\n2 8 \"patch\"\n$EndPhysicalNames\n"
    "$Nodes\n5\n10 0 0 0\n20 1 0 0\n30 1 1 0\n40 0 1 0\n1000 2 0 0\n"
    "$EndNodes\n"
    "$Elements\n4\n5 3 2 7 1 10 20 30 40\n5 3 2 8 1 10 20 30 40\n"
    "9 2 2 7 2 20 1000 30\n11 15 2 3 3 1000\n$EndElements\n";

static void test_sparse_tags_22(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    fe_mesh *m = NULL;
    const fe_group *w, *p, *u;
    assert_int_equal(fe_mesh_parse(c, "t.msh", msh22, strlen(msh22), &m),
                     PZ_OK);
    assert_int_equal(m->nnode, 5);
    assert_int_equal(m->nelem, 3);       /* the repeat of 5 is merged */
    w = fe_mesh_group(m, "wall");
    p = fe_mesh_group(m, "patch");
    u = fe_mesh_group(m, "3");           /* unnamed: its number */
    assert_non_null(w);
    assert_non_null(p);
    assert_non_null(u);
    assert_int_equal(w->nelem, 2);
    assert_int_equal(w->nnode, 5);
    assert_int_equal(p->nelem, 1);
    assert_int_equal(p->nnode, 4);
    assert_int_equal(u->nnode, 1);
    assert_int_equal(m->ntag[u->node[0]], 1000);
    assert_int_equal(fe_mesh_node_index(m, 30), 2);
    assert_int_equal(fe_mesh_node_index(m, 31), -1);
    fe_mesh_free(c, &m);
}

static const char *msh41 =
    "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
    "$PhysicalNames\n2\n0 5 \"pt\"\n2 1 \"wall\"\n$EndPhysicalNames\n"
    "$Entities\n1 0 1 0\n1 0 0 0 1 5\n"
    "3 0 0 0 1 1 0 1 1 0\n$EndEntities\n"
    "$Nodes\n2 4 1 40\n0 1 0 1\n10\n0 0 0\n2 3 0 3\n20\n30\n40\n"
    "1 0 0\n1 1 0\n0 1 0\n$EndNodes\n"
    "$Elements\n2 2 1 8\n0 1 15 1\n1 10\n2 3 3 1\n8 10 20 30 40\n"
    "$EndElements\n";

static void test_41_groups(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    fe_mesh *m = NULL;
    const fe_group *w, *p;
    assert_int_equal(fe_mesh_parse(c, "t.msh", msh41, strlen(msh41), &m),
                     PZ_OK);
    w = fe_mesh_group(m, "wall");
    p = fe_mesh_group(m, "pt");
    assert_non_null(w);
    assert_non_null(p);
    /* node 10 lies on the point entity, yet belongs to the wall group */
    assert_int_equal(w->nnode, 4);
    assert_int_equal(p->nnode, 1);
    assert_int_equal(m->ntag[p->node[0]], 10);
    fe_mesh_free(c, &m);
}

/* ---- bad inputs: each refused with its line and item ---------------- */

typedef struct bad_case {
    const char *text;
    const char *words;    /* '|'-separated words the message must hold */
} bad_case;

static char *replace(const char *src, const char *from, const char *to)
{
    const char *p = strstr(src, from);
    size_t n = strlen(src) - strlen(from) + strlen(to) + 1;
    char *out = (char *)malloc(n);
    if (p == NULL || out == NULL) fail_msg("replace: '%s' not found", from);
    memcpy(out, src, (size_t)(p - src));
    strcpy(out + (p - src), to);
    strcat(out, p + strlen(from));
    return out;
}

static void check_bad(pz_ctx *c, const char *text, const char *words)
{
    fe_mesh *m = NULL;
    int st = fe_mesh_parse(c, "bad.msh", text, strlen(text), &m);
    assert_status_msg(c, st, PZ_ERR_INPUT, words);
    assert_non_null(strstr(c->msg, "fe_mesh_read"));
    assert_null(m);
    pz_ctx_clear(c);
}

static void check_bad22(pz_ctx *c, const char *from, const char *to,
                        const char *words)
{
    char *t = replace(msh22, from, to);
    check_bad(c, t, words);
    free(t);
}

static void check_bad41(pz_ctx *c, const char *from, const char *to,
                        const char *words)
{
    char *t = replace(msh41, from, to);
    check_bad(c, t, words);
    free(t);
}

static void test_bad_inputs(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    /* not a mesh, empty */
    check_bad(c, "", "bad.msh:|$MeshFormat");
    check_bad(c, "hello\n", "bad.msh:1:|not a Gmsh mesh");
    /* versions and binary */
    check_bad22(c, "2.2 0 8", "3.0 0 8", "bad.msh:2:|version 3");
    check_bad22(c, "2.2 0 8", "2.2 1 8", "bad.msh:2:|binary MSH is read in "
                "version 4.1");
    /* unknown element type (a 6-node triangle) */
    check_bad22(c, "9 2 2 7 2 20 1000 30", "9 9 2 7 2 20 1000 30 1 2 3",
                "bad.msh:21:|element type 9|element 9");
    check_bad41(c, "2 3 3 1\n", "2 3 4 1\n", "bad.msh:31:|element type 4");
    /* missing node */
    check_bad22(c, "9 2 2 7 2 20 1000 30", "9 2 2 7 2 20 999 30",
                "bad.msh:21:|element 9|node 999|does not exist");
    /* duplicate node and element tags */
    check_bad22(c, "40 0 1 0", "30 0 1 0", "bad.msh:14:|duplicate node tag 30|line 13");
    check_bad22(c, "9 2 2 7 2", "5 2 2 7 2",
                "bad.msh:21:|duplicate element tag 5|line 19");
    /* NaN and infinite coordinates, bad numbers */
    check_bad22(c, "20 1 0 0", "20 nan 0 0", "bad.msh:12:|NaN");
    check_bad41(c, "1 1 0\n0 1 0\n$End", "1 inf 0\n0 1 0\n$End", "bad.msh:24:|NaN or infinite");
    check_bad22(c, "20 1 0 0", "20 1 x 0", "bad.msh:12:|bad node coordinates");
    check_bad22(c, "20 1 0 0", "20 1 0 0 7", "bad.msh:12:|trailing");
    /* wrong counts, truncation */
    check_bad22(c, "$Nodes\n5\n", "$Nodes\n6\n", "bad.msh:16:|ends early");
    check_bad22(c, "$Nodes\n5\n", "$Nodes\n4\n", "bad.msh:15:|$EndNodes");
    check_bad(c, "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n2\n1 0 0 0\n",
              "bad.msh:6:|truncated");
    check_bad(c, "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 0 0\n"
              "$EndNodes\n", "bad.msh:|no $Elements");
    check_bad(c, "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Comments\nabc\n",
              "bad.msh:|truncated|$EndComments");
    check_bad41(c, "$Nodes\n2 4 1 40", "$Nodes\n2 5 1 40",
                "bad.msh:|announces 5 nodes");
    check_bad22(c, "5 3 2 8 1 10 20 30 40", "5 3 2 8 1 10 20 30",
                "bad.msh:|element 5");
    check_bad22(c, "5 3 2 7 1 10 20 30 40", "5 3 2 7 1 10 20 30 40 1000",
                "bad.msh:19:|more nodes");
    check_bad22(c, "9 2 2 7 2 20 1000 30", "9 2 2 7 2 20 20 30",
                "bad.msh:21:|element 9 uses node 20 twice");
    /* physical names */
    check_bad22(c, "\"patch\"", "patch", "bad.msh:7:|double quotes");
    check_bad22(c, "2 8 \"patch\"", "2 7 \"patch\"",
                "bad.msh:7:|duplicate physical tag");
    check_bad(c, "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PartitionedEntities"
              "\n", "bad.msh:4:|partitioned");
}

static int parse_41(pz_ctx *c, void *data)
{
    fe_mesh *m = NULL;
    int st;
    (void)data;
    st = fe_mesh_parse(c, "t.msh", msh41, strlen(msh41), &m);
    fe_mesh_free(c, &m);
    if (st) return st;
    st = fe_mesh_parse(c, "t.msh", msh22, strlen(msh22), &m);
    fe_mesh_free(c, &m);
    return st;
}

static void test_alloc_failures(void **state)
{
    (void)state;
    assert_true(pz_test_alloc_loop(parse_41, NULL) > 10);
}

static void test_build(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    fe_mesh *m = NULL;
    const double xyz[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    const int type[] = {FE_QUAD4, FE_POINT};
    const int nodes[] = {0, 1, 2, 3, 2};
    const int e0[] = {0}, e1[] = {1};
    assert_int_equal(fe_mesh_build(c, 4, xyz, 2, type, nodes, &m), PZ_OK);
    assert_int_equal(fe_mesh_group_add(c, m, "s", 2, 1, e0), PZ_OK);
    assert_int_equal(fe_mesh_group_add(c, m, "p", 0, 1, e1), PZ_OK);
    assert_int_equal(fe_mesh_group(m, "s")->nnode, 4);
    assert_int_equal(fe_mesh_group(m, "p")->node[0], 2);
    assert_status_msg(c, fe_mesh_group_add(c, m, "q", 2, 1, e1),
                      PZ_ERR_INPUT, "group q");
    pz_ctx_clear(c);
    fe_mesh_free(c, &m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_gmsh_41_and_22,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_sparse_tags_22,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_41_groups, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_bad_inputs, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_build, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test(test_alloc_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
