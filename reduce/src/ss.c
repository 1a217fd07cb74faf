/* ss.c: modal damping and the state-space model (1.6)-(1.8) with the
 * optional static correction; see reduce/ss.h for the equations.
 *
 * Workspace: Phi' Bu, Phi' Ew, Cy Phi, Cm Phi (small), Dd Phi (n x r) for
 * matrix damping; with the static correction one factorization (K, or
 * K - s M for a free structure) and G [Bu Ew] (n x (nu + nw)).
 * Failure modes: see rd_ss_build.
 */
#include <math.h>
#include <string.h>

#include "reduce/ss.h"
#include "rd_internal.h"

void rd_ss_opts_init(rd_ss_opts *o)
{
    memset(o, 0, sizeof *o);
    o->damping = RD_DAMP_ZETA;
    o->zeta = 0.01;
}

void rd_ss_free(pz_ctx *c, rd_ss **ss)
{
    if (ss == NULL || *ss == NULL) return;
    pz_mat_free(c, &(*ss)->A);
    pz_mat_free(c, &(*ss)->B);
    pz_mat_free(c, &(*ss)->E);
    pz_mat_free(c, &(*ss)->C);
    pz_mat_free(c, &(*ss)->D);
    pz_mat_free(c, &(*ss)->F);
    pz_mat_free(c, &(*ss)->Cm);
    pz_mat_free(c, &(*ss)->Delta);
    pz_free(c, (*ss)->zeta);
    PZ_FREE(c, ss);
}

static int rd_ok_ratio(double z) { return isfinite(z) && z >= 0.0; }

/* G X for the columns of X (n x k): (K - s M)^{-1} X - Phi (Omega - s)^{-1}
 * Phi' X; s = 0 uses K alone.  *GX new. */
static int rd_residual_flex(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                            const rd_modes *md, double s, const pz_mat *X,
                            pz_mat **GX)
{
    int st = PZ_OK, n = md->n, k = X->n, r = md->r;
    int64_t bad = -1;
    pz_sparse *As = NULL;
    rd_factor *F = NULL;
    pz_mat *PX = NULL;

    *GX = NULL;
    for (int i = 0; i < r; i++)
        if (!(md->lambda[i] - s > 0.0)) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "mode %d has omega^2 = %g: a"
                          " rigid-body mode, but the static correction uses"
                          " K itself; declare the structure free",
                          md->number[i], md->lambda[i]);
            goto done;
        }
    if (s != 0.0) st = rd_shifted_new(c, K, M, s, &As);
    if (st != PZ_OK) goto done;
    st = rd_factor_new(c, s != 0.0 ? As : K, &F, &bad);
    if (st == PZ_ERR_NUMERIC) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "static correction: %s is not positive"
                      " definite at DOF %lld%s", s != 0.0 ? "K - sigma M" : "K",
                      (long long)bad + 1, s != 0.0 ? "" : " (a free or"
                      " under-supported structure: declare it free)");
        goto done;
    }
    if (st != PZ_OK) goto done;
    st = pz_mat_new(c, n, k, GX);
    if (st != PZ_OK) goto done;
    for (int j = 0; j < k; j++) {                /* (K - s M)^{-1} x_j      */
        st = rd_factor_solve(F, &PZ_AT(X, 0, j), &PZ_AT(*GX, 0, j), 1);
        if (st != PZ_OK) goto done;
    }
    st = pz_mat_mul(c, 1, 0, md->Phi, X, &PX);   /* Phi' X (r x k)          */
    if (st != PZ_OK) goto done;
    for (int j = 0; j < k; j++)
        for (int i = 0; i < r; i++)
            PZ_AT(PX, i, j) /= md->lambda[i] - s; /* (Omega - s)^{-1} Phi' X */
    st = pz_mat_gemm(c, 0, 0, -1.0, md->Phi, PX, 1.0, *GX);
done:
    if (st != PZ_OK) pz_mat_free(c, GX);
    rd_sparse_free(c, &As);
    rd_factor_free(c, &F);
    pz_mat_free(c, &PX);
    return st;
}

static int rd_check_dense(pz_ctx *c, const pz_mat *X, int rows, int cols,
                          const char *what)
{
    if (X == NULL) return PZ_OK;
    if ((rows >= 0 && X->m != rows) || (cols >= 0 && X->n != cols))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s is %d x %d, expected %d x %d",
                        what, X->m, X->n, rows >= 0 ? rows : X->m,
                        cols >= 0 ? cols : X->n);
    if (!pz_mat_all_finite(X))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s has a non-finite entry", what);
    return PZ_OK;
}

int rd_ss_build(pz_ctx *c, const pz_sparse *K, const pz_sparse *M,
                const rd_modes *md, const pz_mat *Bu, const pz_mat *Ew,
                const pz_mat *Cy, const pz_mat *Cm, const rd_ss_opts *o,
                rd_ss **out)
{
    int st = PZ_OK, n, r;
    rd_ss *S = NULL;
    pz_mat *PB = NULL, *PE = NULL, *CP = NULL, *MP = NULL, *DP = NULL;
    pz_mat *X = NULL, *GX = NULL, *T = NULL;

    *out = NULL;
    if (md == NULL || md->Phi == NULL || Bu == NULL || Cy == NULL)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "missing modes, Bu or Cy");
    n = md->n;
    r = md->r;
    st = rd_check_dense(c, Bu, n, -1, "Bu");
    if (st == PZ_OK) st = rd_check_dense(c, Ew, n, -1, "Ew");
    if (st == PZ_OK) st = rd_check_dense(c, Cy, -1, n, "Cy");
    if (st == PZ_OK) st = rd_check_dense(c, Cm, -1, n, "Cm");
    if (st != PZ_OK) return st;
    if (o->damping == RD_DAMP_ZETA && !rd_ok_ratio(o->zeta))
        return PZ_ERROR(c, PZ_ERR_INPUT, "damping ratio %g: must be >= 0",
                        o->zeta);
    if (o->damping == RD_DAMP_ZETAS) {
        if (o->nzetas != r || o->zetas == NULL)
            return PZ_ERROR(c, PZ_ERR_INPUT, "%d damping ratios for %d modes",
                            o->nzetas, r);
        for (int i = 0; i < r; i++)
            if (!rd_ok_ratio(o->zetas[i]))
                return PZ_ERROR(c, PZ_ERR_INPUT, "damping ratio %d is %g: must"
                                " be >= 0", i + 1, o->zetas[i]);
    }
    if (o->damping == RD_DAMP_MATRIX) {
        if (o->Dd == NULL)
            return PZ_ERROR(c, PZ_ERR_INPUT, "matrix damping asked, but there"
                            " is no damping matrix Dd");
        st = rd_sparse_check(c, o->Dd, "Dd");
        if (st == PZ_OK && o->Dd->n != n)
            st = PZ_ERROR(c, PZ_ERR_INPUT, "Dd is %d x %d, the model has %d"
                          " DOFs", o->Dd->n, o->Dd->n, n);
        if (st != PZ_OK) return st;
    }
    if (o->static_correction && (K == NULL || (o->free && M == NULL)))
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "static correction without K/M");

    S = (rd_ss *)pz_calloc(c, 1, sizeof *S);
    if (S == NULL) { st = PZ_ERR_NOMEM; goto done; }
    S->r = r;
    S->nx = 2 * r;
    S->nu = Bu->n;
    S->nw = Ew ? Ew->n : 0;
    S->ny = Cy->m;
    S->nm = Cm ? Cm->m : 0;
    st = pz_mat_new(c, S->nx, S->nx, &S->A);
    if (st == PZ_OK) st = pz_mat_new(c, S->nx, S->nu, &S->B);
    if (st == PZ_OK) st = pz_mat_new(c, S->nx, S->nw, &S->E);
    if (st == PZ_OK) st = pz_mat_new(c, S->ny, S->nx, &S->C);
    if (st == PZ_OK) st = pz_mat_new(c, S->ny, S->nu, &S->D);
    if (st == PZ_OK) st = pz_mat_new(c, S->ny, S->nw, &S->F);
    if (st == PZ_OK) st = pz_mat_new(c, S->nm, S->nx, &S->Cm);
    if (st == PZ_OK) st = pz_mat_new(c, r, r, &S->Delta);
    if (st != PZ_OK) goto done;
    S->zeta = (double *)pz_calloc(c, (size_t)r, sizeof(double));
    if (S->zeta == NULL) { st = PZ_ERR_NOMEM; goto done; }

    /* Delta (1.3) */
    if (o->damping == RD_DAMP_MATRIX) {
        st = pz_mat_new(c, n, r, &DP);
        if (st != PZ_OK) goto done;
        for (int j = 0; j < r; j++)
            rd_sparse_mv(o->Dd, &PZ_AT(md->Phi, 0, j), &PZ_AT(DP, 0, j));
        st = pz_mat_gemm(c, 1, 0, 1.0, md->Phi, DP, 0.0, S->Delta);
        if (st != PZ_OK) goto done;
        for (int j = 0; j < r; j++)                   /* symmetrize */
            for (int i = j + 1; i < r; i++) {
                double a = 0.5 * (PZ_AT(S->Delta, i, j) + PZ_AT(S->Delta, j, i));
                PZ_AT(S->Delta, i, j) = PZ_AT(S->Delta, j, i) = a;
            }
    } else {
        for (int i = 0; i < r; i++) {
            double z = o->damping == RD_DAMP_ZETA ? o->zeta : o->zetas[i];
            double w = sqrt(md->lambda[i] > 0.0 ? md->lambda[i] : 0.0);
            PZ_AT(S->Delta, i, i) = 2.0 * z * w;     /* 2 zeta_i omega_i */
        }
    }
    for (int i = 0; i < r; i++) {
        double w = sqrt(md->lambda[i] > 0.0 ? md->lambda[i] : 0.0);
        S->zeta[i] = w > 0.0 ? PZ_AT(S->Delta, i, i) / (2.0 * w) : 0.0;
    }

    /* A = [0 I; -Omega -Delta] (1.6) */
    for (int i = 0; i < r; i++) {
        PZ_AT(S->A, i, r + i) = 1.0;
        PZ_AT(S->A, r + i, i) = -md->lambda[i];
        for (int j = 0; j < r; j++)
            PZ_AT(S->A, r + i, r + j) = -PZ_AT(S->Delta, i, j);
    }
    /* B = [0; Phi' Bu], E = [0; Phi' Ew] */
    st = pz_mat_mul(c, 1, 0, md->Phi, Bu, &PB);
    if (st != PZ_OK) goto done;
    if (r > 0 && S->nu > 0) st = pz_mat_set_block(c, S->B, r, 0, PB);
    if (st != PZ_OK) goto done;
    if (S->nw > 0) {
        st = pz_mat_mul(c, 1, 0, md->Phi, Ew, &PE);
        if (st == PZ_OK && r > 0) st = pz_mat_set_block(c, S->E, r, 0, PE);
        if (st != PZ_OK) goto done;
    }
    /* C = [Cy Phi, 0], Cm = [Cm Phi, 0] (1.8) */
    st = pz_mat_mul(c, 0, 0, Cy, md->Phi, &CP);
    if (st == PZ_OK && r > 0 && S->ny > 0) st = pz_mat_set_block(c, S->C, 0, 0, CP);
    if (st != PZ_OK) goto done;
    if (S->nm > 0) {
        st = pz_mat_mul(c, 0, 0, Cm, md->Phi, &MP);
        if (st == PZ_OK && r > 0) st = pz_mat_set_block(c, S->Cm, 0, 0, MP);
        if (st != PZ_OK) goto done;
    }

    /* Static correction: D = Cy G Bu, F = Cy G Ew */
    if (o->static_correction) {
        double s = 0.0;
        if (o->free) s = o->sigma != 0.0 ? o->sigma : md->sigma;
        if (o->free && !(s < 0.0)) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "static correction of a free"
                          " structure: the shift %g must be negative", s);
            goto done;
        }
        st = pz_mat_new(c, n, S->nu + S->nw, &X);
        if (st != PZ_OK) goto done;
        memcpy(X->x, Bu->x, (size_t)n * (size_t)S->nu * sizeof(double));
        if (S->nw > 0)
            memcpy(X->x + (size_t)n * (size_t)S->nu, Ew->x,
                   (size_t)n * (size_t)S->nw * sizeof(double));
        st = rd_residual_flex(c, K, M, md, s, X, &GX);
        if (st != PZ_OK) goto done;
        st = pz_mat_mul(c, 0, 0, Cy, GX, &T);      /* Cy G [Bu Ew]          */
        if (st != PZ_OK) goto done;
        for (int j = 0; j < S->nu; j++)
            for (int i = 0; i < S->ny; i++) PZ_AT(S->D, i, j) = PZ_AT(T, i, j);
        for (int j = 0; j < S->nw; j++)
            for (int i = 0; i < S->ny; i++)
                PZ_AT(S->F, i, j) = PZ_AT(T, i, S->nu + j);
        S->static_correction = 1;
        S->sc_shift = s;
    }
    *out = S;
    S = NULL;
done:
    rd_ss_free(c, &S);
    pz_mat_free(c, &PB);
    pz_mat_free(c, &PE);
    pz_mat_free(c, &CP);
    pz_mat_free(c, &MP);
    pz_mat_free(c, &DP);
    pz_mat_free(c, &X);
    pz_mat_free(c, &GX);
    pz_mat_free(c, &T);
    return st;
}
