/* cg_close.h: a constructed controller with a close pair of estimator
 * poles (radius 0.99 at 0.3 and 0.30003 rad/sample: the separation of the
 * funnel's 22.239 / 22.330 Hz pair at 1 kHz is 5.7e-4 rad), coupled through
 * a non-normal similarity, plus one tone at 0.2 rad; for the cluster path
 * of the realization (header-only, tests). */
#ifndef CG_CLOSE_H
#define CG_CLOSE_H

#include <math.h>
#include <string.h>

#include "cg_test.h"

typedef struct cg_close {
    pz_mat *Ac, *Bc, *Cc, *Dc, *Bcu;
    double theta[1];
    cg_design d;
} cg_close;

static inline void cg_close_make(pz_ctx *c, cg_close *k, double dtheta,
                                 double nn)
{
    double V[16] = {1, 0, 0, 0, 0.5, 1, 0, 0, -0.25, 0.75, 1, 0,
                    0.125, -0.5, 0.25, 1}, Vi[16], J[16], VJ[16];
    double th[2] = {0.3, 0.3}, t;
    int i, j, l;
    th[1] += dtheta;
    /* a mild non-normal similarity V (so that A11 is not already in Schur
     * form) */
    for (j = 0; j < 4; j++)
        for (i = 0; i < j; i++)
            V[i + 4 * j] *= 0.1;
    memset(J, 0, sizeof J);
    for (l = 0; l < 2; l++) {
        int p = 2 * l;
        J[p + 4 * p] = J[p + 1 + 4 * (p + 1)] = 0.99 * cos(th[l]);
        J[p + 4 * (p + 1)] = 0.99 * sin(th[l]);
        J[p + 1 + 4 * p] = -0.99 * sin(th[l]);
    }
    for (j = 0; j < 4; j++)          /* V unit upper triangular: inverse */
        for (i = 3; i >= 0; i--) {
            double s = i == j ? 1.0 : 0.0;
            for (l = i + 1; l < 4; l++)
                s -= V[i + 4 * l] * Vi[l + 4 * j];
            Vi[i + 4 * j] = s;
        }
    assert_int_equal(pz_mat_new(c, 6, 6, &k->Ac), PZ_OK);
    assert_int_equal(pz_mat_new(c, 6, 1, &k->Bc), PZ_OK);
    assert_int_equal(pz_mat_new(c, 1, 6, &k->Cc), PZ_OK);
    assert_int_equal(pz_mat_new(c, 1, 1, &k->Dc), PZ_OK);
    assert_int_equal(pz_mat_new(c, 6, 1, &k->Bcu), PZ_OK);
    /* A11 = V T V^-1 with T = [R1 K; 0 R2] (real Schur form, coupling K =
     * nn / 400 in every entry): the decoupling solution X ~ K / separation */
    for (i = 0; i < 2; i++)
        for (j = 2; j < 4; j++)
            J[i + 4 * j] = nn / 400.0;
    for (j = 0; j < 4; j++)
        for (i = 0; i < 4; i++) {
            double s = 0.0;
            for (l = 0; l < 4; l++)
                s += V[i + 4 * l] * J[l + 4 * j];
            VJ[i + 4 * j] = s;
        }
    for (j = 0; j < 4; j++)
        for (i = 0; i < 4; i++) {
            double s = 0.0;
            for (l = 0; l < 4; l++)
                s += VJ[i + 4 * l] * Vi[l + 4 * j];
            PZ_AT(k->Ac, i, j) = s;
        }
    for (i = 0; i < 4; i++) {
        PZ_AT(k->Ac, i, 4) = 0.01 * (i + 1);
        PZ_AT(k->Ac, i, 5) = -0.02 * i;
        PZ_AT(k->Bc, i, 0) = 0.1 * (i + 1);
        PZ_AT(k->Bcu, i, 0) = 0.01 * (4 - i);
    }
    t = 0.2;
    PZ_AT(k->Ac, 4, 4) = PZ_AT(k->Ac, 5, 5) = cos(t);
    PZ_AT(k->Ac, 4, 5) = sin(t);
    PZ_AT(k->Ac, 5, 4) = -sin(t);
    PZ_AT(k->Bc, 5, 0) = 1.0;
    for (j = 0; j < 6; j++)
        PZ_AT(k->Cc, 0, j) = 0.05 * (j % 3) - 0.04;
    PZ_AT(k->Dc, 0, 0) = -0.3;
    k->theta[0] = t;
    k->d.Ac = k->Ac;
    k->d.Bc = k->Bc;
    k->d.Cc = k->Cc;
    k->d.Dc = k->Dc;
    k->d.Bcu = k->Bcu;
    k->d.n_est = 4;
    k->d.ntones = 1;
    k->d.theta = k->theta;
    k->d.T = 1e-3;
}

static inline void cg_close_free(pz_ctx *c, cg_close *k)
{
    pz_mat_free(c, &k->Ac);
    pz_mat_free(c, &k->Bc);
    pz_mat_free(c, &k->Cc);
    pz_mat_free(c, &k->Dc);
    pz_mat_free(c, &k->Bcu);
}

#endif /* CG_CLOSE_H */
