/* truth.c: the controller against the truth model (truth.h).
 *
 * Method: ZOH of the truth plant for the chosen actuators (dsn_zoh, the
 * Van Loan exponential of expm.c), the closed loop with the held input of
 * truth.h assembled block by block, its eigenvalues by dgeev.  Workspace:
 * the (n + nu + ns)^2 closed-loop matrix.  Failure modes: mismatched sizes
 * (PZ_ERR_INPUT), a failed eigenvalue solve (PZ_ERR_NUMERIC).
 */
#include "design/truth.h"

#include <math.h>
#include <string.h>

#include "design/expm.h"
#include "dsn_internal.h"

int dsn_truth_loop(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                   const pz_mat *C, const pz_mat *D, const int *iu, int nu,
                   const int *iy, int ny, double T, const dsn_controller *k,
                   dsn_truth_result *r)
{
    pz_mat *Bs = NULL, *Cs = NULL, *Ds = NULL, *Phi = NULL, *G = NULL,
           *Acl = NULL, *X = NULL, *Y = NULL;
    double *wr = NULL;
    int n, ns, ncl, st = PZ_OK, i, j, best = -1;
    memset(r, 0, sizeof(*r));
    if (A == NULL || B == NULL || C == NULL || k == NULL)
        return PZ_ERROR(c, PZ_ERR_INPUT, "reduce/truth: A, B and C are "
                        "needed for the truth check");
    n = A->n;
    ns = k->Ac->n;
    if (A->m != n || B->m != n || C->n != n
        || (D != NULL && (D->m != C->m || D->n != B->n))
        || k->nu != nu || k->ny != ny)
        return PZ_ERROR(c, PZ_ERR_INPUT, "reduce/truth: sizes do not match "
                        "(A %dx%d, B %dx%d, C %dx%d; controller %d inputs, %d"
                        " outputs)", A->m, n, B->m, B->n, C->m, C->n, k->ny,
                        k->nu);
    for (j = 0; j < nu; j++)
        if (iu[j] < 0 || iu[j] >= B->n)
            return PZ_ERROR(c, PZ_ERR_INPUT, "reduce/truth: B has %d columns,"
                            " actuator channel u%d is not one", B->n,
                            iu[j] + 1);
    for (i = 0; i < ny; i++)
        if (iy[i] < 0 || iy[i] >= C->m)
            return PZ_ERROR(c, PZ_ERR_INPUT, "reduce/truth: C has %d rows, "
                            "sensor channel y%d is not one", C->m, iy[i] + 1);
    if ((st = pz_mat_new(c, n, nu, &Bs)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, ny, n, &Cs)) != PZ_OK) goto done;
    if ((st = pz_mat_new(c, ny, nu, &Ds)) != PZ_OK) goto done;
    for (j = 0; j < nu; j++)
        for (i = 0; i < n; i++) PZ_AT(Bs, i, j) = PZ_AT(B, i, iu[j]);
    for (j = 0; j < n; j++)
        for (i = 0; i < ny; i++) PZ_AT(Cs, i, j) = PZ_AT(C, iy[i], j);
    if (D != NULL)
        for (j = 0; j < nu; j++)
            for (i = 0; i < ny; i++)
                PZ_AT(Ds, i, j) = PZ_AT(D, iy[i], iu[j]);
    /* (2.2) for the truth plant */
    if ((st = dsn_zoh(c, A, Bs, NULL, T, &Phi, &G, NULL)) != PZ_OK)
        goto done;
    ncl = n + nu + ns;
    if ((st = pz_mat_new(c, ncl, ncl, &Acl)) != PZ_OK) goto done;
    /* row block 2 (u[k] = Dc C x + Dc D up + Cc s): [Dc C, Dc D, Cc] */
    if ((st = pz_mat_mul(c, 0, 0, k->Dc, Cs, &X)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, Acl, n, 0, X)) != PZ_OK) goto done;
    pz_mat_free(c, &X);
    if ((st = pz_mat_mul(c, 0, 0, k->Dc, Ds, &X)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, Acl, n, n, X)) != PZ_OK) goto done;
    pz_mat_free(c, &X);
    if ((st = pz_mat_set_block(c, Acl, n, n + nu, k->Cc)) != PZ_OK)
        goto done;
    /* row block 1: Phi x + G u[k] = [Phi + G Dc C, G Dc D, G Cc] */
    if ((st = pz_mat_sub(c, Acl, n, 0, nu, ncl, &Y)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 0, 0, G, Y, &X)) != PZ_OK) goto done;
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) PZ_AT(X, i, j) += PZ_AT(Phi, i, j);
    if ((st = pz_mat_set_block(c, Acl, 0, 0, X)) != PZ_OK) goto done;
    pz_mat_free(c, &X);
    /* row block 3: s[k+1] = Bc (C x + D up) + Ac s */
    if ((st = pz_mat_mul(c, 0, 0, k->Bc, Cs, &X)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, Acl, n + nu, 0, X)) != PZ_OK) goto done;
    pz_mat_free(c, &X);
    if ((st = pz_mat_mul(c, 0, 0, k->Bc, Ds, &X)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, Acl, n + nu, n, X)) != PZ_OK) goto done;
    pz_mat_free(c, &X);
    if ((st = pz_mat_set_block(c, Acl, n + nu, n + nu, k->Ac)) != PZ_OK)
        goto done;
    wr = (double *)pz_malloc(c, 2 * (size_t)ncl, sizeof(double));
    if (wr == NULL) { st = PZ_ERR_NOMEM; goto done; }
    if ((st = dsn_eigvals(c, Acl, wr, wr + ncl)) != PZ_OK) goto done;
    r->n = n;
    r->ncl = ncl;
    for (i = 0; i < ncl; i++) {
        double a = hypot(wr[i], wr[ncl + i]);
        if (a >= 1.0) r->unstable++;
        if (best < 0 || a > r->rho) { r->rho = a; best = i; }
    }
    if (best >= 0) {
        r->re = wr[best];
        r->im = fabs(wr[ncl + best]);
        r->freq_hz = atan2(r->im, r->re) / (2.0 * M_PI * T);
    }
done:
    pz_free(c, wr);
    pz_mat_free(c, &Bs); pz_mat_free(c, &Cs); pz_mat_free(c, &Ds);
    pz_mat_free(c, &Phi); pz_mat_free(c, &G); pz_mat_free(c, &Acl);
    pz_mat_free(c, &X); pz_mat_free(c, &Y);
    return st;
}
