/* test_funnel.c: piezoshell-mpi on the funnel (meshes/funnel/funnel.yaml,
 * about 19k DOFs, degenerate pairs) against the CHOLMOD backend run in the
 * same test, 1 and 2 ranks: frequencies of reduce/ and reduce/truth/ to
 * 1e-8 relative, shapes within the span of each cluster of equal
 * frequencies (sine of the principal angles below 1e-6).  Label long (about
 * 40 s of wall time on 2 cores).  The funnel's numbers are not assumed:
 * only the agreement of the two backends. */
#include <stdio.h>

#include "pz_test.h"
#include "mpi_compare.h"

static void test_funnel(void **state)
{
    char seq[2048], m1[4096], m2[4096], cs[4096];
    double f1, f2, s1, s2, e1, e2, v1, v2;
    (void)state;
    snprintf(cs, sizeof cs, "%s", pz_test_src("meshes/funnel/funnel.yaml"));
    snprintf(seq, sizeof seq, "%s", pz_test_tmpdir("mpi_funnel"));
    snprintf(m1, sizeof m1, "%s/np1", seq);
    snprintf(m2, sizeof m2, "%s/np2", seq);
    mpit_seq(cs, seq, "");
    mpit_mpi(cs, m1, 1, 1, "");
    mpit_mpi(cs, m2, 2, 1, "");
    f1 = mpit_freq(seq, m1, "", 1e-8);
    f2 = mpit_freq(seq, m2, "", 1e-8);
    mpit_freq(seq, m1, "truth/", 1e-8);
    mpit_freq(seq, m2, "truth/", 1e-8);
    s1 = mpit_shapes(seq, m1, 1e-6);
    s2 = mpit_shapes(seq, m2, 1e-6);
    /* the three design modes are well apart (9.57, 23.3, 31.4 Hz): the
     * strain-energy overlap and the VTK pieces compare mode by mode
     * (4e-8 relative measured on the smallest overlap values, 2 ranks) */
    e1 = mpit_energy(seq, m1, 1e-6);
    e2 = mpit_energy(seq, m2, 1e-6);
    v1 = mpit_vtk(seq, m1, 1, 1e-7);
    v2 = mpit_vtk(seq, m2, 2, 1e-7);
    print_message("funnel: max relative frequency difference %.2e (1 rank), "
                  "%.2e (2 ranks); shapes sin(angle) %.2e, %.2e; energy "
                  "overlap %.2e, %.2e; modes.pvtu pieces %.2e, %.2e\n", f1,
                  f2, s1, s2, e1, e2, v1, v2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_funnel)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
