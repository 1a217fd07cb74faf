/* part.c: the model assembled in parts (fe/part.h).
 *
 * fe_layout_build repeats the front of fe_assemble (sections -> elements,
 * patches -> faces, supports -> fixed DOFs, node-major numbering) with its
 * checks and messages; fe_part_assemble calls fe_assemble on a mesh of the
 * part's elements (so the element inputs, the kernel and the scatter are
 * fe_assemble's own); fe_part_finish builds the channels, shaker and
 * measurement rows, springs and the open-circuit stiffening from the summed
 * patch coupling, by the equations of fe/model.h.  tests/fe/test_part.c
 * checks the sum of the parts against fe_assemble.
 * Failure modes: PZ_ERR_INPUT naming the item, PZ_ERR_NOMEM.
 */
#include "fe/part.h"
#include "core/mem.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

void fe_part_free(pz_ctx *c, fe_part **P)
{
    if (P == NULL || *P == NULL) return;
    fe_system_free(c, &(*P)->sys);
    pz_free(c, (*P)->gdof);
    pz_free(c, (*P)->gpatch);
    PZ_FREE(c, P);
}

/* 1 when element e of the mesh is marked in emark (part members). */
int fe_part_assemble(pz_ctx *c, const fe_mesh *mesh, const fe_model *md,
                     const fe_layout *L, int nel, const int *elem,
                     fe_part **out)
{
    fe_part *P = NULL;
    fe_mesh *sub = NULL;
    fe_model sm;
    fe_section_def *secs = NULL;
    fe_patch_def *pats = NULL;
    int *lnode = NULL, *gnode = NULL, *etype = NULL, *enode = NULL;
    int *lelem = NULL, *gelem = NULL, *list = NULL, *pmap = NULL;
    int st = PZ_OK, k, j, a, nn = 0, ne = 0, np = 0;
    char **names = NULL;
    int nnames = 0;

    *out = NULL;
    P = (fe_part *)pz_calloc(c, 1, sizeof *P);
    if (P == NULL) return PZ_ERR_NOMEM;
    lnode = (int *)pz_malloc(c, (size_t)mesh->nnode + 1, sizeof(int));
    lelem = (int *)pz_malloc(c, (size_t)mesh->nelem + 1, sizeof(int));
    gelem = (int *)pz_malloc(c, (size_t)nel + 1, sizeof(int));
    gnode = (int *)pz_malloc(c, 4 * (size_t)nel + 1, sizeof(int));
    etype = (int *)pz_malloc(c, (size_t)nel + 1, sizeof(int));
    enode = (int *)pz_malloc(c, 4 * (size_t)nel + 1, sizeof(int));
    list = (int *)pz_malloc(c, (size_t)nel + 1, sizeof(int));
    pmap = (int *)pz_malloc(c, (size_t)md->npatch + 1, sizeof(int));
    secs = (fe_section_def *)pz_calloc(c, (size_t)md->nsection + 1,
                                       sizeof *secs);
    pats = (fe_patch_def *)pz_calloc(c, (size_t)md->npatch + 1, sizeof *pats);
    names = (char **)pz_calloc(c, (size_t)(md->nsection + md->npatch) + 1,
                               sizeof *names);
    if (!lnode || !lelem || !gelem || !gnode || !etype || !enode || !list ||
        !pmap || !secs || !pats || !names) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (k = 0; k < mesh->nnode; k++) lnode[k] = -1;
    for (k = 0; k < mesh->nelem; k++) lelem[k] = -1;
    for (k = 0; k < nel; k++) {
        int e = elem[k];
        if (e < 0 || e >= mesh->nelem) {
            st = PZ_ERROR(c, PZ_ERR_INTERNAL, "element %d out of range", e);
            goto done;
        }
        if (L->elem_section[e] < 0 || lelem[e] >= 0) continue;
        lelem[e] = ne;
        gelem[ne] = e;
        etype[ne] = mesh->etype[e];
        for (a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++) {
            int q = mesh->enode[a];
            if (lnode[q] < 0) {
                lnode[q] = nn;
                gnode[nn++] = q;
            }
        }
        ne++;
    }
    if (ne == 0) {                       /* nothing of the shell here */
        *out = P;
        P = NULL;
        goto done;
    }
    {
        double *xyz = (double *)pz_malloc(c, 3 * (size_t)nn, sizeof(double));
        int p = 0;
        if (xyz == NULL) { st = PZ_ERR_NOMEM; goto done; }
        for (k = 0; k < nn; k++)
            for (a = 0; a < 3; a++) xyz[3 * k + a] = mesh->xyz[3 * gnode[k] + a];
        for (k = 0; k < ne; k++) {
            int e = gelem[k];
            for (a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++)
                enode[p++] = lnode[mesh->enode[a]];
        }
        st = fe_mesh_build(c, nn, xyz, ne, etype, enode, &sub);
        pz_free(c, xyz);
        if (st) goto done;
    }
    /* messages name the real file, lines and tags */
    pz_free(c, sub->path);
    sub->path = pz_strdup(c, mesh->path);
    if (sub->path == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (k = 0; k < ne; k++) {
        sub->etag[k] = mesh->etag[gelem[k]];
        sub->eline[k] = mesh->eline[gelem[k]];
    }
    /* the groups of the sections and patches that meet the part */
    memset(&sm, 0, sizeof sm);
    sm.drill = md->drill;
    for (k = 0; k < md->nsection + md->npatch; k++) {
        const char *gname = k < md->nsection ? md->section[k].group
                                             : md->patch[k - md->nsection].group;
        const fe_group *g = fe_mesh_group(mesh, gname);
        int cnt = 0, dup = 0;
        if (g == NULL) continue;
        for (j = 0; j < g->nelem; j++)
            if (lelem[g->elem[j]] >= 0) list[cnt++] = lelem[g->elem[j]];
        if (k >= md->nsection) pmap[k - md->nsection] = -1;
        if (cnt == 0) continue;
        if (k < md->nsection) {
            secs[sm.nsection++] = md->section[k];
        } else {
            pmap[k - md->nsection] = np;
            pats[np++] = md->patch[k - md->nsection];
        }
        for (j = 0; j < nnames; j++) dup |= strcmp(names[j], gname) == 0;
        if (dup) continue;
        names[nnames] = pz_strdup(c, gname);
        if (names[nnames] == NULL) { st = PZ_ERR_NOMEM; goto done; }
        nnames++;
        st = fe_mesh_group_add(c, sub, gname, 2, cnt, list);
        if (st) goto done;
    }
    sm.section = secs;
    sm.npatch = np;
    sm.patch = pats;
    st = fe_assemble(c, sub, &sm, &P->sys);
    if (st) goto done;
    P->gdof = (int *)pz_malloc(c, (size_t)P->sys->n + 1, sizeof(int));
    P->gpatch = (int *)pz_malloc(c, (size_t)np + 1, sizeof(int));
    if (P->gdof == NULL || P->gpatch == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (k = 0; k < P->sys->n; k++) {
        int ln = (int)(P->sys->dof_tag[k] - 1);   /* built tags 1..nn */
        P->gdof[k] = L->node_dof[6 * gnode[ln] + P->sys->dof_comp[k] - 1];
    }
    for (k = 0; k < md->npatch; k++)
        if (pmap[k] >= 0) P->gpatch[pmap[k]] = k;
    *out = P;
    P = NULL;
done:
    for (k = 0; names != NULL && k < nnames; k++) pz_free(c, names[k]);
    pz_free(c, names);
    fe_mesh_free(c, &sub);
    pz_free(c, lnode);
    pz_free(c, lelem);
    pz_free(c, gelem);
    pz_free(c, gnode);
    pz_free(c, etype);
    pz_free(c, enode);
    pz_free(c, list);
    pz_free(c, pmap);
    pz_free(c, secs);
    pz_free(c, pats);
    fe_part_free(c, &P);
    return st;
}

/* growing triplet lists */
typedef struct ptrip {
    int64_t n, cap;
    int64_t *i, *j;
    double *x;
} ptrip;

static int ptrip_add(pz_ctx *c, ptrip *t, int64_t i, int64_t j, double x)
{
    if (t->n == t->cap) {
        int64_t nc = t->cap ? 2 * t->cap : 256;
        void *ni = pz_realloc(c, t->i, (size_t)nc, sizeof(int64_t));
        if (ni == NULL) return PZ_ERR_NOMEM;
        t->i = (int64_t *)ni;
        ni = pz_realloc(c, t->j, (size_t)nc, sizeof(int64_t));
        if (ni == NULL) return PZ_ERR_NOMEM;
        t->j = (int64_t *)ni;
        ni = pz_realloc(c, t->x, (size_t)nc, sizeof(double));
        if (ni == NULL) return PZ_ERR_NOMEM;
        t->x = (double *)ni;
        t->cap = nc;
    }
    t->i[t->n] = i;
    t->j[t->n] = j;
    t->x[t->n++] = x;
    return PZ_OK;
}

static void ptrip_free(pz_ctx *c, ptrip *t)
{
    pz_free(c, t->i);
    pz_free(c, t->j);
    pz_free(c, t->x);
    memset(t, 0, sizeof *t);
}

static int ptrip_compress(pz_ctx *c, const ptrip *t, int m, int n, int sym,
                          pz_sparse **A)
{
    return pz_sparse_from_triplets(c, m, n, sym, t->n, t->i, t->j, t->x, A);
}

int fe_part_finish(pz_ctx *c, const fe_mesh *mesh, const fe_model *md,
                   const fe_layout *L, const pz_sparse *Kuv,
                   const double *cap, fe_system **out)
{
    fe_system *S = NULL;
    ptrip tK = {0, 0, NULL, NULL, NULL}, tB = {0, 0, NULL, NULL, NULL};
    ptrip tC = {0, 0, NULL, NULL, NULL}, tA = {0, 0, NULL, NULL, NULL};
    ptrip tW = {0, 0, NULL, NULL, NULL};
    double *kv = NULL;
    int *pch = NULL, *nz = NULL;
    int st = PZ_OK, k, i, n = L->n, ia = 0, is = 0;
    char who[256];

    *out = NULL;
    if (Kuv->m != n || Kuv->n != md->npatch)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "Kuv is %d x %d, want %d x %d",
                        Kuv->m, Kuv->n, n, md->npatch);
    S = (fe_system *)pz_calloc(c, 1, sizeof *S);
    if (S == NULL) return PZ_ERR_NOMEM;
    S->n = n;
    S->nnode = L->nnode;
    S->npatch = md->npatch;
    S->node_dof = (int *)pz_malloc(c, 6 * (size_t)L->nnode + 1, sizeof(int));
    S->dof_tag = (int64_t *)pz_malloc(c, (size_t)n + 1, sizeof(int64_t));
    S->dof_comp = (int *)pz_malloc(c, (size_t)n + 1, sizeof(int));
    S->cap = (double *)pz_calloc(c, (size_t)md->npatch + 1, sizeof(double));
    kv = (double *)pz_calloc(c, (size_t)n + 1, sizeof(double));
    pch = (int *)pz_malloc(c, (size_t)md->npatch + 1, sizeof(int));
    nz = (int *)pz_malloc(c, (size_t)n + 1, sizeof(int));
    if (!S->node_dof || !S->dof_tag || !S->dof_comp || !S->cap || !kv ||
        !pch || !nz) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    memcpy(S->node_dof, L->node_dof, 6 * (size_t)L->nnode * sizeof(int));
    for (i = 0; i < L->nnode; i++)
        for (k = 0; k < 6; k++) {
            int d = L->node_dof[6 * i + k];
            if (d < 0) continue;
            S->dof_tag[d] = mesh->ntag[i];
            S->dof_comp[d] = k + 1;
        }
    /* springs to ground (the diagonal) */
    for (k = 0; k < md->nsupport; k++) {
        const fe_support_def *sp = &md->support[k];
        const fe_group *g = fe_mesh_group(mesh, sp->group);
        int j, q;
        for (j = 0; g != NULL && j < g->nnode; j++)
            for (q = 0; q < 6; q++) {
                int d = L->node_dof[6 * g->node[j] + q];
                if (sp->spring[q] < 0 || !isfinite(sp->spring[q])) {
                    st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: spring %g must be "
                                  ">= 0", sp->name, sp->spring[q]);
                    goto done;
                }
                if (d < 0 || sp->spring[q] == 0) continue;
                st = ptrip_add(c, &tK, d, d, sp->spring[q]);
                if (st) goto done;
            }
    }
    /* patches: Bu_patch = -Kuv, Cy_patch = Kuv' / Cp */
    for (k = 0; k < md->npatch; k++) {
        int64_t q;
        S->cap[k] = cap[k];
        if (!(cap[k] > 0)) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: the patch has no area",
                          md->patch[k].name);
            goto done;
        }
        for (q = Kuv->p[k]; q < Kuv->p[k + 1]; q++) {
            st = ptrip_add(c, &tA, k, Kuv->i[q], Kuv->x[q] / cap[k]);
            if (st) goto done;
        }
    }
    st = ptrip_compress(c, &tA, md->npatch, n, 0, &S->Cy_patch);
    if (st) goto done;
    ptrip_free(c, &tA);
    for (k = 0; k < md->npatch; k++) {
        int64_t q;
        for (q = Kuv->p[k]; q < Kuv->p[k + 1]; q++) {
            st = ptrip_add(c, &tA, Kuv->i[q], k, -Kuv->x[q]);
            if (st) goto done;
        }
    }
    st = ptrip_compress(c, &tA, n, md->npatch, 0, &S->Bu_patch);
    if (st) goto done;
    ptrip_free(c, &tA);
    for (k = 0; k < md->npatch; k++) {
        int64_t q;
        for (q = Kuv->p[k]; q < Kuv->p[k + 1]; q++) {
            st = ptrip_add(c, &tA, Kuv->i[q], k, Kuv->x[q]);
            if (st) goto done;
        }
    }
    st = ptrip_compress(c, &tA, n, md->npatch, 0, &S->Kuv);
    if (st) goto done;
    /* channels */
    for (k = 0; k < md->npatch; k++) pch[k] = -1;
    for (k = 0; k < md->nchannel; k++) {
        const fe_channel_def *ch = &md->channel[k];
        double cp = 0;
        int j, q, nnz = 0;
        if (ch->npatch <= 0) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "channels.%s: no patches",
                          ch->name);
            goto done;
        }
        for (j = 0; j < ch->npatch; j++) {
            int p = ch->patch[j];
            int64_t r;
            if (p < 0 || p >= md->npatch) {
                st = PZ_ERROR(c, PZ_ERR_INTERNAL, "channel %s: patch %d",
                              ch->name, p);
                goto done;
            }
            if (pch[p] >= 0) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "channels.%s: patch %s is "
                              "already wired to channel %s", ch->name,
                              md->patch[p].name, md->channel[pch[p]].name);
                goto done;
            }
            pch[p] = k;
            cp += cap[p];
            for (r = Kuv->p[p]; r < Kuv->p[p + 1]; r++)
                kv[Kuv->i[r]] += Kuv->x[r];
        }
        for (q = 0; q < n && !st; q++) {
            if (kv[q] == 0.0) continue;
            nz[nnz++] = q;
            if (ch->role == FE_ACTUATOR)
                st = ptrip_add(c, &tB, q, ia, -kv[q]);        /* Bu = -k   */
            else if (ch->output == FE_OUT_CHARGE)
                st = ptrip_add(c, &tC, is, q, -kv[q]);        /* Q = -k'q  */
            else
                st = ptrip_add(c, &tC, is, q, kv[q] / cp);    /* V = k'q/C */
        }
        if (!st && ch->role == FE_SENSOR && ch->output == FE_OUT_VOLTAGE) {
            int a, b;                 /* open circuit: k k' / C, lower */
            for (b = 0; b < nnz && !st; b++)
                for (a = b; a < nnz && !st; a++)
                    st = ptrip_add(c, &tK, nz[a], nz[b],
                                   kv[nz[a]] * kv[nz[b]] / cp);
        }
        if (st) goto done;
        for (q = 0; q < nnz; q++) kv[nz[q]] = 0;
        if (ch->role == FE_ACTUATOR) ia++;
        else is++;
    }
    S->nact = ia;
    S->nsens = is;
    st = ptrip_compress(c, &tB, n, ia, 0, &S->Bu);
    if (st == PZ_OK) st = ptrip_compress(c, &tC, is, n, 0, &S->Cy);
    if (st) goto done;
    /* shaker and measurement points */
    for (i = 0; i < 2; i++) {
        const fe_point_def *pt = i == 0 ? md->shaker : md->meas;
        int np = i == 0 ? md->nshaker : md->nmeas;
        ptrip_free(c, &tW);
        for (k = 0; k < np; k++) {
            const fe_group *g;
            double dn = sqrt(pt[k].dir[0] * pt[k].dir[0] +
                             pt[k].dir[1] * pt[k].dir[1] +
                             pt[k].dir[2] * pt[k].dir[2]);
            int q;
            snprintf(who, sizeof(who), "%s", pt[k].name);
            g = fe_group_need(c, mesh, pt[k].group, who, &st);
            if (g == NULL) goto done;
            if (g->nnode != 1 || !L->active[g->node[0]]) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: group '%s' must be one "
                              "node of the shell (it has %d node%s%s)", who,
                              pt[k].group, g->nnode, g->nnode == 1 ? "" : "s",
                              g->nnode == 1 ? ", not on the shell" : "");
                goto done;
            }
            if (!(dn > 0) || !isfinite(dn)) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: direction must be a "
                              "nonzero vector", who);
                goto done;
            }
            for (q = 0; q < 3 && !st; q++) {
                int d = L->node_dof[6 * g->node[0] + q];
                if (d < 0 || pt[k].dir[q] == 0) continue;
                st = i == 0 ? ptrip_add(c, &tW, d, k, pt[k].dir[q] / dn)
                            : ptrip_add(c, &tW, k, d, pt[k].dir[q] / dn);
            }
            if (st) goto done;
        }
        if (i == 0) {
            S->nshaker = np;
            st = ptrip_compress(c, &tW, n, np, 0, &S->Ew);
        } else {
            S->nmeas = np;
            st = ptrip_compress(c, &tW, np, n, 0, &S->Cm);
        }
        if (st) goto done;
    }
    st = ptrip_compress(c, &tK, n, n, 1, &S->K);
    if (st) goto done;
    *out = S;
    S = NULL;
done:
    ptrip_free(c, &tK);
    ptrip_free(c, &tB);
    ptrip_free(c, &tC);
    ptrip_free(c, &tA);
    ptrip_free(c, &tW);
    pz_free(c, kv);
    pz_free(c, pch);
    pz_free(c, nz);
    fe_system_free(c, &S);
    return st;
}
