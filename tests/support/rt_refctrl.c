/* rt_refctrl.c: the reference double controller (see rt_refctrl.h). */
#include "rt_refctrl.h"

#include <stdio.h>
#include <string.h>

#include "core/mm.h"

void rt_refctrl_free(pz_ctx *c, rt_refctrl **rp)
{
    rt_refctrl *r;
    if (rp == NULL || *rp == NULL) return;
    r = *rp;
    pz_mat_free(c, &r->Ac);
    pz_mat_free(c, &r->Bc);
    pz_mat_free(c, &r->Cc);
    pz_mat_free(c, &r->Dc);
    pz_mat_free(c, &r->Bcu);
    pz_free(c, r->s);
    pz_free(c, r->s_new);
    pz_free(c, r->u);
    pz_free(c, r);
    *rp = NULL;
}

int rt_refctrl_load(pz_ctx *c, const char *dir, rt_refctrl **rp)
{
    rt_refctrl *r;
    char path[4096];
    int st = PZ_OK;
    *rp = NULL;
    r = (rt_refctrl *)pz_calloc(c, 1, sizeof(*r));
    if (r == NULL) return PZ_ERR_NOMEM;
#define RT_LOAD(name, field)                                              \
    if (st == PZ_OK) {                                                    \
        snprintf(path, sizeof path, "%s/%s.mtx", dir, name);              \
        st = pz_mm_read_dense(c, path, &r->field);                        \
    }
    RT_LOAD("Ac", Ac) RT_LOAD("Bc", Bc) RT_LOAD("Cc", Cc) RT_LOAD("Dc", Dc)
    RT_LOAD("Bcu", Bcu)
#undef RT_LOAD
    if (st == PZ_OK) {
        r->nx = r->Ac->m;
        r->ny = r->Bc->n;
        r->nu = r->Cc->m;
        if (r->Ac->n != r->nx || r->Bc->m != r->nx || r->Cc->n != r->nx
            || r->Dc->m != r->nu || r->Dc->n != r->ny || r->Bcu->m != r->nx
            || r->Bcu->n != r->nu)
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: controller sizes do not "
                          "match", dir);
    }
    if (st == PZ_OK) {
        r->s = (double *)pz_calloc(c, (size_t)r->nx + 1, sizeof(double));
        r->s_new = (double *)pz_calloc(c, (size_t)r->nx + 1, sizeof(double));
        r->u = (double *)pz_calloc(c, (size_t)r->nu + 1, sizeof(double));
        if (r->s == NULL || r->s_new == NULL || r->u == NULL)
            st = PZ_ERR_NOMEM;
    }
    if (st != PZ_OK)
        rt_refctrl_free(c, &r);
    else
        *rp = r;
    return st;
}

void rt_refctrl_reset(rt_refctrl *r)
{
    memset(r->s, 0, (size_t)r->nx * sizeof(double));
    memset(r->u, 0, (size_t)r->nu * sizeof(double));
}

void rt_refctrl_output(rt_refctrl *r, const double *y, double *u)
{
    int i, j;
    for (i = 0; i < r->nu; i++) {
        double v = 0.0;
        for (j = 0; j < r->nx; j++) v += PZ_AT(r->Cc, i, j) * r->s[j];
        for (j = 0; j < r->ny; j++) v += PZ_AT(r->Dc, i, j) * y[j];
        r->u[i] = v;                              /* u = Cc s + Dc y */
        u[i] = v;
    }
}

void rt_refctrl_update(rt_refctrl *r, const double *y, const double *u_app)
{
    int i, j;
    for (i = 0; i < r->nx; i++) {
        double v = 0.0;
        for (j = 0; j < r->nx; j++) v += PZ_AT(r->Ac, i, j) * r->s[j];
        for (j = 0; j < r->ny; j++) v += PZ_AT(r->Bc, i, j) * y[j];
        for (j = 0; j < r->nu; j++)
            v += PZ_AT(r->Bcu, i, j) * (u_app[j] - r->u[j]);
        r->s_new[i] = v;        /* s+ = Ac s + Bc y + Bcu (u_app - u) */
    }
    memcpy(r->s, r->s_new, (size_t)r->nx * sizeof(double));
}

static void ops_reset(void *s) { rt_refctrl_reset((rt_refctrl *)s); }
static void ops_output(void *s, const double *y, double *u)
{
    rt_refctrl_output((rt_refctrl *)s, y, u);
}
static void ops_update(void *s, const double *y, const double *u)
{
    rt_refctrl_update((rt_refctrl *)s, y, u);
}

void rt_refctrl_ops(rt_refctrl *r, rt_ctrl *ops)
{
    ops->s = r;
    ops->ny = r->ny;
    ops->nu = r->nu;
    ops->reset = ops_reset;
    ops->output = ops_output;
    ops->update = ops_update;
    ops->status = NULL;
    ops->reset_mask = 0;
}
