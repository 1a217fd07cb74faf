/* test_participation.c: participation tables on the 2-DOF system of
 * test_ss.c (phi1 = [1 1]/2, phi2 = [1 -1]/2), where every entry is known
 * by hand: inputs b1 = e1, b2 = 2 e2 give |phi' b| = [1/2 1; 1/2 1], so
 * the normalized table is [1/2 1; 1/2 1] and the scores 1/2 and 1.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "pz_test.h"
#include "reduce/participation.h"

static rd_modes *two_dof(pz_ctx *c)
{
    rd_modes *md = pz_calloc(c, 1, sizeof *md);
    const double phi[] = {0.5, 0.5, 0.5, -0.5};
    assert_non_null(md);
    md->n = 2;
    md->r = 2;
    md->number = pz_malloc(c, 2, sizeof(int));
    md->lambda = pz_malloc(c, 2, sizeof(double));
    md->freq_hz = pz_malloc(c, 2, sizeof(double));
    md->resid = pz_calloc(c, 2, sizeof(double));
    for (int k = 0; k < 2; k++) {
        md->number[k] = k + 1;
        md->lambda[k] = 50.0 * (2 * k + 1);
        md->freq_hz[k] = sqrt(md->lambda[k]) / 6.283185307179586;
    }
    assert_int_equal(pz_mat_new(c, 2, 2, &md->Phi), PZ_OK);
    memcpy(md->Phi->x, phi, sizeof phi);
    return md;
}

static void test_table_by_hand(void **state)
{
    pz_ctx *c = *state;
    rd_modes *md = two_dof(c);
    pz_mat *X = NULL, *raw = NULL, *norm = NULL, *Y = NULL;
    double *score = NULL;

    assert_int_equal(pz_mat_new(c, 2, 2, &X), PZ_OK);
    PZ_AT(X, 0, 0) = 1.0;
    PZ_AT(X, 1, 1) = 2.0;
    assert_int_equal(rd_participation_table(c, md, 2, X, NULL, &raw, &norm,
                                            &score), PZ_OK);
    assert_close(PZ_AT(raw, 0, 0), 0.5, 1e-15, 0);
    assert_close(PZ_AT(raw, 1, 0), 1.0, 1e-15, 0);
    assert_close(PZ_AT(raw, 1, 1), 1.0, 1e-15, 0);
    assert_close(PZ_AT(norm, 0, 0), 0.5, 1e-15, 0);
    assert_close(PZ_AT(norm, 0, 1), 0.5, 1e-15, 0);
    assert_close(PZ_AT(norm, 1, 1), 1.0, 1e-15, 0);
    assert_close(score[0], 0.5, 1e-15, 0);
    assert_close(score[1], 1.0, 1e-15, 0);
    pz_mat_free(c, &raw);
    pz_mat_free(c, &norm);
    pz_free(c, score);

    /* output side: rows c1 = e2 sees |phi_i(2)| = 1/2 for both modes */
    assert_int_equal(pz_mat_new(c, 1, 2, &Y), PZ_OK);
    PZ_AT(Y, 0, 1) = 1.0;
    assert_int_equal(rd_participation_table(c, md, 1, NULL, Y, &raw, &norm,
                                            &score), PZ_OK);
    assert_int_equal(raw->n, 1);
    assert_close(PZ_AT(raw, 0, 0), 0.5, 1e-15, 0);
    assert_close(score[0], 1.0, 1e-15, 0);
    pz_mat_free(c, &raw);
    pz_mat_free(c, &norm);
    pz_free(c, score);

    /* the YAML tree */
    {
        const char *pn[] = {"A1_1", "A1_2"}, *an[] = {"A1", "A2"}, *sn[] = {"S1"};
        pz_ynode *root = NULL;
        char *text = NULL;
        assert_int_equal(rd_participation_yaml(c, md, 5, X, NULL, pn, X, an, Y,
                                               sn, &root), PZ_OK);
        assert_int_equal(pz_yaml_emit(c, root, &text, NULL), PZ_OK);
        assert_non_null(strstr(text, "A1_2:"));
        assert_non_null(strstr(text, "score_drive: 1"));
        assert_non_null(strstr(text, "sensors:"));
        assert_non_null(pz_ynode_at(root, "actuators.A2.drive_abs"));
        assert_int_equal(pz_ynode_at(root, "modes")->n, 2);   /* P = min(5, r) */
        pz_free(c, text);
        pz_ynode_free(c, root);
    }
    pz_mat_free(c, &X);
    pz_mat_free(c, &Y);
    rd_modes_free(c, &md);
}

typedef struct alloc_p {
    rd_modes *md;
    pz_mat *X, *Y;
} alloc_p;

static int alloc_p_run(pz_ctx *c, void *data)
{
    alloc_p *a = data;
    const char *pn[] = {"A1_1", "A1_2"}, *sn[] = {"S1"};
    pz_ynode *root = NULL;
    int st = rd_participation_yaml(c, a->md, 2, a->X, NULL, pn, a->X, pn, a->Y,
                                   sn, &root);
    pz_ynode_free(c, root);
    return st;
}

/* every allocation fails once in turn: an error, no leak */
static void test_alloc_failures(void **state)
{
    pz_ctx *c = *state;
    alloc_p a;
    a.md = two_dof(c);
    assert_int_equal(pz_mat_eye(c, 2, &a.X), PZ_OK);
    assert_int_equal(pz_mat_new(c, 1, 2, &a.Y), PZ_OK);
    PZ_AT(a.Y, 0, 1) = 1.0;
    assert_true(pz_test_alloc_loop(alloc_p_run, &a) > 10);
    pz_suitesparse_install(c);
    pz_mat_free(c, &a.X);
    pz_mat_free(c, &a.Y);
    rd_modes_free(c, &a.md);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_table_by_hand, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_alloc_failures, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
