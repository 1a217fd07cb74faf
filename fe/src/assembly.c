/* assembly.c: the global loop around the shell kernel, supports, patches,
 * channels, shaker and measurement points, loads and the static solve.
 *
 * Method (see fe/model.h for the equations): the symmetric-lower CSC
 * pattern of the free DOFs is built from the node adjacency (build_pattern)
 * and the element matrices of fe_shell_element are scattered into it
 * (pat_find); exact zeros are dropped.  Springs and the open-circuit
 * stiffening k k' / C of voltage sensors are triplets that CHOLMOD
 * compresses (cholmod_l_triplet_to_sparse) and adds (cholmod_l_add); Kuv
 * (n x npatch) is compressed from triplets too.  Results are core's
 * pz_sparse (int64 CSC, the layout of cholmod_l).  Fixed DOFs are never
 * numbered.
 * Workspace: the node pairs (16 per quadrilateral), the pattern and two
 * value arrays, one n-vector per channel at a time.
 * Failure modes: PZ_ERR_INPUT naming the group, element or item at fault;
 * PZ_ERR_NOMEM; PZ_ERR_NUMERIC (CHOLMOD failure, residual check).
 */
#include "fe/model.h"
#include "core/mem.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cholmod.h>

/* ---- triplets -------------------------------------------------------- */

typedef struct trip {
    int64_t n, cap;
    int64_t *i, *j;
    double *x;
} trip;

static int trip_add(pz_ctx *c, trip *t, int64_t i, int64_t j, double x)
{
    if (t->n == t->cap) {
        int64_t nc = t->cap ? 2 * t->cap : 1024;
        int64_t *ni = (int64_t *)pz_realloc(c, t->i, (size_t)nc,
                                            sizeof(int64_t));
        int64_t *nj;
        double *nx;
        if (ni == NULL) return PZ_ERR_NOMEM;
        t->i = ni;
        nj = (int64_t *)pz_realloc(c, t->j, (size_t)nc, sizeof(int64_t));
        if (nj == NULL) return PZ_ERR_NOMEM;
        t->j = nj;
        nx = (double *)pz_realloc(c, t->x, (size_t)nc, sizeof(double));
        if (nx == NULL) return PZ_ERR_NOMEM;
        t->x = nx;
        t->cap = nc;
    }
    t->i[t->n] = i;
    t->j[t->n] = j;
    t->x[t->n] = x;
    t->n++;
    return PZ_OK;
}

static void trip_free(pz_ctx *c, trip *t)
{
    pz_free(c, t->i);
    pz_free(c, t->j);
    pz_free(c, t->x);
    memset(t, 0, sizeof(*t));
}

/* CHOLMOD may survive a failed allocation (a shrinking realloc, a fallback
 * ordering); the context has recorded it, and so do we: an allocation
 * that failed is reported, whatever CHOLMOD made of it. */
static int cm_nomem(const pz_ctx *c, int st)
{
    return st == PZ_OK && c->status == PZ_ERR_NOMEM ? PZ_ERR_NOMEM : st;
}

static void cm_start(pz_ctx *c, cholmod_common *cm)
{
    pz_suitesparse_install(c);
    cholmod_l_start(cm);
    cm->print = 0;          /* library code never prints */
}

/* Compress triplets into a new pz_sparse (m x n; symmetric: lower). */
static int trip_compress(pz_ctx *c, const trip *t, int m, int n,
                         int symmetric, pz_sparse **A)
{
    cholmod_common cm;
    cholmod_triplet T;
    cholmod_sparse *S = NULL;
    int st = PZ_OK;
    int64_t nnz;
    int64_t dummy_i = 0, dummy_j = 0;
    double dummy_x = 0;
    *A = NULL;
    cm_start(c, &cm);
    memset(&T, 0, sizeof(T));
    T.nrow = (size_t)m;
    T.ncol = (size_t)n;
    T.nzmax = (size_t)(t->n > 0 ? t->n : 1);
    T.nnz = (size_t)t->n;
    T.i = t->n > 0 ? (void *)t->i : (void *)&dummy_i;
    T.j = t->n > 0 ? (void *)t->j : (void *)&dummy_j;
    T.x = t->n > 0 ? (void *)t->x : (void *)&dummy_x;
    T.stype = symmetric ? -1 : 0;
    T.itype = CHOLMOD_LONG;
    T.xtype = CHOLMOD_REAL;
    T.dtype = CHOLMOD_DOUBLE;
    S = cholmod_l_triplet_to_sparse(&T, 0, &cm);
    if (S == NULL) {
        st = cm.status == CHOLMOD_OUT_OF_MEMORY
                 ? PZ_ERROR(c, PZ_ERR_NOMEM, "CHOLMOD out of memory")
                 : PZ_ERROR(c, PZ_ERR_NUMERIC, "cholmod_l_triplet_to_sparse "
                            "failed (status %d)", cm.status);
        goto done;
    }
    nnz = ((int64_t *)S->p)[n];
    st = pz_sparse_new(c, m, n, nnz, symmetric, A);
    if (st) goto done;
    memcpy((*A)->p, S->p, (size_t)(n + 1) * sizeof(int64_t));
    if (nnz > 0) {
        memcpy((*A)->i, S->i, (size_t)nnz * sizeof(int64_t));
        memcpy((*A)->x, S->x, (size_t)nnz * sizeof(double));
    }
done:
    cholmod_l_free_sparse(&S, &cm);
    cholmod_l_finish(&cm);
    return cm_nomem(c, st);
}

/* A cholmod_sparse header viewing a pz_sparse (no copy). */
static void cm_view(const pz_sparse *A, cholmod_sparse *S)
{
    memset(S, 0, sizeof(*S));
    S->nrow = (size_t)A->m;
    S->ncol = (size_t)A->n;
    S->nzmax = (size_t)(A->p[A->n] > 0 ? A->p[A->n] : 1);
    S->p = A->p;
    S->i = A->i;
    S->x = A->x;
    S->stype = A->symmetric ? -1 : 0;
    S->itype = CHOLMOD_LONG;
    S->xtype = CHOLMOD_REAL;
    S->dtype = CHOLMOD_DOUBLE;
    S->sorted = 1;
    S->packed = 1;
}

/* ---- helpers --------------------------------------------------------- */

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return x < y ? -1 : (x > y);
}

/* Errors of the helpers are reported as from fe_assemble. */
/* What to change when the model does not fit (core/mem.h). */
#define FE_MEM_HINT "use a coarser mesh (a larger element size in the " \
    ".geo, e.g. geometry.lc) or a machine with more memory"

#define AERR(c, ...) \
    pz_error_at((c), PZ_ERR_INPUT, "fe_assemble", __FILE__, __LINE__, \
                __VA_ARGS__)

static const fe_group *need_group(pz_ctx *c, const fe_mesh *mesh,
                                  const char *group, const char *who,
                                  int *st)
{
    const fe_group *g = fe_mesh_group(mesh, group);
    if (g == NULL) {
        *st = AERR(c, "%s: group '%s' is not a physical group of %s", who,
                   group, mesh->path);
        return NULL;
    }
    if (g->nnode == 0) {
        *st = AERR(c, "%s: group '%s' of %s is empty", who, group,
                   mesh->path);
        return NULL;
    }
    return g;
}

/* Re-raise an element error with the element's file, line and tag. */
static int elem_error(pz_ctx *c, const fe_mesh *mesh, int e,
                      const char *secname)
{
    char msg[PZ_MSG_LEN];
    const char *p = strstr(c->msg, ": ");
    snprintf(msg, sizeof(msg), "%s", p ? p + 2 : c->msg);
    c->status = PZ_OK;
    c->msg[0] = '\0';
    return AERR(c, "%s:%d: element %lld (%s): %s", mesh->path,
                mesh->eline[e], (long long)mesh->etag[e], secname, msg);
}

static void top_vector(const fe_section_def *s, const double xc[3],
                       double top[3])
{
    int a;
    double d[3], dn = 0, r[3], rd = 0;
    switch (s->top_kind) {
    case FE_TOP_TOWARD_POINT:
        for (a = 0; a < 3; a++) top[a] = s->top_point[a] - xc[a];
        break;
    case FE_TOP_AWAY_FROM_POINT:
        for (a = 0; a < 3; a++) top[a] = xc[a] - s->top_point[a];
        break;
    case FE_TOP_AWAY_FROM_AXIS:
    case FE_TOP_TOWARD_AXIS:
        for (a = 0; a < 3; a++) dn += s->top_dir[a] * s->top_dir[a];
        dn = sqrt(dn);
        for (a = 0; a < 3; a++) {
            d[a] = s->top_dir[a] / dn;
            r[a] = xc[a] - s->top_point[a];
            rd += r[a] * d[a];
        }
        for (a = 0; a < 3; a++) {
            top[a] = r[a] - rd * d[a];          /* radial, from the axis */
            if (s->top_kind == FE_TOP_TOWARD_AXIS) top[a] = -top[a];
        }
        break;
    default:
        for (a = 0; a < 3; a++) top[a] = s->top_dir[a];
    }
}

static double ply_total(const fe_section_def *s)
{
    double t = 0;
    int k;
    for (k = 0; k < s->nply; k++) t += s->ply[k].thickness;
    return t;
}

/* Build the kernel input of element e. nl layers in lay (capacity). */
static void make_input(const fe_mesh *mesh, const fe_model *md, int e,
                       int sec, int ptop, int pbot, double drill,
                       fe_layer *lay, fe_shell_in *in)
{
    const fe_section_def *s = &md->section[sec];
    int nv = mesh->eptr[e + 1] - mesh->eptr[e], i, a, k;
    double xc[3] = {0, 0, 0}, T = ply_total(s), z;
    memset(in, 0, sizeof(*in));
    in->type = mesh->etype[e];
    for (i = 0; i < nv; i++) {
        const double *x = mesh->xyz + 3 * mesh->enode[mesh->eptr[e] + i];
        for (a = 0; a < 3; a++) {
            in->x[i][a] = x[a];
            xc[a] += x[a] / nv;
        }
    }
    top_vector(s, xc, in->top);
    if (s->has_ref) {
        memcpy(in->ref, s->ref, sizeof(in->ref));
    } else {
        in->ref_any = 1;
        if (s->top_kind == FE_TOP_AWAY_FROM_AXIS ||
            s->top_kind == FE_TOP_TOWARD_AXIS)
            memcpy(in->ref, s->top_dir, sizeof(in->ref));
        else
            in->ref[0] = 1;
    }
    z = -0.5 * T - s->offset;                 /* bottom of the ply stack */
    for (k = 0; k < s->nply; k++) {
        lay[k].mat = s->ply[k].mat;
        lay[k].zb = z;
        z += s->ply[k].thickness;
        lay[k].zt = z;
        lay[k].angle = s->ply[k].angle;
        lay[k].electrode = -1;
        lay[k].vsign = 0;
    }
    in->nlayer = s->nply;
    if (ptop >= 0) {
        fe_layer *L = &lay[in->nlayer++];
        const fe_patch_def *p = &md->patch[ptop];
        L->mat = p->mat;
        L->zb = 0.5 * T - s->offset;
        L->zt = L->zb + p->thickness;
        L->angle = 0;
        L->electrode = 0;
        L->vsign = p->poling;
    }
    if (pbot >= 0) {
        fe_layer *L = &lay[in->nlayer++];
        const fe_patch_def *p = &md->patch[pbot];
        L->mat = p->mat;
        L->zt = -0.5 * T - s->offset;
        L->zb = L->zt - p->thickness;
        L->angle = 0;
        L->electrode = 1;
        L->vsign = p->poling;
    }
    in->layer = lay;
    in->nelectrode = 2;
    in->drill = drill;
}

/* ---- the sparsity pattern --------------------------------------------- */

/* Symmetric-lower CSC pattern of K and M: the column of DOF d holds every
 * DOF >= d of the nodes that share an element with d's node (DOFs are
 * numbered node by node, so rows come sorted).  Values are not allocated
 * beyond the pattern's x (zeros). */
static int build_pattern(pz_ctx *c, const fe_mesh *mesh,
                         const fe_system *S, pz_sparse **P)
{
    int64_t *pair = NULL, np = 0, k, q, nnz = 0;
    int64_t *nptr = NULL;
    int *nbr = NULL, e, a, b, nn = mesh->nnode, st = PZ_OK;
    char what[320];
    *P = NULL;
    for (e = 0; e < mesh->nelem; e++)
        if (S->elem_section[e] >= 0) {
            int nv = mesh->eptr[e + 1] - mesh->eptr[e];
            np += (int64_t)nv * nv;
        }
    /* memory budget (core/mem.h), first the node pairs (8 + 4 bytes per
     * pair, before duplicates are removed) */
    snprintf(what, sizeof what, "fe: the node pairs of the mesh (%d nodes, "
             "%d elements)", nn, mesh->nelem);
    st = pz_mem_require(c, 12u * (uint64_t)np + 8u * (uint64_t)nn, what,
                        FE_MEM_HINT);
    if (st) goto done;
    pair = (int64_t *)pz_malloc(c, (size_t)np + 1, sizeof(int64_t));
    nptr = (int64_t *)pz_calloc(c, (size_t)nn + 1, sizeof(int64_t));
    if (pair == NULL || nptr == NULL) { st = PZ_ERR_NOMEM; goto done; }
    np = 0;
    for (e = 0; e < mesh->nelem; e++) {
        const int *en = mesh->enode + mesh->eptr[e];
        int nv = mesh->eptr[e + 1] - mesh->eptr[e];
        if (S->elem_section[e] < 0) continue;
        for (a = 0; a < nv; a++)
            for (b = 0; b < nv; b++)
                if (en[a] >= en[b])         /* row node >= column node */
                    pair[np++] = (int64_t)en[b] * nn + en[a];
    }
    qsort(pair, (size_t)np, sizeof(int64_t), cmp_i64);
    k = 0;
    for (q = 0; q < np; q++)
        if (q == 0 || pair[q] != pair[q - 1]) pair[k++] = pair[q];
    np = k;
    nbr = (int *)pz_malloc(c, (size_t)np + 1, sizeof(int));
    if (nbr == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (q = 0; q < np; q++) {                   /* node CSR by column */
        nptr[pair[q] / nn + 1]++;
        nbr[q] = (int)(pair[q] % nn);
    }
    for (a = 0; a < nn; a++) nptr[a + 1] += nptr[a];
    /* count, then fill */
    for (b = 0; b < nn; b++)
        for (a = 0; a < 6; a++) {
            int d = S->node_dof[6 * b + a], r, cc;
            if (d < 0) continue;
            for (q = nptr[b]; q < nptr[b + 1]; q++)
                for (cc = 0; cc < 6; cc++) {
                    r = S->node_dof[6 * nbr[q] + cc];
                    if (r >= d) nnz++;
                }
        }
    /* then K and M, now that the pattern's size is known: the pattern
     * (16 bytes per entry), the values of K and M (8 + 8) and the two
     * matrices handed to the stage (16 + 16): 64 bytes per entry */
    snprintf(what, sizeof what, "fe: K and M of the mesh (%d DOFs, %lld "
             "nonzeros each in the lower triangle)", S->n, (long long)nnz);
    st = pz_mem_require(c, 64u * (uint64_t)nnz, what, FE_MEM_HINT);
    if (st) goto done;
    st = pz_sparse_new(c, S->n, S->n, nnz, 1, P);
    if (st) goto done;
    nnz = 0;
    (*P)->p[0] = 0;
    for (b = 0; b < nn; b++)
        for (a = 0; a < 6; a++) {
            int d = S->node_dof[6 * b + a], r, cc;
            if (d < 0) continue;
            for (q = nptr[b]; q < nptr[b + 1]; q++)
                for (cc = 0; cc < 6; cc++) {
                    r = S->node_dof[6 * nbr[q] + cc];
                    if (r >= d) {
                        (*P)->i[nnz] = r;
                        (*P)->x[nnz++] = 0;
                    }
                }
            (*P)->p[d + 1] = nnz;
        }
done:
    pz_free(c, pair);
    pz_free(c, nptr);
    pz_free(c, nbr);
    return st;
}

/* Position of (row, col) in the pattern (present by construction). */
static int64_t pat_find(const pz_sparse *P, int64_t row, int64_t col)
{
    int64_t lo = P->p[col], hi = P->p[col + 1] - 1;
    while (lo <= hi) {
        int64_t mid = lo + (hi - lo) / 2;
        if (P->i[mid] == row) return mid;
        if (P->i[mid] < row) lo = mid + 1;
        else hi = mid - 1;
    }
    return -1;
}

/* New CSC with the pattern of P, values x, exact zeros dropped. */
static int pat_values(pz_ctx *c, const pz_sparse *P, const double *x,
                      pz_sparse **A)
{
    int64_t q, nnz = 0;
    int j, st;
    for (q = 0; q < P->p[P->n]; q++) nnz += x[q] != 0.0;
    st = pz_sparse_new(c, P->m, P->n, nnz, 1, A);
    if (st) return st;
    nnz = 0;
    (*A)->p[0] = 0;
    for (j = 0; j < P->n; j++) {
        for (q = P->p[j]; q < P->p[j + 1]; q++)
            if (x[q] != 0.0) {
                (*A)->i[nnz] = P->i[q];
                (*A)->x[nnz++] = x[q];
            }
        (*A)->p[j + 1] = nnz;
    }
    return PZ_OK;
}

/* A = A + E (symmetric lower both), through CHOLMOD; A replaced. */
static int sparse_add_to(pz_ctx *c, pz_sparse **A, const pz_sparse *E)
{
    cholmod_common cm;
    cholmod_sparse vA, vE, *D;
    double one[2] = {1, 0};
    int st = PZ_OK;
    int64_t nnz;
    pz_sparse *R = NULL;
    cm_start(c, &cm);
    cm_view(*A, &vA);
    cm_view(E, &vE);
    D = cholmod_l_add(&vA, &vE, one, one, 1, 1, &cm);
    if (D == NULL) {
        st = PZ_ERROR(c, cm.status == CHOLMOD_OUT_OF_MEMORY ? PZ_ERR_NOMEM
                                                           : PZ_ERR_NUMERIC,
                      "cholmod_l_add failed (status %d)", cm.status);
    } else {
        nnz = ((int64_t *)D->p)[(*A)->n];
        st = pz_sparse_new(c, (*A)->m, (*A)->n, nnz, 1, &R);
        if (!st) {
            memcpy(R->p, D->p, (size_t)((*A)->n + 1) * sizeof(int64_t));
            memcpy(R->i, D->i, (size_t)nnz * sizeof(int64_t));
            memcpy(R->x, D->x, (size_t)nnz * sizeof(double));
        }
    }
    cholmod_l_free_sparse(&D, &cm);
    cholmod_l_finish(&cm);
    st = cm_nomem(c, st);
    if (st) {
        pz_sparse_free(c, &R);
        return st;
    }
    pz_sparse_free(c, A);
    *A = R;
    return PZ_OK;
}

/* ---- assembly -------------------------------------------------------- */

int fe_assemble(pz_ctx *c, const fe_mesh *mesh, const fe_model *md,
                fe_system **out)
{
    fe_system *S = NULL;
    trip tK = {0, 0, NULL, NULL, NULL};
    trip tP = {0, 0, NULL, NULL, NULL}, tA = {0, 0, NULL, NULL, NULL};
    int *ptop = NULL, *pbot = NULL, *active = NULL, *pch = NULL;
    unsigned *fixed = NULL;
    fe_layer *lay = NULL;
    double *kv = NULL;
    fe_shell_out *eo = NULL;
    pz_sparse *P = NULL;
    double *Kx = NULL, *Mx = NULL;
    int st = PZ_OK, e, k, maxply = 0, n = 0, i;
    double drill = md->drill > 0 ? md->drill : FE_DRILL_DEFAULT;
    char who[256];

    *out = NULL;
    S = (fe_system *)pz_calloc(c, 1, sizeof(fe_system));
    if (S == NULL) return PZ_ERR_NOMEM;
    S->nnode = mesh->nnode;
    S->elem_section = (int *)pz_malloc(c, (size_t)mesh->nelem + 1,
                                       sizeof(int));
    ptop = (int *)pz_malloc(c, (size_t)mesh->nelem + 1, sizeof(int));
    pbot = (int *)pz_malloc(c, (size_t)mesh->nelem + 1, sizeof(int));
    active = (int *)pz_calloc(c, (size_t)mesh->nnode + 1, sizeof(int));
    fixed = (unsigned *)pz_calloc(c, (size_t)mesh->nnode + 1,
                                  sizeof(unsigned));
    S->node_dof = (int *)pz_malloc(c, 6 * (size_t)mesh->nnode + 1,
                                   sizeof(int));
    eo = (fe_shell_out *)pz_malloc(c, 1, sizeof(fe_shell_out));
    if (!S->elem_section || !ptop || !pbot || !active || !fixed ||
        !S->node_dof || !eo) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (e = 0; e < mesh->nelem; e++) S->elem_section[e] = ptop[e] =
                                                        pbot[e] = -1;

    /* sections -> elements */
    for (k = 0; k < md->nsection; k++) {
        const fe_section_def *s = &md->section[k];
        const fe_group *g = need_group(c, mesh, s->group, s->name, &st);
        int j;
        if (g == NULL) goto done;
        if (s->nply > maxply) maxply = s->nply;
        if (s->nply <= 0) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: no layers", s->name);
            goto done;
        }
        for (j = 0; j < s->nply; j++)
            if (!(s->ply[j].thickness > 0)) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: layer %d: thickness %g "
                              "must be > 0", s->name, j + 1,
                              s->ply[j].thickness);
                goto done;
            }
        if (g->dim != 2) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: group '%s' is not a surface "
                          "group", s->name, s->group);
            goto done;
        }
        for (j = 0; j < g->nelem; j++) {
            int el = g->elem[j];
            if (S->elem_section[el] >= 0) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: element %lld is in "
                              "two sections, %s and %s", mesh->path,
                              mesh->eline[el], (long long)mesh->etag[el],
                              md->section[S->elem_section[el]].name,
                              s->name);
                goto done;
            }
            S->elem_section[el] = k;
        }
    }
    if (md->nsection == 0) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "the model has no sections");
        goto done;
    }
    /* patches -> element faces */
    for (k = 0; k < md->npatch; k++) {
        const fe_patch_def *p = &md->patch[k];
        const fe_group *g;
        int j;
        snprintf(who, sizeof(who), "patch %s", p->name);
        g = need_group(c, mesh, p->group, who, &st);
        if (g == NULL) goto done;
        if (g->dim != 2 || g->nelem == 0) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: group '%s' has no surface "
                          "elements (an empty patch)", p->name, p->group);
            goto done;
        }
        if (p->mat == NULL || p->mat->type != FE_MAT_PIEZO) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: the material is not "
                          "piezoelectric", p->name);
            goto done;
        }
        if (!(p->thickness > 0)) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: thickness %g must be > 0",
                          p->name, p->thickness);
            goto done;
        }
        for (j = 0; j < g->nelem; j++) {
            int el = g->elem[j], *slot;
            if (S->elem_section[el] < 0) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: %s: element %lld "
                              "belongs to no section", mesh->path,
                              mesh->eline[el], p->name,
                              (long long)mesh->etag[el]);
                goto done;
            }
            slot = p->side == FE_SIDE_BOTTOM ? &pbot[el] : &ptop[el];
            if (*slot >= 0) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: patches %s and %s "
                              "overlap on the %s face of element %lld",
                              mesh->path, mesh->eline[el],
                              md->patch[*slot].name, p->name,
                              p->side == FE_SIDE_BOTTOM ? "bottom" : "top",
                              (long long)mesh->etag[el]);
                goto done;
            }
            *slot = k;
        }
    }
    /* active nodes, supports, DOF numbering */
    for (e = 0; e < mesh->nelem; e++) {
        if (S->elem_section[e] < 0) continue;
        for (i = mesh->eptr[e]; i < mesh->eptr[e + 1]; i++)
            active[mesh->enode[i]] = 1;
    }
    for (k = 0; k < md->nsupport; k++) {
        const fe_support_def *sp = &md->support[k];
        const fe_group *g = need_group(c, mesh, sp->group, sp->name, &st);
        int j;
        if (g == NULL) goto done;
        for (j = 0; j < g->nnode; j++) {
            if (!active[g->node[j]]) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: node %lld of group '%s' "
                              "is not a node of the shell", sp->name,
                              (long long)mesh->ntag[g->node[j]], sp->group);
                goto done;
            }
            fixed[g->node[j]] |= sp->fix;
        }
    }
    for (i = 0; i < mesh->nnode; i++)
        for (k = 0; k < 6; k++)
            S->node_dof[6 * i + k] =
                active[i] && !(fixed[i] & (1u << k)) ? n++ : -1;
    S->n = n;
    S->dof_tag = (int64_t *)pz_malloc(c, (size_t)n + 1, sizeof(int64_t));
    S->dof_comp = (int *)pz_malloc(c, (size_t)n + 1, sizeof(int));
    lay = (fe_layer *)pz_malloc(c, (size_t)maxply + 2, sizeof(fe_layer));
    if (!S->dof_tag || !S->dof_comp || !lay) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (i = 0; i < mesh->nnode; i++)
        for (k = 0; k < 6; k++) {
            int d = S->node_dof[6 * i + k];
            if (d < 0) continue;
            S->dof_tag[d] = mesh->ntag[i];
            S->dof_comp[d] = k + 1;
        }
    S->npatch = md->npatch;
    S->cap = (double *)pz_calloc(c, (size_t)md->npatch + 1, sizeof(double));
    S->patch_area = (double *)pz_calloc(c, (size_t)md->npatch + 1,
                                        sizeof(double));
    if (!S->cap || !S->patch_area) { st = PZ_ERR_NOMEM; goto done; }

    /* the pattern, then the element loop scattering into it */
    st = build_pattern(c, mesh, S, &P);
    if (st) goto done;
    Kx = (double *)pz_calloc(c, (size_t)P->p[n] + 1, sizeof(double));
    Mx = (double *)pz_calloc(c, (size_t)P->p[n] + 1, sizeof(double));
    if (Kx == NULL || Mx == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (e = 0; e < mesh->nelem; e++) {
        fe_shell_in in;
        int sec = S->elem_section[e], nv, gd[24], a, b, side;
        if (sec < 0) continue;
        make_input(mesh, md, e, sec, ptop[e], pbot[e], drill, lay, &in);
        if (fe_shell_element(c, &in, eo) != PZ_OK) {
            st = elem_error(c, mesh, e, md->section[sec].name);
            goto done;
        }
        S->nelem++;
        nv = mesh->eptr[e + 1] - mesh->eptr[e];
        for (a = 0; a < nv; a++)
            for (k = 0; k < 6; k++)
                gd[6 * a + k] =
                    S->node_dof[6 * mesh->enode[mesh->eptr[e] + a] + k];
        for (b = 0; b < 6 * nv; b++) {
            if (gd[b] < 0) continue;
            for (a = 0; a < 6 * nv; a++) {
                size_t ab = (size_t)a + (size_t)eo->ndof * (size_t)b;
                int64_t pos;
                if (gd[a] < gd[b]) continue;         /* lower triangle */
                pos = pat_find(P, gd[a], gd[b]);
                Kx[pos] += eo->K[ab];
                Mx[pos] += eo->M[ab];
            }
        }
        for (a = 0; a < nv; a++)
            for (b = 0; b < nv; b++)
                S->mass += eo->M[(size_t)(6 * a) +
                                 (size_t)eo->ndof * (size_t)(6 * b)];
        S->area += eo->area;
        for (side = 0; side < 2; side++) {
            int p = side == 0 ? ptop[e] : pbot[e];
            if (p < 0) continue;
            S->cap[p] += eo->cap[side];
            S->patch_area[p] += eo->area;
            for (a = 0; a < 6 * nv; a++) {
                if (gd[a] < 0 || eo->kuv[side][a] == 0.0) continue;
                st = trip_add(c, &tP, gd[a], p, eo->kuv[side][a]);
                if (st) goto done;
            }
        }
    }
    /* springs to ground */
    for (k = 0; k < md->nsupport; k++) {
        const fe_support_def *sp = &md->support[k];
        const fe_group *g = fe_mesh_group(mesh, sp->group);
        int j, q;
        for (j = 0; j < g->nnode; j++)
            for (q = 0; q < 6; q++) {
                int d = S->node_dof[6 * g->node[j] + q];
                if (sp->spring[q] < 0 || !isfinite(sp->spring[q])) {
                    st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: spring %g must be "
                                  ">= 0", sp->name, sp->spring[q]);
                    goto done;
                }
                if (d < 0 || sp->spring[q] == 0) continue;
                st = trip_add(c, &tK, d, d, sp->spring[q]);
                if (st) goto done;
            }
    }
    /* patch coupling */
    st = trip_compress(c, &tP, n, md->npatch, 0, &S->Kuv);
    if (st) goto done;
    tA.n = 0;
    for (k = 0; k < md->npatch; k++) {
        int64_t q;
        if (!(S->cap[k] > 0)) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: the patch has no area",
                          md->patch[k].name);
            goto done;
        }
        for (q = S->Kuv->p[k]; q < S->Kuv->p[k + 1]; q++) {
            st = trip_add(c, &tA, k, S->Kuv->i[q], S->Kuv->x[q] / S->cap[k]);
            if (st) goto done;
        }
    }
    st = trip_compress(c, &tA, md->npatch, n, 0, &S->Cy_patch);
    if (st) goto done;
    st = pz_sparse_new(c, n, md->npatch, S->Kuv->p[md->npatch], 0,
                       &S->Bu_patch);
    if (st) goto done;
    memcpy(S->Bu_patch->p, S->Kuv->p, (size_t)(md->npatch + 1) *
           sizeof(int64_t));
    for (k = 0; k < S->Kuv->p[md->npatch]; k++) {
        S->Bu_patch->i[k] = S->Kuv->i[k];
        S->Bu_patch->x[k] = -S->Kuv->x[k];
    }
    /* channels */
    kv = (double *)pz_calloc(c, (size_t)n + 1, sizeof(double));
    pch = (int *)pz_malloc(c, (size_t)md->npatch + 1, sizeof(int));
    if (kv == NULL || pch == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (k = 0; k < md->npatch; k++) pch[k] = -1;
    {
        trip tB = {0, 0, NULL, NULL, NULL}, tC = {0, 0, NULL, NULL, NULL};
        int ia = 0, is = 0;
        for (k = 0; k < md->nchannel && !st; k++) {
            const fe_channel_def *ch = &md->channel[k];
            double cap = 0;
            int j, q;
            if (ch->npatch <= 0) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "channels.%s: no patches",
                              ch->name);
                break;
            }
            for (j = 0; j < ch->npatch && !st; j++) {
                int p = ch->patch[j];
                int64_t r;
                if (p < 0 || p >= md->npatch) {
                    st = PZ_ERROR(c, PZ_ERR_INTERNAL, "channel %s: patch %d",
                                  ch->name, p);
                    break;
                }
                if (pch[p] >= 0) {
                    st = PZ_ERROR(c, PZ_ERR_INPUT, "channels.%s: patch %s is "
                                  "already wired to channel %s", ch->name,
                                  md->patch[p].name,
                                  md->channel[pch[p]].name);
                    break;
                }
                pch[p] = k;
                cap += S->cap[p];
                for (r = S->Kuv->p[p]; r < S->Kuv->p[p + 1]; r++)
                    kv[S->Kuv->i[r]] += S->Kuv->x[r];
            }
            if (st) break;
            for (q = 0; q < n && !st; q++) {
                if (kv[q] == 0.0) continue;
                if (ch->role == FE_ACTUATOR)
                    st = trip_add(c, &tB, q, ia, -kv[q]);   /* Bu = -k   */
                else if (ch->output == FE_OUT_CHARGE)
                    st = trip_add(c, &tC, is, q, -kv[q]);   /* Q = -k'q  */
                else
                    st = trip_add(c, &tC, is, q, kv[q] / cap); /* V = k'q/C */
            }
            if (!st && ch->role == FE_SENSOR && ch->output == FE_OUT_VOLTAGE) {
                /* open circuit: condensed stiffening k k' / C */
                int *nz = NULL, nnz = 0, a, b;
                nz = (int *)pz_malloc(c, (size_t)n + 1, sizeof(int));
                if (nz == NULL) st = PZ_ERR_NOMEM;
                for (q = 0; q < n && !st; q++)
                    if (kv[q] != 0.0) nz[nnz++] = q;
                for (b = 0; b < nnz && !st; b++)
                    for (a = b; a < nnz && !st; a++)
                        st = trip_add(c, &tK, nz[a], nz[b],
                                      kv[nz[a]] * kv[nz[b]] / cap);
                pz_free(c, nz);
            }
            for (q = 0; q < n; q++) kv[q] = 0;
            if (ch->role == FE_ACTUATOR) ia++;
            else is++;
        }
        if (!st) {
            S->nact = ia;
            S->nsens = is;
            st = trip_compress(c, &tB, n, ia, 0, &S->Bu);
        }
        if (!st) st = trip_compress(c, &tC, is, n, 0, &S->Cy);
        trip_free(c, &tB);
        trip_free(c, &tC);
        if (st) goto done;
    }
    /* shaker and measurement points */
    for (i = 0; i < 2; i++) {
        const fe_point_def *pt = i == 0 ? md->shaker : md->meas;
        int np = i == 0 ? md->nshaker : md->nmeas;
        trip tW = {0, 0, NULL, NULL, NULL};
        for (k = 0; k < np && !st; k++) {
            const fe_group *g;
            double dn = sqrt(pt[k].dir[0] * pt[k].dir[0] +
                             pt[k].dir[1] * pt[k].dir[1] +
                             pt[k].dir[2] * pt[k].dir[2]);
            int q;
            snprintf(who, sizeof(who), "%s", pt[k].name);
            g = need_group(c, mesh, pt[k].group, who, &st);
            if (g == NULL) break;
            if (g->nnode != 1 || !active[g->node[0]]) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: group '%s' must be one "
                              "node of the shell (it has %d node%s%s)", who,
                              pt[k].group, g->nnode, g->nnode == 1 ? "" : "s",
                              g->nnode == 1 ? ", not on the shell" : "");
                break;
            }
            if (!(dn > 0) || !isfinite(dn)) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: direction must be a "
                              "nonzero vector", who);
                break;
            }
            for (q = 0; q < 3 && !st; q++) {
                int d = S->node_dof[6 * g->node[0] + q];
                if (d < 0 || pt[k].dir[q] == 0) continue;
                st = i == 0 ? trip_add(c, &tW, d, k, pt[k].dir[q] / dn)
                            : trip_add(c, &tW, k, d, pt[k].dir[q] / dn);
            }
        }
        if (!st) {
            if (i == 0) {
                S->nshaker = np;
                st = trip_compress(c, &tW, n, np, 0, &S->Ew);
            } else {
                S->nmeas = np;
                st = trip_compress(c, &tW, np, n, 0, &S->Cm);
            }
        }
        trip_free(c, &tW);
        if (st) goto done;
    }
    /* K and M from the pattern; springs and open-circuit stiffening (the
     * triplets tK) added through CHOLMOD */
    st = pat_values(c, P, Kx, &S->K);
    if (!st) st = pat_values(c, P, Mx, &S->M);
    if (st) goto done;
    if (tK.n > 0) {
        pz_sparse *E = NULL;
        st = trip_compress(c, &tK, n, n, 1, &E);
        if (!st) st = sparse_add_to(c, &S->K, E);
        pz_sparse_free(c, &E);
        if (st) goto done;
    }
    trip_free(c, &tK);
    if (md->rayleigh) {
        cholmod_common cm;
        cholmod_sparse vK, vM, *D;
        double al[2] = {md->alpha, 0}, be[2] = {md->beta, 0};
        int64_t nnz;
        cm_start(c, &cm);
        cm_view(S->K, &vK);
        cm_view(S->M, &vM);
        D = cholmod_l_add(&vM, &vK, al, be, 1, 1, &cm);
        if (D == NULL) {
            st = PZ_ERROR(c, cm.status == CHOLMOD_OUT_OF_MEMORY
                                 ? PZ_ERR_NOMEM : PZ_ERR_NUMERIC,
                          "cholmod_l_add failed (status %d)", cm.status);
        } else {
            nnz = ((int64_t *)D->p)[n];
            st = pz_sparse_new(c, n, n, nnz, 1, &S->Dd);
            if (!st) {
                memcpy(S->Dd->p, D->p, (size_t)(n + 1) * sizeof(int64_t));
                memcpy(S->Dd->i, D->i, (size_t)nnz * sizeof(int64_t));
                memcpy(S->Dd->x, D->x, (size_t)nnz * sizeof(double));
            }
        }
        cholmod_l_free_sparse(&D, &cm);
        cholmod_l_finish(&cm);
        st = cm_nomem(c, st);
        if (st) goto done;
    }
    *out = S;
    S = NULL;
done:
    trip_free(c, &tK);
    trip_free(c, &tP);
    trip_free(c, &tA);
    pz_free(c, ptop);
    pz_free(c, pbot);
    pz_free(c, active);
    pz_free(c, fixed);
    pz_free(c, lay);
    pz_free(c, kv);
    pz_free(c, pch);
    pz_free(c, eo);
    pz_free(c, Kx);
    pz_free(c, Mx);
    pz_sparse_free(c, &P);
    fe_system_free(c, &S);
    return st;
}

void fe_system_free(pz_ctx *c, fe_system **sys)
{
    fe_system *S;
    if (sys == NULL || *sys == NULL) return;
    S = *sys;
    pz_free(c, S->node_dof);
    pz_free(c, S->dof_tag);
    pz_free(c, S->dof_comp);
    pz_free(c, S->elem_section);
    pz_sparse_free(c, &S->K);
    pz_sparse_free(c, &S->M);
    pz_sparse_free(c, &S->Dd);
    pz_sparse_free(c, &S->Kuv);
    pz_sparse_free(c, &S->Bu_patch);
    pz_sparse_free(c, &S->Cy_patch);
    pz_free(c, S->cap);
    pz_free(c, S->patch_area);
    pz_sparse_free(c, &S->Bu);
    pz_sparse_free(c, &S->Cy);
    pz_sparse_free(c, &S->Ew);
    pz_sparse_free(c, &S->Cm);
    pz_free(c, S);
    *sys = NULL;
}

/* ---- solves ---------------------------------------------------------- */

/* 1-norm of a symmetric-lower CSC (max column sum of |A|). */
static double sym_norm1(const pz_sparse *A, double *work)
{
    int64_t q;
    int j;
    double mx = 0;
    for (j = 0; j < A->n; j++) work[j] = 0;
    for (j = 0; j < A->n; j++)
        for (q = A->p[j]; q < A->p[j + 1]; q++) {
            work[j] += fabs(A->x[q]);
            if (A->i[q] != j) work[A->i[q]] += fabs(A->x[q]);
        }
    for (j = 0; j < A->n; j++) mx = fmax(mx, work[j]);
    return mx;
}

static double vnorm(int n, const double *x)
{
    double s = 0;
    int k;
    for (k = 0; k < n; k++) s += x[k] * x[k];
    return sqrt(s);
}

/* Status for a failed CHOLMOD call. */
#define CM_ERR(cm) \
    ((cm).status == CHOLMOD_OUT_OF_MEMORY ? PZ_ERR_NOMEM : PZ_ERR_NUMERIC)

/* Factor K and solve K x = b; *growth = ||K||_1 ||x|| / ||b||. */
static int factor_solve(pz_ctx *c, const char *fn, const fe_system *sys,
                        const double *b, double *x, double *growth)
{
    cholmod_common cm;
    cholmod_sparse vK;
    cholmod_factor *L = NULL;
    cholmod_dense B, *X = NULL;
    double *work = NULL;
    int st = PZ_OK, n = sys->n;
    cm_start(c, &cm);
    cm_view(sys->K, &vK);
    memset(&B, 0, sizeof(B));
    B.nrow = (size_t)n;
    B.ncol = 1;
    B.nzmax = (size_t)n;
    B.d = (size_t)n;
    B.x = (void *)b;
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    L = cholmod_l_analyze(&vK, &cm);
    if (L == NULL) {
        st = pz_error_at(c, CM_ERR(cm), fn, __FILE__, __LINE__,
                      "cholmod_l_analyze failed (status %d)", cm.status);
        goto done;
    }
    {
        /* memory budget (core/mem.h) from the symbolic analysis: L's
         * values and indices (supernodal or simplicial) and workspace */
        char what[200];
        uint64_t need = L->is_super
            ? 8u * ((uint64_t)L->xsize + (uint64_t)L->ssize +
                    (uint64_t)L->maxcsize)
            : (uint64_t)(16.0 * cm.lnz);
        need += 32u * (uint64_t)n;
        snprintf(what, sizeof what, "fe: the Cholesky factor of K (%d DOFs, "
                 "nnz(L) = %.3g by CHOLMOD's analysis)", n, cm.lnz);
        st = pz_mem_require(c, need, what, FE_MEM_HINT);
        if (st) goto done;
    }
    cholmod_l_factorize(&vK, L, &cm);
    if (cm.status == CHOLMOD_NOT_POSDEF) {
        st = pz_error_at(c, PZ_ERR_INPUT, fn, __FILE__, __LINE__,
                         "K is not positive definite (column "
                      "%ld of %d): the model has a rigid-body or mechanism "
                      "mode, supports do not hold it (declare the case free,"
                      " or add supports)", (long)L->minor, n);
        goto done;
    }
    if (cm.status != CHOLMOD_OK) {
        st = pz_error_at(c, CM_ERR(cm), fn, __FILE__, __LINE__,
                      "cholmod_l_factorize failed (status %d)", cm.status);
        goto done;
    }
    X = cholmod_l_solve(CHOLMOD_A, L, &B, &cm);
    if (X == NULL) {
        st = pz_error_at(c, CM_ERR(cm), fn, __FILE__, __LINE__,
                      "cholmod_l_solve failed (status %d)", cm.status);
        goto done;
    }
    memcpy(x, X->x, (size_t)n * sizeof(double));
    work = (double *)pz_malloc(c, (size_t)n + 1, sizeof(double));
    if (work == NULL) { st = PZ_ERR_NOMEM; goto done; }
    *growth = sym_norm1(sys->K, work) * vnorm(n, x) /
              fmax(vnorm(n, b), 1e-300);
done:
    pz_free(c, work);
    cholmod_l_free_dense(&X, &cm);
    cholmod_l_free_factor(&L, &cm);
    cholmod_l_finish(&cm);
    return cm_nomem(c, st);
}

int fe_system_check_supported(pz_ctx *c, const fe_system *sys)
{
    double *b = NULL, *x = NULL, growth = 0;
    int st, k;
    uint64_t s = 0x9E3779B97F4A7C15ULL;
    if (sys->n == 0)
        return PZ_ERROR(c, PZ_ERR_INPUT, "the model has no free DOFs");
    b = (double *)pz_malloc(c, (size_t)sys->n, sizeof(double));
    x = (double *)pz_malloc(c, (size_t)sys->n, sizeof(double));
    if (b == NULL || x == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (k = 0; k < sys->n; k++) {           /* xorshift: deterministic */
        s ^= s << 13; s ^= s >> 7; s ^= s << 17;
        b[k] = (double)(s >> 11) / 9007199254740992.0 - 0.5;
    }
    st = factor_solve(c, "fe_system_check_supported", sys, b, x, &growth);
    if (!st && !(growth < 1e13))
        st = PZ_ERROR(c, PZ_ERR_INPUT, "K is singular to working precision "
                      "(growth %.3g): the model has a rigid-body or "
                      "mechanism mode, supports do not hold it (declare the "
                      "case free, or add supports)", growth);
done:
    pz_free(c, b);
    pz_free(c, x);
    return st;
}

int fe_static_solve(pz_ctx *c, const fe_system *sys, const double *f,
                    double *u)
{
    double growth, *r = NULL, *work = NULL, res;
    int st, k;
    st = factor_solve(c, "fe_static_solve", sys, f, u, &growth);
    if (st) return st;
    r = (double *)pz_calloc(c, (size_t)sys->n + 1, sizeof(double));
    work = (double *)pz_malloc(c, (size_t)sys->n + 1, sizeof(double));
    if (r == NULL || work == NULL) { st = PZ_ERR_NOMEM; goto done; }
    pz_sparse_gaxpy(sys->K, u, r);                 /* r = K u */
    for (k = 0; k < sys->n; k++) r[k] -= f[k];
    res = vnorm(sys->n, r) / (sym_norm1(sys->K, work) * vnorm(sys->n, u) +
                              vnorm(sys->n, f) + 1e-300);
    if (!(res < 1e-8))
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "static solve: scaled residual "
                      "%.3g >= 1e-8 (growth %.3g)", res, growth);
done:
    pz_free(c, r);
    pz_free(c, work);
    return st;
}

/* ---- loads ----------------------------------------------------------- */

int fe_load_area(pz_ctx *c, const fe_mesh *mesh, const fe_model *md,
                 const fe_system *sys, const char *group, double q,
                 const double dir[3], double *f)
{
    const fe_group *g = NULL;
    fe_layer *lay = NULL;
    fe_shell_out *eo = NULL;
    double dn = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    int st = PZ_OK, j, maxply = 0, k, ne;
    if (!(dn > 0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "area load: zero direction");
    if (group != NULL) {
        g = need_group(c, mesh, group, "area load", &st);
        if (g == NULL) return st;
    }
    for (k = 0; k < md->nsection; k++)
        if (md->section[k].nply > maxply) maxply = md->section[k].nply;
    lay = (fe_layer *)pz_malloc(c, (size_t)maxply + 2, sizeof(fe_layer));
    eo = (fe_shell_out *)pz_malloc(c, 1, sizeof(fe_shell_out));
    if (lay == NULL || eo == NULL) { st = PZ_ERR_NOMEM; goto done; }
    ne = g ? g->nelem : mesh->nelem;
    for (j = 0; j < ne; j++) {
        int e = g ? g->elem[j] : j, a, b, sec = sys->elem_section[e];
        fe_shell_in in;
        if (sec < 0) continue;
        make_input(mesh, md, e, sec, -1, -1, 1e-3, lay, &in);
        if (fe_shell_element(c, &in, eo) != PZ_OK) {
            st = elem_error(c, mesh, e, md->section[sec].name);
            goto done;
        }
        for (a = 0; a < mesh->eptr[e + 1] - mesh->eptr[e]; a++)
            for (b = 0; b < 3; b++) {
                int d = sys->node_dof[6 * mesh->enode[mesh->eptr[e] + a] + b];
                if (d >= 0) f[d] += q * eo->wnode[a] * dir[b] / dn;
            }
    }
done:
    pz_free(c, lay);
    pz_free(c, eo);
    return st;
}

int fe_load_line(pz_ctx *c, const fe_mesh *mesh, const fe_system *sys,
                 const char *group, double q, const double dir[3],
                 double *f)
{
    double dn = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    const fe_group *g;
    int st = PZ_OK, j, nline = 0;
    if (!(dn > 0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "line load: zero direction");
    g = need_group(c, mesh, group, "line load", &st);
    if (g == NULL) return st;
    for (j = 0; j < g->nelem; j++) {
        int e = g->elem[j], a, b;
        const int *en = mesh->enode + mesh->eptr[e];
        double L = 0;
        if (mesh->etype[e] != FE_LINE2) continue;
        nline++;
        for (b = 0; b < 3; b++) {
            double d = mesh->xyz[3 * en[1] + b] - mesh->xyz[3 * en[0] + b];
            L += d * d;
        }
        L = sqrt(L);
        for (a = 0; a < 2; a++)
            for (b = 0; b < 3; b++) {
                int d = sys->node_dof[6 * en[a] + b];
                if (d >= 0) f[d] += 0.5 * q * L * dir[b] / dn;
            }
    }
    if (nline == 0)
        return AERR(c, "line load: group '%s' has no line elements", group);
    return PZ_OK;
}

int fe_load_point(pz_ctx *c, const fe_system *sys, int node,
                  const double F[3], double *f)
{
    int b;
    if (node < 0 || node >= sys->nnode)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "node %d out of range", node);
    for (b = 0; b < 3; b++) {
        int d = sys->node_dof[6 * node + b];
        if (d >= 0) f[d] += F[b];
    }
    return PZ_OK;
}

int fe_load_patch_voltage(pz_ctx *c, const fe_system *sys, int patch,
                          double V, double *f)
{
    int64_t q;
    if (patch < 0 || patch >= sys->npatch)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "patch %d out of range", patch);
    for (q = sys->Bu_patch->p[patch]; q < sys->Bu_patch->p[patch + 1]; q++)
        f[sys->Bu_patch->i[q]] += V * sys->Bu_patch->x[q];
    return PZ_OK;
}

double fe_system_value(const fe_system *sys, const double *u, int node,
                       int comp)
{
    int d = sys->node_dof[6 * node + comp];
    return d >= 0 ? u[d] : 0.0;
}
