/* test_errors.c: piezoshell-mpi when one rank fails alone (issue 8).
 *
 * Every failure below is real, provoked from outside with no hook in the
 * program: Open MPI's MPMD form (`mpirun -np 1 --wdir A prog : -np 1
 * --wdir B prog`) gives rank 1 its own working folder, so that a relative
 * path means a different file on rank 1 than on rank 0 (what a cluster
 * without a shared OUTDIR does).  Every run is under `timeout 120`: a hang
 * fails the test (exit 124) instead of blocking CI.  Asserted each time:
 * the exit code (2 for an input at fault, 1 for the file system and PETSc,
 * core/ctx.h pz_exit_code), the message of the failing rank with its rank
 * named, and no reduce/ nor reduce.tmp/ left in OUTDIR (the stage's
 * folder is written as OUTDIR/reduce.tmp and renamed into place only when
 * complete, core/stage.h; a failed run removes it).
 *
 *   - rank 1 cannot write its own VTK piece (--shapes): a directory stands
 *     at its path, out/reduce.tmp/modes/modes_p1.vtu, in rank 1's folder
 *     only -> exit 1, the file and "rank 1 of 2" named;
 *   - rank 1 cannot read the case (a relative case path that exists in
 *     rank 0's folder only) -> exit 2, the file and "rank 1 of 2";
 *   - rank 0 alone reads the mesh: a .msh that is not one -> exit 2, the
 *     file named;
 *   - a PETSc error in a collective call (-eps_type bogus, after "--")
 *     ends the job with MPI_Abort, exit 1, the call and the rank named,
 *     reduce.tmp/ removed.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "pz_test.h"
#include "mpi_compare.h"

static char out_buf[1 << 16];

static int exists(const char *dir, const char *name)
{
    char p[8192];
    struct stat sb;
    snprintf(p, sizeof p, "%s/%s", dir, name);
    return stat(p, &sb) == 0;
}

/* cmd under timeout; the exit code must be want and every '|'-separated
 * word in the output */
static void run_expect(const char *cmd, int want, const char *words)
{
    char full[16384];
    int rc;
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    snprintf(full, sizeof full, "timeout 120 %s", cmd);
    rc = mpit_run(full, out_buf, sizeof out_buf);
    if (rc == 124) fail_msg("%s: hung (killed after 120 s)\n%s", cmd, out_buf);
    if (rc != want) fail_msg("%s: exit %d, want %d\n%s", cmd, rc, want,
                             out_buf);
    mpit_expect_words(cmd, out_buf, words);
}

/* "mpirun -np 1 --wdir a prog args : -np 1 --wdir b prog args" */
static void mpmd(char *cmd, size_t size, const char *a, const char *b,
                 const char *args)
{
    const char *bin = getenv("PZ_BINARY_DIR");
    snprintf(cmd, size, "mpirun --oversubscribe -np 1 --wdir %s "
             "%s/bin/piezoshell-mpi %s : -np 1 --wdir %s "
             "%s/bin/piezoshell-mpi %s", a, bin, args, b, bin, args);
}

static void no_output(const char *dir)
{
    if (exists(dir, "out/reduce")) fail_msg("%s/out/reduce exists", dir);
    if (exists(dir, "out/reduce.tmp"))
        fail_msg("%s/out/reduce.tmp left behind", dir);
}

static void test_rank1_piece(void **state)
{
    const char *d = pz_test_tmpdir("mpi_err_piece");
    char a[1024], b[1024], p[2048], args[4096], cmd[16384];
    (void)state;
    snprintf(a, sizeof a, "%s/a", d);
    snprintf(b, sizeof b, "%s/b", d);
    snprintf(p, sizeof p, "%s/out/reduce.tmp/modes/modes_p1.vtu", b);
    assert_int_equal(mkdir(a, 0777), 0);
    {
        char mk[8192];
        snprintf(mk, sizeof mk, "mkdir -p %s", p);
        assert_int_equal(system(mk), 0);
    }
    snprintf(args, sizeof args, "reduce %s -o out -q --shapes",
             pz_test_src("meshes/plate/plate.yaml"));
    mpmd(cmd, sizeof cmd, a, b, args);
    run_expect(cmd, 1, "piezoshell-mpi: error:|out/reduce.tmp/modes/"
               "modes_p1.vtu|cannot write|(rank 1 of 2)");
    no_output(a);
    /* rank 0's own pieces were not the fault: only rank 1 is named */
    assert_null(strstr(out_buf, "(rank 0 of 2)"));
    /* the same run with an empty modes/ for rank 1 succeeds: the
     * directory in the way was the whole fault */
    {
        char rm[16384];
        snprintf(rm, sizeof rm, "rm -rf %s/out && mkdir -p %s/out/reduce.tmp/"
                 "modes", b, b);
        assert_int_equal(system(rm), 0);
    }
    run_expect(cmd, 0, "");
    assert_true(exists(a, "out/reduce/manifest.yaml"));
    assert_true(exists(a, "out/reduce/modes/modes_p0.vtu"));
    assert_true(exists(b, "out/reduce.tmp/modes/modes_p1.vtu"));
}

static void test_rank1_case(void **state)
{
    const char *d = pz_test_tmpdir("mpi_err_case");
    char a[1024], b[1024], cs[2048], args[256], cmd[16384];
    (void)state;
    snprintf(a, sizeof a, "%s/a", d);
    snprintf(b, sizeof b, "%s/b", d);
    assert_int_equal(mkdir(a, 0777), 0);
    assert_int_equal(mkdir(b, 0777), 0);
    snprintf(cs, sizeof cs, "%s/case.yaml", a);
    mpit_write_plate_case(cs, "one", pz_test_src("meshes/plate/plate.geo"), 1,
                          "{modes: 2}");
    snprintf(args, sizeof args, "reduce case.yaml -o out -q");
    mpmd(cmd, sizeof cmd, a, b, args);
    run_expect(cmd, 2, "piezoshell-mpi: error:|case.yaml|(rank 1 of 2)");
    no_output(a);
    no_output(b);
}

static void test_rank0_mesh(void **state)
{
    const char *d = pz_test_tmpdir("mpi_err_mesh");
    const char *bin = getenv("PZ_BINARY_DIR");
    char cs[4096], msh[4096], cmd[16384];
    (void)state;
    snprintf(msh, sizeof msh, "%s/broken.msh", d);
    pz_test_write(msh, "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n"
                  "this is not a node block\n");
    snprintf(cs, sizeof cs, "%s/case.yaml", d);
    mpit_write_plate_case(cs, "m", "broken.msh", 0, "{modes: 2}");
    snprintf(cmd, sizeof cmd, "mpirun --oversubscribe -np 2 "
             "%s/bin/piezoshell-mpi reduce %s -o %s/out -q", bin, cs, d);
    run_expect(cmd, 2, "piezoshell-mpi: error:|broken.msh");
    no_output(d);
}

static void test_petsc_abort(void **state)
{
    const char *d = pz_test_tmpdir("mpi_err_petsc");
    const char *bin = getenv("PZ_BINARY_DIR");
    char cmd[16384];
    (void)state;
    snprintf(cmd, sizeof cmd, "mpirun --oversubscribe -np 2 "
             "%s/bin/piezoshell-mpi reduce %s -o %s/out -q -- -eps_type bogus",
             bin, pz_test_src("meshes/plate/plate.yaml"), d);
    run_expect(cmd, 1, "piezoshell-mpi: error:|PETSc error|"
               "EPSSetFromOptions|rank 0 of 2|aborting the job");
    no_output(d);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rank1_piece),
        cmocka_unit_test(test_rank1_case),
        cmocka_unit_test(test_rank0_mesh),
        cmocka_unit_test(test_petsc_abort),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
