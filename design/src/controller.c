/* controller.c: assembly of the compensator (Ac, Bc, Cc, Dc, Bcu) in THE
 * CONTROLLER FORM (controller.h), directly in state space from Phi, Gamma,
 * C, Phi_a, Gamma_a, L = [L1 L2] (2.9) and Lest (2.11).  Products only; no
 * inversion, so nothing here can fail numerically.
 */
#include "design/controller.h"

#include "dsn_internal.h"

void dsn_controller_free(pz_ctx *c, dsn_controller **k)
{
    if (k == NULL || *k == NULL) return;
    pz_mat_free(c, &(*k)->Ac);
    pz_mat_free(c, &(*k)->Bc);
    pz_mat_free(c, &(*k)->Cc);
    pz_mat_free(c, &(*k)->Dc);
    pz_mat_free(c, &(*k)->Bcu);
    pz_mat_free(c, &(*k)->A0);
    pz_mat_free(c, &(*k)->B0);
    pz_free(c, *k);
    *k = NULL;
}

int dsn_controller_build(pz_ctx *c, const pz_mat *Phi, const pz_mat *Gamma,
                         const pz_mat *C, const pz_mat *Phi_a,
                         const pz_mat *Gamma_a, const pz_mat *L,
                         const pz_mat *Lest, dsn_controller **kout)
{
    int n = Phi->n, nu = Gamma->n, ny = C->m, na = Phi_a->n, ns, st;
    dsn_controller *k = NULL;
    pz_mat *IKC = NULL, *L1 = NULL, *L2 = NULL, *T = NULL, *PhiIKC = NULL,
           *PhiL = NULL;
    *kout = NULL;
    if (Gamma->m != n || C->n != n || Gamma_a->m != na || Gamma_a->n != ny
        || L->m != nu || L->n != n + na || Lest->m != n || Lest->n != ny)
        return PZ_ERROR(c, PZ_ERR_INPUT, "controller: sizes do not match "
                        "(Phi %dx%d, Gamma %dx%d, C %dx%d, Phi_a %dx%d, "
                        "Gamma_a %dx%d, L %dx%d, Lest %dx%d)", n, n, Gamma->m,
                        nu, ny, C->n, na, na, Gamma_a->m, Gamma_a->n, L->m,
                        L->n, Lest->m, Lest->n);
    ns = n + na;
    k = (dsn_controller *)pz_calloc(c, 1, sizeof(dsn_controller));
    if (k == NULL) return PZ_ERR_NOMEM;
    k->n_est = n;
    k->n_im = na;
    k->ny = ny;
    k->nu = nu;
    if ((st = pz_mat_sub(c, L, 0, 0, nu, n, &L1)) != PZ_OK) goto done;
    if ((st = pz_mat_sub(c, L, 0, n, nu, na, &L2)) != PZ_OK) goto done;
    /* I - Lest C */
    if ((st = pz_mat_eye(c, n, &IKC)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 0, 0, -1.0, Lest, C, 1.0, IKC)) != PZ_OK)
        goto done;
    /* Cc = [-L1 (I - Lest C), -L2] */
    if ((st = pz_mat_new(c, nu, ns, &k->Cc)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 0, 0, L1, IKC, &T)) != PZ_OK) goto done;
    pz_mat_scale(T, -1.0);
    if ((st = pz_mat_set_block(c, k->Cc, 0, 0, T)) != PZ_OK) goto done;
    pz_mat_scale(L2, -1.0);
    if ((st = pz_mat_set_block(c, k->Cc, 0, n, L2)) != PZ_OK) goto done;
    pz_mat_free(c, &T);
    /* Dc = -L1 Lest */
    if ((st = pz_mat_mul(c, 0, 0, L1, Lest, &k->Dc)) != PZ_OK) goto done;
    pz_mat_scale(k->Dc, -1.0);
    /* A0 = [Phi (I - Lest C), 0; 0, Phi_a] */
    if ((st = pz_mat_new(c, ns, ns, &k->A0)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 0, 0, Phi, IKC, &PhiIKC)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, k->A0, 0, 0, PhiIKC)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, k->A0, n, n, Phi_a)) != PZ_OK) goto done;
    /* B0 = [Phi Lest; Gamma_a] */
    if ((st = pz_mat_new(c, ns, ny, &k->B0)) != PZ_OK) goto done;
    if ((st = pz_mat_mul(c, 0, 0, Phi, Lest, &PhiL)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, k->B0, 0, 0, PhiL)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, k->B0, n, 0, Gamma_a)) != PZ_OK) goto done;
    /* Bcu = [Gamma; 0] */
    if ((st = pz_mat_new(c, ns, nu, &k->Bcu)) != PZ_OK) goto done;
    if ((st = pz_mat_set_block(c, k->Bcu, 0, 0, Gamma)) != PZ_OK) goto done;
    /* Ac = A0 + Bcu Cc, Bc = B0 + Bcu Dc */
    if ((st = pz_mat_dup(c, k->A0, &k->Ac)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 0, 0, 1.0, k->Bcu, k->Cc, 1.0, k->Ac)) != PZ_OK)
        goto done;
    if ((st = pz_mat_dup(c, k->B0, &k->Bc)) != PZ_OK) goto done;
    if ((st = pz_mat_gemm(c, 0, 0, 1.0, k->Bcu, k->Dc, 1.0, k->Bc)) != PZ_OK)
        goto done;
    *kout = k;
    k = NULL;
done:
    dsn_controller_free(c, &k);
    pz_mat_free(c, &IKC);
    pz_mat_free(c, &L1);
    pz_mat_free(c, &L2);
    pz_mat_free(c, &T);
    pz_mat_free(c, &PhiIKC);
    pz_mat_free(c, &PhiL);
    return st;
}
