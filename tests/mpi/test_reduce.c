/* test_reduce.c: piezoshell-mpi against the CHOLMOD backend (issue 8).
 *
 * Oracle: `piezoshell fe` + `piezoshell reduce` (CHOLMOD + Spectra, the
 * sequential path of docs/reduce.md, itself checked against dense LAPACK in
 * tests/reduce) on the same case in the same test.  With 1 and 2 ranks
 * (mpirun --oversubscribe), the frequencies of reduce/ and reduce/truth/
 * agree to 1e-8 relative, the mode shapes (--shapes) span the same spaces
 * cluster by cluster (sine of the principal angles below 1e-6), and the
 * static correction of the truth model (D, F) agrees to 1e-6; on the plate
 * case (meshes/plate) and the Scordelis-Lo roof of the fe verification
 * (meshes/verification/scordelis.yaml, N = 8); the plate again with its
 * design modes beyond the truth band (reduce.truth_fmax = 50 Hz); and
 * `piezoshell design` on the plate's two reduce/ folders gives the same LQ
 * gain L (1e-6).  Bad input: exit 2 with the
 * item named and no reduce/ folder. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "pz_test.h"
#include "core/dense.h"
#include "core/mm.h"
#include "core/stage.h"
#include "mpi_compare.h"

static void compare_dense(const char *a, const char *b, const char *name,
                          double rtol)
{
    pz_ctx c;
    char pa[4096], pb[4096];
    pz_mat *A = NULL, *B = NULL;
    double mx = 0, d = 0;
    pz_ctx_init(&c);
    snprintf(pa, sizeof pa, "%s/reduce/%s", a, name);
    snprintf(pb, sizeof pb, "%s/reduce/%s", b, name);
    assert_int_equal(pz_mm_read_dense(&c, pa, &A), PZ_OK);
    assert_int_equal(pz_mm_read_dense(&c, pb, &B), PZ_OK);
    assert_int_equal(A->m, B->m);
    assert_int_equal(A->n, B->n);
    for (size_t k = 0; k < (size_t)A->m * (size_t)A->n; k++) {
        mx = fmax(mx, fabs(A->x[k]));
        d = fmax(d, fabs(A->x[k] - B->x[k]));
    }
    if (!(d <= rtol * mx)) fail_msg("%s: max difference %.3g of %.3g", name,
                                    d, mx);
    pz_mat_free(&c, &A);
    pz_mat_free(&c, &B);
}

/* `piezoshell design` reads piezoshell-mpi's reduce/ as it reads reduce's:
 * the same LQ gain */
static void check_design(const char *casepath, const char *seq,
                         const char *mpi, const char *sets)
{
    char cmd[16384], out[1 << 14];
    const char *bin = getenv("PZ_BINARY_DIR");
    pz_ctx c;
    char pa[8192], pb[8192];
    pz_mat *A = NULL, *B = NULL;
    double mx = 0, d = 0;
    for (int k = 0; k < 2; k++) {
        int rc;
        snprintf(cmd, sizeof cmd, "%s/bin/piezoshell design %s -o %s -q %s",
                 bin, casepath, k ? mpi : seq, sets);
        rc = mpit_run(cmd, out, sizeof out);
        if (rc != 0) fail_msg("%s: exit %d\n%s", cmd, rc, out);
    }
    pz_ctx_init(&c);
    snprintf(pa, sizeof pa, "%s/design/L.mtx", seq);
    snprintf(pb, sizeof pb, "%s/design/L.mtx", mpi);
    assert_int_equal(pz_mm_read_dense(&c, pa, &A), PZ_OK);
    assert_int_equal(pz_mm_read_dense(&c, pb, &B), PZ_OK);
    assert_int_equal(A->m * A->n, B->m * B->n);
    for (int k = 0; k < A->m * A->n; k++) {
        mx = fmax(mx, fabs(A->x[k]));
        d = fmax(d, fabs(A->x[k] - B->x[k]));
    }
    if (!(d <= 1e-6 * mx)) fail_msg("design L: difference %.3g of %.3g", d, mx);
    pz_mat_free(&c, &A);
    pz_mat_free(&c, &B);
}

static void check_case(const char *rel, const char *tag, const char *sets,
                       int design, int energy)
{
    char seq[2048], m1[4096], m2[4096];
    const char *cs = pz_test_src(rel);
    char casepath[4096];
    double f1, f2, s1, s2, e1 = -1, e2 = -1, v1, v2;
    snprintf(casepath, sizeof casepath, "%s", cs);
    snprintf(seq, sizeof seq, "%s", pz_test_tmpdir(tag));
    snprintf(m1, sizeof m1, "%s/np1", seq);
    snprintf(m2, sizeof m2, "%s/np2", seq);
    mpit_seq(casepath, seq, sets);
    mpit_mpi(casepath, m1, 1, 1, sets);
    mpit_mpi(casepath, m2, 2, 1, sets);
    f1 = mpit_freq(seq, m1, "", 1e-8);
    f2 = mpit_freq(seq, m2, "", 1e-8);
    mpit_freq(seq, m1, "truth/", 1e-8);
    mpit_freq(seq, m2, "truth/", 1e-8);
    s1 = mpit_shapes(seq, m1, 1e-6);
    s2 = mpit_shapes(seq, m2, 1e-6);
    /* the truth model's residual flexibility (no sign ambiguity) */
    compare_dense(seq, m2, "truth/D.mtx", 1e-6);
    compare_dense(seq, m2, "truth/F.mtx", 1e-6);
    compare_dense(seq, m2, "A.mtx", 1e-8);
    /* the strain-energy overlap of the patch regions (cases with
     * patches), value by value */
    if (energy) {
        e1 = mpit_energy(seq, m1, 1e-8);
        e2 = mpit_energy(seq, m2, 1e-8);
    }
    /* the VTK pieces against reduce's modes.vtu: its values are written
     * %.9g, so 1e-7 of the mode's largest value, up to sign */
    v1 = mpit_vtk(seq, m1, 1, 1e-7);
    v2 = mpit_vtk(seq, m2, 2, 1e-7);
    if (design) check_design(casepath, seq, m2, sets);
    /* the pictures (with --shapes here; test_pictures without) */
    if (design) assert_int_equal(mpit_pictures(seq, m2), mpit_pictures(seq, m1));
    print_message("%s: max relative frequency difference %.2e (1 rank), "
                  "%.2e (2 ranks); shapes sin(angle) %.2e, %.2e; energy "
                  "overlap %.2e, %.2e; modes.pvtu pieces %.2e, %.2e\n", rel,
                  f1, f2, s1, s2, e1, e2, v1, v2);
}

static void test_plate(void **state)
{
    (void)state;
    check_case("meshes/plate/plate.yaml", "mpi_plate", "", 1, 1);
}

/* design modes beyond the truth band (truth_fmax = 50 Hz holds one mode,
 * the design three): solved on their own, the truth model then has them */
static void test_plate_beyond_truth(void **state)
{
    (void)state;
    check_case("meshes/plate/plate.yaml", "mpi_plate_truth",
               "--set reduce.truth_fmax=50", 0, 1);
}

static void test_scordelis(void **state)
{
    (void)state;
    check_case("meshes/verification/scordelis.yaml", "mpi_scordelis",
               "--set geometry.N=8", 0, 0);
}

/* the mode pictures without --shapes: the same mode_<k>.png as reduce
 * (gnuplot present: the plate's three modes), listed alike, and the mode
 * view of --shapes absent */
static void test_pictures(void **state)
{
    char seq[2048], m2[4096];
    int n;
    pz_ctx c;
    pz_stage_in *in = NULL;
    (void)state;
    snprintf(seq, sizeof seq, "%s", pz_test_tmpdir("mpi_pictures"));
    snprintf(m2, sizeof m2, "%s/np2", seq);
    mpit_seq(pz_test_src("meshes/plate/plate.yaml"), seq, "");
    mpit_mpi(pz_test_src("meshes/plate/plate.yaml"), m2, 2, 0, "");
    n = mpit_pictures(seq, m2);
    if (system("command -v gnuplot > /dev/null 2>&1") == 0)
        assert_int_equal(n, 3);
    pz_ctx_init(&c);
    assert_int_equal(pz_stage_open(&c, m2, "reduce", &in), PZ_OK);
    assert_non_null(pz_stage_in_data(in, "mode_view.pvtu_skipped"));
    assert_null(pz_stage_in_data(in, "mode_view.pvtu"));
    pz_stage_in_free(&c, &in);
    print_message("plate: %d mode pictures (2 ranks, no --shapes)\n", n);
}

static void expect_fail(const char *args, const char *dir, const char *words)
{
    char cmd[8192], out[1 << 14];
    const char *bin = getenv("PZ_BINARY_DIR");
    char rd[4096];
    struct stat sb;
    int rc;
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    snprintf(cmd, sizeof cmd, "mpirun --oversubscribe -np 2 "
             "%s/bin/piezoshell-mpi %s", bin, args);
    rc = mpit_run(cmd, out, sizeof out);
    if (rc != 2) fail_msg("%s: exit %d, want 2\n%s", cmd, rc, out);
    mpit_expect_words(cmd, out, words);
    if (dir != NULL) {
        snprintf(rd, sizeof rd, "%s/reduce", dir);
        assert_int_not_equal(stat(rd, &sb), 0);   /* nothing written */
    }
}

static void test_bad_input(void **state)
{
    const char *d = pz_test_tmpdir("mpi_bad");
    char cs[2048], args[8192], out[2048], geo[2048];
    (void)state;
    snprintf(geo, sizeof geo, "%s", pz_test_src("meshes/plate/plate.geo"));
    snprintf(out, sizeof out, "%s/out", d);
    /* a mesh that does not exist: the case line named */
    snprintf(cs, sizeof cs, "%s/nomesh.yaml", d);
    mpit_write_plate_case(cs, "bad", "nothere.msh", 1, "{modes: 2}");
    snprintf(args, sizeof args, "reduce %s -o %s", cs, out);
    expect_fail(args, out, "nomesh.yaml:2|mesh: cannot read|nothere.msh");
    /* a band that holds no mode (the plate's first is near 19 Hz) */
    snprintf(cs, sizeof cs, "%s/band.yaml", d);
    mpit_write_plate_case(cs, "bad", geo, 1, "{fmax: 1.0}");
    snprintf(args, sizeof args, "reduce %s -o %s", cs, out);
    expect_fail(args, out, "band.yaml:|reduce.fmax|holds no mode");
    /* an unknown key of the reduce section */
    snprintf(cs, sizeof cs, "%s/key.yaml", d);
    mpit_write_plate_case(cs, "bad", geo, 1, "{mods: 3}");
    snprintf(args, sizeof args, "reduce %s -o %s", cs, out);
    expect_fail(args, out, "key.yaml:|mods|modes");
    /* more modes than DOFs */
    snprintf(cs, sizeof cs, "%s/many.yaml", d);
    mpit_write_plate_case(cs, "bad", geo, 1, "{modes: 100000}");
    snprintf(args, sizeof args, "reduce %s -o %s", cs, out);
    expect_fail(args, out, "many.yaml:|asks for 100000 modes");
    /* the command line */
    expect_fail("reduce", NULL, "no case file given");
    expect_fail("solve x.yaml", NULL, "unknown command 'solve'");
    snprintf(args, sizeof args, "reduce %s --bogus", cs);
    expect_fail(args, NULL, "unknown option '--bogus'");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plate),
        cmocka_unit_test(test_plate_beyond_truth),
        cmocka_unit_test(test_scordelis),
        cmocka_unit_test(test_pictures),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
