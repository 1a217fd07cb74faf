/* rt_plant.c: truth-model loading, frequency perturbation and the exactly
 * discretized plant (see runtime/rt_plant.h).
 *
 * Method: zero-order hold by the Van Loan block exponential (paper eq.
 * 2.1-2.2), computed by the design module's scaling-and-squaring Pade
 * exponential (dsn_zoh).  The step is plain loops; Phi is applied through
 * its exact nonzeros (a modal model's Phi has 4 per mode, so the step is
 * O(nx) rather than O(nx^2); skipping exact zeros gives the same bits as
 * the dense column sweep), Gamma, Eps, C, D, F densely.
 * Failure modes: unreadable or mis-sized matrices (PZ_ERR_INPUT naming the
 * file), a non-modal A for a perturbation, errors of the exponential.
 */
#include "runtime/rt_plant.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "core/mm.h"
#include "design/expm.h"

void rt_model_free(pz_ctx *c, rt_model **mp)
{
    rt_model *m;
    if (mp == NULL || *mp == NULL) return;
    m = *mp;
    pz_mat_free(c, &m->A);
    pz_mat_free(c, &m->B);
    pz_mat_free(c, &m->E);
    pz_mat_free(c, &m->C);
    pz_mat_free(c, &m->D);
    pz_mat_free(c, &m->F);
    pz_mat_free(c, &m->Cm);
    pz_free(c, m);
    *mp = NULL;
}

/* Read dir/name.mtx into *A; when optional and absent, *A stays NULL. */
static int rt_read(pz_ctx *c, const char *dir, const char *name, int optional,
                   pz_mat **A, char *path, size_t size)
{
    snprintf(path, size, "%s/%s.mtx", dir, name);
    *A = NULL;
    if (optional && access(path, F_OK) != 0) return PZ_OK;
    return pz_mm_read_dense(c, path, A);
}

static int rt_dims(pz_ctx *c, const char *path, const pz_mat *X, int m, int n)
{
    if (X->m != m || X->n != n)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: is %d x %d, expected %d x %d "
                        "(from A, B, E and C)", path, X->m, X->n, m, n);
    if (!pz_mat_all_finite(X))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: has a non-finite entry", path);
    return PZ_OK;
}

int rt_model_load(pz_ctx *c, const char *dir, rt_model **mp)
{
    rt_model *m = NULL;
    char path[4096];
    int st;
    *mp = NULL;
    m = (rt_model *)pz_calloc(c, 1, sizeof(*m));
    if (m == NULL) return PZ_ERR_NOMEM;
    if ((st = rt_read(c, dir, "A", 0, &m->A, path, sizeof path)) != PZ_OK)
        goto done;
    if (m->A->m != m->A->n) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: is %d x %d, must be square",
                      path, m->A->m, m->A->n);
        goto done;
    }
    m->nx = m->A->n;
    if ((st = rt_dims(c, path, m->A, m->nx, m->nx)) != PZ_OK) goto done;
    if ((st = rt_read(c, dir, "B", 0, &m->B, path, sizeof path)) != PZ_OK)
        goto done;
    m->nu = m->B->n;
    if ((st = rt_dims(c, path, m->B, m->nx, m->nu)) != PZ_OK) goto done;
    if ((st = rt_read(c, dir, "E", 0, &m->E, path, sizeof path)) != PZ_OK)
        goto done;
    m->nw = m->E->n;
    if ((st = rt_dims(c, path, m->E, m->nx, m->nw)) != PZ_OK) goto done;
    if ((st = rt_read(c, dir, "C", 0, &m->C, path, sizeof path)) != PZ_OK)
        goto done;
    m->ny = m->C->m;
    if ((st = rt_dims(c, path, m->C, m->ny, m->nx)) != PZ_OK) goto done;
    if ((st = rt_read(c, dir, "D", 1, &m->D, path, sizeof path)) != PZ_OK)
        goto done;
    if (m->D == NULL) {
        if ((st = pz_mat_new(c, m->ny, m->nu, &m->D)) != PZ_OK) goto done;
    } else if ((st = rt_dims(c, path, m->D, m->ny, m->nu)) != PZ_OK) {
        goto done;
    }
    if ((st = rt_read(c, dir, "F", 1, &m->F, path, sizeof path)) != PZ_OK)
        goto done;
    if (m->F == NULL) {
        if ((st = pz_mat_new(c, m->ny, m->nw, &m->F)) != PZ_OK) goto done;
    } else if ((st = rt_dims(c, path, m->F, m->ny, m->nw)) != PZ_OK) {
        goto done;
    }
    if ((st = rt_read(c, dir, "Cm", 1, &m->Cm, path, sizeof path)) != PZ_OK)
        goto done;
    if (m->Cm == NULL) {
        if ((st = pz_mat_new(c, 0, m->nx, &m->Cm)) != PZ_OK) goto done;
    } else if ((st = rt_dims(c, path, m->Cm, m->Cm->m, m->nx)) != PZ_OK) {
        goto done;
    }
    m->nm = m->Cm->m;
done:
    if (st != PZ_OK)
        rt_model_free(c, &m);
    else
        *mp = m;
    return st;
}

int rt_model_perturb(pz_ctx *c, rt_model *m, double p)
{
    int n = m->nx / 2, i, j;
    const pz_mat *A = m->A;
    if (!(fabs(p) < 0.5))
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim.perturb = %g: the relative "
                        "frequency change must be in (-0.5, 0.5)", p);
    if (p == 0.0) return PZ_OK;
    if (m->nx % 2 != 0)
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim.perturb: A is not modal (odd "
                        "order %d)", m->nx);
    /* A = [0 I; -Omega -Delta], Omega and Delta diagonal */
    for (j = 0; j < m->nx; j++)
        for (i = 0; i < m->nx; i++) {
            double a = PZ_AT(A, i, j), want;
            int ok;
            if (i < n)
                want = (j == i + n) ? 1.0 : 0.0;
            else
                want = (j == i - n || j == i) ? a : 0.0;
            ok = (a == want);
            if (!ok)
                return PZ_ERROR(c, PZ_ERR_INPUT, "sim.perturb: A is not "
                                "modal ([0 I; -Omega -Delta] with diagonal "
                                "Omega, Delta): entry (%d,%d) = %g", i + 1,
                                j + 1, a);
        }
    for (i = 0; i < n; i++) {
        PZ_AT(m->A, n + i, i) *= (1.0 + p) * (1.0 + p);   /* -w^2        */
        PZ_AT(m->A, n + i, n + i) *= (1.0 + p);           /* -2 zeta w   */
    }
    return PZ_OK;
}

void rt_plant_free(pz_ctx *c, rt_plant **pp)
{
    rt_plant *p;
    if (pp == NULL || *pp == NULL) return;
    p = *pp;
    pz_mat_free(c, &p->Phi);
    pz_mat_free(c, &p->Gamma);
    pz_mat_free(c, &p->Eps);
    pz_mat_free(c, &p->C);
    pz_mat_free(c, &p->D);
    pz_mat_free(c, &p->F);
    pz_mat_free(c, &p->Cm);
    pz_free(c, p->x);
    pz_free(c, p->u);
    pz_free(c, p->tmp);
    pz_free(c, p->phi_p);
    pz_free(c, p->phi_i);
    pz_free(c, p->phi_x);
    pz_free(c, p);
    *pp = NULL;
}

int rt_plant_new(pz_ctx *c, const rt_model *m, double T, int substeps,
                 rt_plant **pp)
{
    rt_plant *p = NULL;
    int st;
    *pp = NULL;
    if (!(T > 0.0) || !isfinite(T))
        return PZ_ERROR(c, PZ_ERR_INPUT, "sample time T = %g s: must be > 0 "
                        "and finite", T);
    if (substeps < 1 || substeps > 1000)
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim.substeps = %d: must be in "
                        "[1, 1000]", substeps);
    p = (rt_plant *)pz_calloc(c, 1, sizeof(*p));
    if (p == NULL) return PZ_ERR_NOMEM;
    p->nx = m->nx;
    p->nu = m->nu;
    p->nw = m->nw;
    p->ny = m->ny;
    p->nm = m->nm;
    p->substeps = substeps;
    p->T = T;
    p->h = T / substeps;
    st = dsn_zoh(c, m->A, m->B, m->E, p->h, &p->Phi, &p->Gamma, &p->Eps);
    if (st == PZ_OK) st = pz_mat_dup(c, m->C, &p->C);
    if (st == PZ_OK) st = pz_mat_dup(c, m->D, &p->D);
    if (st == PZ_OK) st = pz_mat_dup(c, m->F, &p->F);
    if (st == PZ_OK) st = pz_mat_dup(c, m->Cm, &p->Cm);
    if (st == PZ_OK) {
        p->x = (double *)pz_calloc(c, (size_t)p->nx + 1, sizeof(double));
        p->u = (double *)pz_calloc(c, (size_t)p->nu + 1, sizeof(double));
        p->tmp = (double *)pz_calloc(c, (size_t)p->nx + 1, sizeof(double));
        if (p->x == NULL || p->u == NULL || p->tmp == NULL) st = PZ_ERR_NOMEM;
    }
    if (st == PZ_OK) {     /* compress Phi's exact nonzeros by column */
        int i, j, nz = 0;
        for (i = 0; i < p->nx * p->nx; i++) nz += p->Phi->x[i] != 0.0;
        p->phi_p = (int *)pz_malloc(c, (size_t)p->nx + 1, sizeof(int));
        p->phi_i = (int *)pz_malloc(c, (size_t)nz + 1, sizeof(int));
        p->phi_x = (double *)pz_malloc(c, (size_t)nz + 1, sizeof(double));
        if (p->phi_p == NULL || p->phi_i == NULL || p->phi_x == NULL) {
            st = PZ_ERR_NOMEM;
        } else {
            nz = 0;
            for (j = 0; j < p->nx; j++) {
                p->phi_p[j] = nz;
                for (i = 0; i < p->nx; i++)
                    if (PZ_AT(p->Phi, i, j) != 0.0) {
                        p->phi_i[nz] = i;
                        p->phi_x[nz++] = PZ_AT(p->Phi, i, j);
                    }
            }
            p->phi_p[p->nx] = nz;
        }
    }
    if (st == PZ_OK && (!pz_mat_all_finite(p->Phi)
                        || !pz_mat_all_finite(p->Gamma)))
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "plant discretization: non-finite "
                      "Phi or Gamma (T = %g s)", p->h);
    if (st != PZ_OK)
        rt_plant_free(c, &p);
    else
        *pp = p;
    return st;
}

void rt_plant_reset(rt_plant *p)
{
    memset(p->x, 0, (size_t)p->nx * sizeof(double));
    memset(p->u, 0, (size_t)p->nu * sizeof(double));
}

void rt_plant_sample(const rt_plant *p, const double *w, double *y, double *m)
{
    int i, j;
    const int nx = p->nx;
    for (i = 0; i < p->ny; i++) {
        double s = 0.0;
        for (j = 0; j < nx; j++) s += PZ_AT(p->C, i, j) * p->x[j];
        for (j = 0; j < p->nu; j++) s += PZ_AT(p->D, i, j) * p->u[j];
        if (w != NULL)
            for (j = 0; j < p->nw; j++) s += PZ_AT(p->F, i, j) * w[j];
        y[i] = s;                          /* y = C x + D u[k-1] + F w */
    }
    if (m != NULL)
        for (i = 0; i < p->nm; i++) {
            double s = 0.0;
            for (j = 0; j < nx; j++) s += PZ_AT(p->Cm, i, j) * p->x[j];
            m[i] = s;                      /* m = Cm x */
        }
}

void rt_plant_hold(rt_plant *p, const double *u)
{
    memcpy(p->u, u, (size_t)p->nu * sizeof(double));
}

void rt_plant_step(rt_plant *p, const double *ws)
{
    const int nx = p->nx, nu = p->nu, nw = p->nw;
    int i, j;
    double *x = p->x, *t = p->tmp;
    for (i = 0; i < nx; i++) t[i] = 0.0;
    for (j = 0; j < nx; j++) {             /* t = Phi_h x (nonzeros only) */
        const double xj = x[j];
        int k;
        if (xj == 0.0) continue;
        for (k = p->phi_p[j]; k < p->phi_p[j + 1]; k++)
            t[p->phi_i[k]] += p->phi_x[k] * xj;
    }
    for (j = 0; j < nu; j++) {             /* + Gamma_h u */
        const double uj = p->u[j];
        const double *col = p->Gamma->x + (size_t)j * (size_t)nx;
        if (uj == 0.0) continue;
        for (i = 0; i < nx; i++) t[i] += col[i] * uj;
    }
    if (ws != NULL)
        for (j = 0; j < nw; j++) {         /* + Eps_h w */
            const double wj = ws[j];
            const double *col = p->Eps->x + (size_t)j * (size_t)nx;
            if (wj == 0.0) continue;
            for (i = 0; i < nx; i++) t[i] += col[i] * wj;
        }
    memcpy(x, t, (size_t)nx * sizeof(double));
}

void rt_plant_advance(rt_plant *p, const double *w)
{
    int s;
    for (s = 0; s < p->substeps; s++)
        rt_plant_step(p, w != NULL ? w + (size_t)s * (size_t)p->nw : NULL);
}
