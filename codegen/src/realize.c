/* realize.c: real block-diagonal (modal) realization of the controller.
 *
 * Method (FIXEDPOINT.md, recipe steps 1-4; docs/codegen.md "Realization").
 * Ac = [A11 A12; 0 A22] (the internal model A22 = Phi_a is driven by y only,
 * and Bcu = [Gamma; 0] so Bcu Cc has zero internal-model rows).
 *   1. Real Schur form A11 = Q T Q' (LAPACKE_dgees, eigenvalues with
 *      |lambda| >= 1 ordered first).
 *   2. Decouple the internal model: T Y - Y A22 = -Q' A12 (dtrsyl; A22 is
 *      in Schur canonical form: 2x2 rotation blocks).  A22 stays exact.
 *   3. Block-diagonalize T: peel each diagonal block T11 off the rest T22
 *      with T11 X - X T22 = -T12 (dtrsyl), E = [I X; 0 I].
 *      When X would be large (||X||_max > CG_CLUSTER_XMAX: close
 *      eigenvalues, e.g. a close pair of plant modes, would make the
 *      similarity ill-conditioned) the next diagonal block is merged
 *      instead: a cluster block kept dense in its Schur form.
 *   4. Scale each 2x2 block to normal form [s w; -w s] (diagonal similarity).
 *   5. Each rotation block R(theta) becomes the magic circle
 *      M = [1 e; -e 1-e^2], e = 2 sin(theta/2), by R Tm = Tm M with
 *      Tm = [1 sin(theta/2); 0 cos(theta/2)].
 * So s = P z, P = [Q W, Q Y Tm; 0, Tm],
 *        P^-1 = [W^-1 Q', -W^-1 Y; 0, Tm^-1],
 * A = P^-1 Ac P (its blocks, made exactly normal / exactly M), B = P^-1 Bc,
 * G = P^-1 Bcu, C = Cc P, D = Dc.
 * Failure modes: structure not as the design fixes it (PZ_ERR_INPUT), Schur
 * failure or an estimator pole on a tone (PZ_ERR_NUMERIC).
 */
#include <complex.h>
#include <math.h>
#include <string.h>

#include <lapacke.h>

#include "codegen/cg.h"
#include "cg_internal.h"

void cg_real_free(pz_ctx *c, cg_real **r)
{
    if (!r || !*r)
        return;
    pz_free(c, (*r)->bstart);
    pz_free(c, (*r)->bkind);
    pz_free(c, (*r)->bunstable);
    pz_free(c, (*r)->e);
    pz_free(c, (*r)->theta);
    pz_mat_free(c, &(*r)->A);
    pz_mat_free(c, &(*r)->B);
    pz_mat_free(c, &(*r)->G);
    pz_mat_free(c, &(*r)->C);
    pz_mat_free(c, &(*r)->D);
    pz_mat_free(c, &(*r)->Bsat);
    pz_mat_free(c, &(*r)->P);
    PZ_FREE(c, r);
}

/* New empty realization with block arrays for up to nz blocks. */
static int real_alloc(pz_ctx *c, int nz, int ny, int nu, cg_real **out)
{
    cg_real *r = pz_calloc(c, 1, sizeof *r);
    int st = PZ_ERR_NOMEM;
    *out = NULL;
    if (!r)
        return PZ_ERR_NOMEM;
    r->nz = nz;
    r->ny = ny;
    r->nu = nu;
    r->bstart = pz_calloc(c, (size_t)nz + 1, sizeof(int));
    r->bkind = pz_calloc(c, (size_t)nz + 1, sizeof(int));
    r->bunstable = pz_calloc(c, (size_t)nz + 1, sizeof(int));
    r->e = pz_calloc(c, (size_t)nz + 1, sizeof(double));
    r->theta = pz_calloc(c, (size_t)nz + 1, sizeof(double));
    if (!r->bstart || !r->bkind || !r->bunstable || !r->e || !r->theta)
        goto done;
    if ((st = pz_mat_new(c, nz, nz, &r->A)) || (st = pz_mat_new(c, nz, ny, &r->B))
        || (st = pz_mat_new(c, nz, nu, &r->G))
        || (st = pz_mat_new(c, nu, nz, &r->C))
        || (st = pz_mat_new(c, nu, ny, &r->D))
        || (st = pz_mat_new(c, nz, ny, &r->Bsat))
        || (st = pz_mat_eye(c, nz, &r->P)))
        goto done;
    st = PZ_OK;
done:
    if (st)
        cg_real_free(c, &r);
    *out = r;
    return st;
}

int cg_real_from_blocks(pz_ctx *c, int nblk, const int *kind,
                        const double *blkA, const double *theta,
                        const pz_mat *B, const pz_mat *G, const pz_mat *C,
                        const pz_mat *D, cg_real **out)
{
    cg_real *r = NULL;
    int st, k, nz = 0, q = 0, i0;
    *out = NULL;
    if (nblk < 1 || !kind || !blkA || !B || !G || !C || !D)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "missing argument");
    for (k = 0; k < nblk; k++)
        nz += kind[k] == CG_BLK_REAL ? 1 : 2;
    if (B->m != nz || G->m != nz || C->n != nz || D->m != C->m
        || D->n != B->n || G->n != C->m)
        return PZ_ERROR(c, PZ_ERR_INPUT, "block controller: sizes of B %dx%d,"
                        " G %dx%d, C %dx%d, D %dx%d do not fit %d states",
                        B->m, B->n, G->m, G->n, C->m, C->n, D->m, D->n, nz);
    if ((st = real_alloc(c, nz, B->n, C->m, &r)))
        return st;
    r->nblk = nblk;
    for (k = 0; k < nblk; k++) {
        i0 = q;
        r->bstart[k] = i0;
        r->bkind[k] = kind[k];
        if (kind[k] == CG_BLK_REAL) {
            PZ_AT(r->A, i0, i0) = blkA[4 * k];
            r->bunstable[k] = fabs(blkA[4 * k]) >= 1.0;
            q += 1;
        } else if (kind[k] == CG_BLK_PAIR) {
            double s = blkA[4 * k], w = blkA[4 * k + 2];
            PZ_AT(r->A, i0, i0) = s;
            PZ_AT(r->A, i0, i0 + 1) = w;
            PZ_AT(r->A, i0 + 1, i0) = -w;
            PZ_AT(r->A, i0 + 1, i0 + 1) = s;
            r->bunstable[k] = hypot(s, w) >= 1.0;
            q += 2;
        } else {
            double th = theta ? theta[k] : 0.0, e = 2.0 * sin(0.5 * th);
            r->theta[k] = th;
            r->e[k] = e;
            PZ_AT(r->A, i0, i0) = 1.0;
            PZ_AT(r->A, i0, i0 + 1) = e;
            PZ_AT(r->A, i0 + 1, i0) = -e;
            PZ_AT(r->A, i0 + 1, i0 + 1) = 1.0 - e * e;
            q += 2;
        }
    }
    r->bstart[nblk] = nz;
    pz_mat_copy(c, B, r->B);
    pz_mat_copy(c, B, r->Bsat);
    for (k = 0; k < nblk; k++)
        if (kind[k] == CG_BLK_RESONATOR)
            for (q = r->bstart[k]; q < r->bstart[k] + 2; q++)
                for (i0 = 0; i0 < B->n; i0++)
                    PZ_AT(r->Bsat, q, i0) = 0.0;
    pz_mat_copy(c, G, r->G);
    pz_mat_copy(c, C, r->C);
    pz_mat_copy(c, D, r->D);
    r->cond_P = 1.0;
    *out = r;
    return PZ_OK;
}

static lapack_logical sel_unstable(const double *wr, const double *wi)
{
    return hypot(*wr, *wi) >= 1.0;
}

/* Check the design's structure (see cg_realize). */
static int check_design(pz_ctx *c, const cg_design *d)
{
    int nx, ny, nu, i, j, k, n;
    double na, tol;
    if (!d || !d->Ac || !d->Bc || !d->Cc || !d->Dc || !d->Bcu)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "missing controller matrix");
    nx = d->Ac->m;
    ny = d->Bc->n;
    nu = d->Cc->m;
    if (d->Ac->n != nx || d->Bc->m != nx || d->Cc->n != nx || d->Dc->m != nu
        || d->Dc->n != ny || d->Bcu->m != nx || d->Bcu->n != nu || nx < 1
        || ny < 1 || nu < 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "design: sizes Ac %dx%d Bc %dx%d "
                        "Cc %dx%d Dc %dx%d Bcu %dx%d are inconsistent",
                        d->Ac->m, d->Ac->n, d->Bc->m, d->Bc->n, d->Cc->m,
                        d->Cc->n, d->Dc->m, d->Dc->n, d->Bcu->m, d->Bcu->n);
    if (d->n_est < 0 || d->ntones < 0 || d->n_est + 2 * d->ntones != nx)
        return PZ_ERROR(c, PZ_ERR_INPUT, "design: partition estimator %d + "
                        "2 x %d tones does not match nx_ctrl = %d",
                        d->n_est, d->ntones, nx);
    if (!pz_mat_all_finite(d->Ac) || !pz_mat_all_finite(d->Bc)
        || !pz_mat_all_finite(d->Cc) || !pz_mat_all_finite(d->Dc)
        || !pz_mat_all_finite(d->Bcu))
        return PZ_ERROR(c, PZ_ERR_INPUT, "design: a controller matrix has "
                        "a NaN or Inf entry");
    n = d->n_est;
    na = pz_mat_norm_max(d->Ac);
    tol = 1e-13 * (na > 1.0 ? na : 1.0);
    for (j = 0; j < n; j++)
        for (i = n; i < nx; i++)
            if (fabs(PZ_AT(d->Ac, i, j)) > tol)
                return PZ_ERROR(c, PZ_ERR_INPUT, "design/Ac.mtx: entry (%d,%d)"
                                " = %.3g: the internal-model rows must not "
                                "depend on the estimator states", i + 1,
                                j + 1, PZ_AT(d->Ac, i, j));
    for (j = 0; j < nu; j++)
        for (i = n; i < nx; i++)
            if (PZ_AT(d->Bcu, i, j) != 0.0)
                return PZ_ERROR(c, PZ_ERR_INPUT, "design/Bcu.mtx: entry "
                                "(%d,%d) is not zero: the internal model "
                                "must not see the applied u", i + 1, j + 1);
    for (k = 0; k < d->ntones; k++) {
        int p = n + 2 * k;
        double th = d->theta[k], cs = cos(th), sn = sin(th);
        for (i = n; i < nx; i++)
            for (j = n; j < nx; j++) {
                double want = 0.0, got = PZ_AT(d->Ac, i, j);
                if (i != p && i != p + 1)
                    continue;
                if (i == j)
                    want = cs;
                else if (i == p && j == p + 1)
                    want = sn;
                else if (i == p + 1 && j == p)
                    want = -sn;
                if (fabs(got - want) > 1e-12)
                    return PZ_ERROR(c, PZ_ERR_INPUT, "design/Ac.mtx: entry "
                                    "(%d,%d) = %.17g is not the rotation "
                                    "block of tone %d (theta = %.17g), want "
                                    "%.17g", i + 1, j + 1, got, k + 1, th,
                                    want);
            }
    }
    if (d->T <= 0.0)
        return PZ_ERROR(c, PZ_ERR_INPUT, "design: sample time T = %g is not "
                        "positive", d->T);
    return PZ_OK;
}

/* Y = A * B for raw column-major arrays (small sizes, no BLAS needed). */
static void mm_raw(int m, int k, int n, const double *A, int lda,
                   const double *B, int ldb, double *Y, int ldy)
{
    int i, j, l;
    for (j = 0; j < n; j++)
        for (i = 0; i < m; i++) {
            double s = 0.0;
            for (l = 0; l < k; l++)
                s += A[i + (size_t)l * lda] * B[l + (size_t)j * ldb];
            Y[i + (size_t)j * ldy] = s;
        }
}

int cg_realize(pz_ctx *c, const cg_design *d, cg_real **out)
{
    return cg_realize_ex(c, d, CG_CLUSTER_XMAX, out);
}

int cg_realize_ex(pz_ctx *c, const cg_design *d, double xlim, cg_real **out)
{
    cg_real *r = NULL;
    double *T = NULL, *Q = NULL, *wr = NULL, *wi = NULL, *Y = NULL;
    double *W = NULL, *Wi = NULL, *X = NULL, *tmp = NULL;
    pz_mat *P = NULL, *Pi = NULL, *AP = NULL, *Afull = NULL;
    int st, nx, ny, nu, n, na, i, j, k, p, nb = 0;
    lapack_int sdim = 0, info;
    double scale, big = 0.0, anorm;

    *out = NULL;
    if ((st = check_design(c, d)))
        return st;
    nx = d->Ac->m;
    ny = d->Bc->n;
    nu = d->Cc->m;
    n = d->n_est;
    na = nx - n;
    if ((st = real_alloc(c, nx, ny, nu, &r)))
        return st;
    st = PZ_ERR_NOMEM;
    T = pz_calloc(c, (size_t)n * n + 1, sizeof(double));
    Q = pz_calloc(c, (size_t)n * n + 1, sizeof(double));
    W = pz_calloc(c, (size_t)n * n + 1, sizeof(double));
    Wi = pz_calloc(c, (size_t)n * n + 1, sizeof(double));
    wr = pz_calloc(c, (size_t)n + 1, sizeof(double));
    wi = pz_calloc(c, (size_t)n + 1, sizeof(double));
    Y = pz_calloc(c, (size_t)n * na + 1, sizeof(double));
    X = pz_calloc(c, (size_t)n * n + 1, sizeof(double));
    tmp = pz_calloc(c, (size_t)nx * nx + 1, sizeof(double));
    if (!T || !Q || !W || !Wi || !wr || !wi || !Y || !X || !tmp)
        goto done;
    if ((st = pz_mat_new(c, nx, nx, &P)) || (st = pz_mat_new(c, nx, nx, &Pi)))
        goto done;

    /* 1. A11 = Q T Q' */
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++)
            T[i + (size_t)j * n] = PZ_AT(d->Ac, i, j);
    if (n > 0) {
        info = LAPACKE_dgees(LAPACK_COL_MAJOR, 'V', 'S', sel_unstable, n, T,
                             n, &sdim, wr, wi, Q, n);
        if (info != 0) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "real Schur form of the "
                          "estimator block failed (dgees info %d)", (int)info);
            goto done;
        }
    }
    /* 2. T Y - Y A22 = -Q' A12 */
    if (n > 0 && na > 0) {
        double *A22 = tmp;   /* na x na */
        for (j = 0; j < na; j++)
            for (i = 0; i < n; i++) {
                double s = 0.0;
                for (k = 0; k < n; k++)
                    s += Q[k + (size_t)i * n] * PZ_AT(d->Ac, k, n + j);
                Y[i + (size_t)j * n] = -s;
            }
        for (j = 0; j < na; j++)
            for (i = 0; i < na; i++)
                A22[i + (size_t)j * na] = PZ_AT(d->Ac, n + i, n + j);
        info = LAPACKE_dtrsyl(LAPACK_COL_MAJOR, 'N', 'N', -1, n, na, T, n,
                              A22, na, Y, n, &scale);
        if (info != 0) {
            st = PZ_ERROR(c, PZ_ERR_NUMERIC, "decoupling the internal model"
                          " failed: an estimator pole is (nearly) a design "
                          "tone (dtrsyl info %d)", (int)info);
            goto done;
        }
        for (i = 0; i < n * na; i++)
            Y[i] /= scale;
    }
    /* 3. block-diagonalize T: W^-1 T W = blockdiag */
    for (i = 0; i < n; i++)
        W[i + (size_t)i * n] = Wi[i + (size_t)i * n] = 1.0;
    for (p = 0; p < n;) {
        int s = (p + 1 < n && T[p + 1 + (size_t)p * n] != 0.0) ? 2 : 1;
        int rest = n - p - s, a, b2, nsub = 1, q2;
        double xmax = 0.0;
        /* X (s x rest) = -T12, solved T11 X - X T22 = -T12; when X is
         * large (close eigenvalues: the similarity would be ill-
         * conditioned) the next diagonal block joins this one: a cluster
         * kept in its (well-conditioned, orthogonal) Schur form */
        for (;;) {
            rest = n - p - s;
            if (rest <= 0)
                break;
            for (j = 0; j < rest; j++)
                for (i = 0; i < s; i++)
                    X[i + (size_t)j * s] = -T[p + i + (size_t)(p + s + j) * n];
            info = LAPACKE_dtrsyl(LAPACK_COL_MAJOR, 'N', 'N', -1, s, rest,
                                  T + p + (size_t)p * n, n,
                                  T + (p + s) + (size_t)(p + s) * n, n, X, s,
                                  &scale);
            xmax = 0.0;
            if (info == 0)
                for (i = 0; i < s * rest; i++) {
                    X[i] /= scale;
                    xmax = fmax(xmax, fabs(X[i]));
                }
            if (info == 0 && xmax <= xlim)
                break;
            /* merge the next Schur block */
            q2 = p + s;
            if (s + 2 > CG_MAX_BLOCK) {
                st = PZ_ERROR(c, PZ_ERR_NUMERIC, "block-diagonalizing the "
                              "estimator: a cluster of close eigenvalues "
                              "larger than %d states", CG_MAX_BLOCK);
                goto done;
            }
            s += (q2 + 1 < n && T[q2 + 1 + (size_t)q2 * n] != 0.0) ? 2 : 1;
            nsub++;
        }
        r->bstart[nb] = p;
        r->bkind[nb] = nsub > 1 ? CG_BLK_CLUSTER
                       : s == 1 ? CG_BLK_REAL : CG_BLK_PAIR;
        r->bunstable[nb] = 0;
        for (i = p; i < p + s; i++)
            if (hypot(wr[i], wi[i]) >= 1.0)
                r->bunstable[nb] = 1;
        nb++;
        if (rest > 0) {
            for (j = 0; j < rest; j++)
                for (i = 0; i < s; i++)
                    T[p + i + (size_t)(p + s + j) * n] = 0.0;
            /* W = W E: W(:, p+s+j) += W(:, p..p+s-1) X(:, j) */
            for (j = 0; j < rest; j++)
                for (a = 0; a < n; a++) {
                    double sum = 0.0;
                    for (b2 = 0; b2 < s; b2++)
                        sum += W[a + (size_t)(p + b2) * n] * X[b2 + (size_t)j * s];
                    W[a + (size_t)(p + s + j) * n] += sum;
                }
            /* Wi = E^-1 Wi: Wi(p+i, :) -= X(i, :) Wi(p+s.., :) */
            for (a = 0; a < n; a++)
                for (i = 0; i < s; i++) {
                    double sum = 0.0;
                    for (j = 0; j < rest; j++)
                        sum += X[i + (size_t)j * s] * Wi[p + s + j + (size_t)a * n];
                    Wi[p + i + (size_t)a * n] -= sum;
                }
        }
        /* 4. normal form of a 2x2 block: scale the second state (a very
         * non-normal block, |c/b| far from 1, stays as it is: a cluster) */
        if (s == 2 && nsub == 1) {
            double bb = T[p + (size_t)(p + 1) * n], cc = T[p + 1 + (size_t)p * n];
            double dd = sqrt(fabs(cc / bb));
            if (dd > xlim || dd < 1.0 / xlim) {
                r->bkind[nb - 1] = CG_BLK_CLUSTER;
                dd = 1.0;
            }
            for (a = 0; a < n; a++) {
                W[a + (size_t)(p + 1) * n] *= dd;
                Wi[p + 1 + (size_t)a * n] /= dd;
            }
        }
        p += s;
    }
    /* 5. resonators */
    for (k = 0; k < d->ntones; k++) {
        r->bstart[nb] = n + 2 * k;
        r->bkind[nb] = CG_BLK_RESONATOR;
        r->theta[nb] = d->theta[k];
        r->e[nb] = 2.0 * sin(0.5 * d->theta[k]);
        nb++;
    }
    r->nblk = nb;
    r->bstart[nb] = nx;

    /* P = [Q W, Q Y Tm; 0, Tm], P^-1 = [W^-1 Q', -W^-1 Y; 0, Tm^-1] */
    mm_raw(n, n, n, Q, n, W, n, tmp, n);
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++)
            PZ_AT(P, i, j) = tmp[i + (size_t)j * n];
    for (k = 0; k < d->ntones; k++) {
        int q = n + 2 * k;
        double h = 0.5 * d->theta[k];
        PZ_AT(P, q, q) = 1.0;
        PZ_AT(P, q, q + 1) = sin(h);
        PZ_AT(P, q + 1, q + 1) = cos(h);
        PZ_AT(Pi, q, q) = 1.0;
        PZ_AT(Pi, q, q + 1) = -tan(h);
        PZ_AT(Pi, q + 1, q + 1) = 1.0 / cos(h);
    }
    /* upper right of P: Q Y Tm */
    if (n > 0 && na > 0) {
        double *QY = pz_calloc(c, (size_t)n * na, sizeof(double));
        if (!QY) {
            st = PZ_ERR_NOMEM;
            goto done;
        }
        mm_raw(n, n, na, Q, n, Y, n, QY, n);
        for (j = 0; j < na; j++)
            for (i = 0; i < n; i++) {
                double s = 0.0;
                for (k = 0; k < na; k++)
                    s += QY[i + (size_t)k * n] * PZ_AT(P, n + k, n + j);
                PZ_AT(P, i, n + j) = s;
            }
        pz_free(c, QY);
    }
    /* upper left of P^-1: W^-1 Q'; upper right: -W^-1 Y */
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) {
            double s = 0.0;
            for (k = 0; k < n; k++)
                s += Wi[i + (size_t)k * n] * Q[j + (size_t)k * n];
            PZ_AT(Pi, i, j) = s;
        }
    for (j = 0; j < na; j++)
        for (i = 0; i < n; i++) {
            double s = 0.0;
            for (k = 0; k < n; k++)
                s += Wi[i + (size_t)k * n] * Y[k + (size_t)j * n];
            PZ_AT(Pi, i, n + j) = -s;
        }

    /* A = P^-1 Ac P: read the blocks, check the rest is small */
    if ((st = pz_mat_mul(c, 0, 0, d->Ac, P, &AP))
        || (st = pz_mat_mul(c, 0, 0, Pi, AP, &Afull)))
        goto done;
    anorm = pz_mat_norm_max(Afull);
    for (k = 0; k < nb; k++) {
        int i0 = r->bstart[k], sz = r->bstart[k + 1] - i0;
        for (j = 0; j < nx; j++)
            for (i = 0; i < nx; i++)
                if (i >= i0 && i < i0 + sz && !(j >= i0 && j < i0 + sz)) {
                    double v = fabs(PZ_AT(Afull, i, j)) / anorm;
                    if (v > big)
                        big = v;
                }
        if (r->bkind[k] == CG_BLK_REAL) {
            PZ_AT(r->A, i0, i0) = PZ_AT(Afull, i0, i0);
        } else if (r->bkind[k] == CG_BLK_CLUSTER) {
            for (j = i0; j < i0 + sz; j++)
                for (i = i0; i < i0 + sz; i++)
                    PZ_AT(r->A, i, j) = PZ_AT(Afull, i, j);
        } else if (r->bkind[k] == CG_BLK_PAIR) {
            double s = 0.5 * (PZ_AT(Afull, i0, i0) + PZ_AT(Afull, i0 + 1, i0 + 1));
            double w = 0.5 * (PZ_AT(Afull, i0, i0 + 1) - PZ_AT(Afull, i0 + 1, i0));
            double dev = fabs(PZ_AT(Afull, i0, i0 + 1) + PZ_AT(Afull, i0 + 1, i0))
                         + fabs(PZ_AT(Afull, i0, i0) - PZ_AT(Afull, i0 + 1, i0 + 1));
            if (dev / anorm > big)
                big = dev / anorm;
            PZ_AT(r->A, i0, i0) = s;
            PZ_AT(r->A, i0, i0 + 1) = w;
            PZ_AT(r->A, i0 + 1, i0) = -w;
            PZ_AT(r->A, i0 + 1, i0 + 1) = s;
        } else {
            double e = r->e[k];
            PZ_AT(r->A, i0, i0) = 1.0;
            PZ_AT(r->A, i0, i0 + 1) = e;
            PZ_AT(r->A, i0 + 1, i0) = -e;
            PZ_AT(r->A, i0 + 1, i0 + 1) = 1.0 - e * e;
        }
    }
    r->offblock = big;
    if (big > 1e-8) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "block-diagonal form not reached: "
                      "off-block entries %.3g relative (ill-conditioned "
                      "eigenvectors)", big);
        goto done;
    }
    pz_mat_free(c, &AP);
    if ((st = pz_mat_mul(c, 0, 0, Pi, d->Bc, &AP)))
        goto done;
    pz_mat_copy(c, AP, r->B);
    pz_mat_free(c, &AP);
    {
        /* Bsat = P^-1 [Bc_est; 0]: the internal model held */
        pz_mat *Bz = NULL;
        if ((st = pz_mat_dup(c, d->Bc, &Bz)))
            goto done;
        for (j = 0; j < ny; j++)
            for (i = n; i < nx; i++)
                PZ_AT(Bz, i, j) = 0.0;
        st = pz_mat_mul(c, 0, 0, Pi, Bz, &AP);
        pz_mat_free(c, &Bz);
        if (st)
            goto done;
        pz_mat_copy(c, AP, r->Bsat);
        for (j = 0; j < ny; j++)
            for (i = n; i < nx; i++)
                PZ_AT(r->Bsat, i, j) = 0.0;     /* exactly, by structure */
        pz_mat_free(c, &AP);
    }
    if ((st = pz_mat_mul(c, 0, 0, Pi, d->Bcu, &AP)))
        goto done;
    pz_mat_copy(c, AP, r->G);
    for (i = n; i < nx; i++)      /* exactly zero by structure */
        for (j = 0; j < nu; j++)
            PZ_AT(r->G, i, j) = 0.0;
    pz_mat_free(c, &AP);
    if ((st = pz_mat_mul(c, 0, 0, d->Cc, P, &AP)))
        goto done;
    pz_mat_copy(c, AP, r->C);
    pz_mat_copy(c, d->Dc, r->D);
    pz_mat_copy(c, P, r->P);
    r->cond_P = pz_mat_norm_1(P) * pz_mat_norm_1(Pi);
    st = PZ_OK;
done:
    pz_free(c, T);
    pz_free(c, Q);
    pz_free(c, W);
    pz_free(c, Wi);
    pz_free(c, wr);
    pz_free(c, wi);
    pz_free(c, Y);
    pz_free(c, X);
    pz_free(c, tmp);
    pz_mat_free(c, &P);
    pz_mat_free(c, &Pi);
    pz_mat_free(c, &AP);
    pz_mat_free(c, &Afull);
    if (st)
        cg_real_free(c, &r);
    *out = r;
    return st;
}

/* H(z) = C (zI - A)^-1 B + D for the extended input [B G], [D 0];
 * H is nu x (ny+nu) column-major complex. */
static int freq_resp(pz_ctx *c, const pz_mat *A, const pz_mat *B,
                     const pz_mat *G, const pz_mat *C, const pz_mat *D,
                     double complex z, double complex *H)
{
    int n = A->m, ny = B->n, nu = G->n, ni = ny + nu, i, j, k, st = PZ_OK;
    double complex *M = pz_malloc(c, (size_t)n * n + 1, sizeof *M);
    double complex *R = pz_malloc(c, (size_t)n * ni + 1, sizeof *R);
    lapack_int *ipiv = pz_malloc(c, (size_t)n + 1, sizeof *ipiv);
    lapack_int info;
    if (!M || !R || !ipiv) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++)
            M[i + (size_t)j * n] = (i == j ? z : 0.0) - PZ_AT(A, i, j);
    for (j = 0; j < ni; j++)
        for (i = 0; i < n; i++)
            R[i + (size_t)j * n] = j < ny ? PZ_AT(B, i, j) : PZ_AT(G, i, j - ny);
    info = LAPACKE_zgesv(LAPACK_COL_MAJOR, n, ni, M, n, ipiv, R, n);
    if (info != 0) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "frequency response: singular at "
                      "z = %g%+gi", creal(z), cimag(z));
        goto done;
    }
    for (j = 0; j < ni; j++)
        for (i = 0; i < C->m; i++) {
            double complex s = j < ny ? PZ_AT(D, i, j) : 0.0;
            for (k = 0; k < n; k++)
                s += PZ_AT(C, i, k) * R[k + (size_t)j * n];
            H[i + (size_t)j * C->m] = s;
        }
done:
    pz_free(c, M);
    pz_free(c, R);
    pz_free(c, ipiv);
    return st;
}

int cg_real_check(pz_ctx *c, const cg_design *d, const cg_real *r,
                  int nfreq, double *err)
{
    int nu = r->nu, ni = r->ny + r->nu, k, t, i, st = PZ_OK;
    double complex *H1 = pz_malloc(c, (size_t)nu * ni, sizeof *H1);
    double complex *H2 = pz_malloc(c, (size_t)nu * ni, sizeof *H2);
    pz_mat *Bz = NULL;
    double worst = 0.0;
    *err = HUGE_VAL;
    if (!H1 || !H2) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    if ((st = pz_mat_dup(c, d->Bc, &Bz)))
        goto done;
    for (k = d->n_est; k < Bz->m; k++)
        for (i = 0; i < Bz->n; i++)
            PZ_AT(Bz, k, i) = 0.0;
    for (k = 0; k < nfreq; k++) {
        /* log grid from 1e-4 rad to 0.999 pi */
        double w = 1e-4 * pow(0.999 * M_PI / 1e-4, (double)k / (nfreq - 1));
        double n1 = 0.0, nd = 0.0;
        int skip = 0;
        for (t = 0; t < d->ntones; t++)
            if (fabs(w - d->theta[t]) < 1e-6)
                skip = 1;
        if (skip)
            continue;
        if ((st = freq_resp(c, d->Ac, d->Bc, d->Bcu, d->Cc, d->Dc, cexp(I * w), H1))
            || (st = freq_resp(c, r->A, r->B, r->G, r->C, r->D, cexp(I * w), H2)))
            goto done;
        for (i = 0; i < nu * ni; i++) {
            n1 += creal(H1[i] * conj(H1[i]));
            nd += creal((H1[i] - H2[i]) * conj(H1[i] - H2[i]));
        }
        /* the held internal model: [Bc_est; 0] against Bsat */
        if ((st = freq_resp(c, d->Ac, Bz, d->Bcu, d->Cc, d->Dc, cexp(I * w), H1))
            || (st = freq_resp(c, r->A, r->Bsat, r->G, r->C, r->D, cexp(I * w), H2)))
            goto done;
        for (i = 0; i < nu * r->ny; i++) {
            n1 += creal(H1[i] * conj(H1[i]));
            nd += creal((H1[i] - H2[i]) * conj(H1[i] - H2[i]));
        }
        if (n1 > 0.0 && sqrt(nd / n1) > worst)
            worst = sqrt(nd / n1);
    }
    *err = worst;
done:
    pz_mat_free(c, &Bz);
    pz_free(c, H1);
    pz_free(c, H2);
    return st;
}
