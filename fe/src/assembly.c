/* assembly.c: the global loop around the shell kernel, supports, patches,
 * channels, shaker and measurement points, loads and the static solve.
 *
 * Method (see fe/model.h for the equations): the symmetric-lower CSC
 * pattern of the free DOFs is built from the node graph (build_pattern:
 * node -> element lists and a marker, no sort of all pairs) and the
 * element matrices of fe_shell_element are scattered into it through
 * per-node-pair offsets (pattern_scatter, no search per entry); exact
 * zeros are dropped.  Springs and the open-circuit
 * stiffening k k' / C of voltage sensors are triplets that CHOLMOD
 * compresses (cholmod_l_triplet_to_sparse) and a sorted merge adds; Kuv
 * (n x npatch) is compressed from triplets too.  Results are core's
 * pz_sparse (int64 CSC, the layout of cholmod_l).  Fixed DOFs are never
 * numbered.
 * Workspace: the node graph (10 pairs per quadrilateral, 12 bytes each),
 * the pattern and two value arrays, one n-vector per channel at a time.
 * Failure modes: PZ_ERR_INPUT naming the group, element or item at fault;
 * PZ_ERR_NOMEM; PZ_ERR_NUMERIC (CHOLMOD failure, residual check).
 */
#include "fe/model.h"
#include "fe/part.h"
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

/* Errors of the helpers are reported as from fe_assemble. */
/* What to change when the model does not fit (core/mem.h). */
#define FE_MEM_HINT "use a coarser mesh (a larger element size in the " \
    ".geo, e.g. geometry.lc) or a machine with more memory"

#define AERR(c, ...) \
    pz_error_at((c), PZ_ERR_INPUT, "fe_assemble", __FILE__, __LINE__, \
                __VA_ARGS__)

const fe_group *fe_group_need(pz_ctx *c, const fe_mesh *mesh,
                              const char *group, const char *who, int *st)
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

/* ---- the DOF numbering (fe/part.h): sections, patch faces, supports,
 * with their checks; fe_assemble and the distributed assembly share it ---- */

void fe_layout_free(pz_ctx *c, fe_layout **L)
{
    if (L == NULL || *L == NULL) return;
    pz_free(c, (*L)->node_dof);
    pz_free(c, (*L)->active);
    pz_free(c, (*L)->elem_section);
    pz_free(c, (*L)->ptop);
    pz_free(c, (*L)->pbot);
    PZ_FREE(c, L);
}

int fe_layout_build(pz_ctx *c, const fe_mesh *mesh, const fe_model *md,
                    fe_layout **out)
{
    fe_layout *L = NULL;
    unsigned *fixed = NULL;
    int st = PZ_OK, e, k, i, n = 0;
    char who[256];

    *out = NULL;
    L = (fe_layout *)pz_calloc(c, 1, sizeof *L);
    if (L == NULL) return PZ_ERR_NOMEM;
    L->nnode = mesh->nnode;
    L->nelem = mesh->nelem;
    L->elem_section = (int *)pz_malloc(c, (size_t)mesh->nelem + 1, sizeof(int));
    L->ptop = (int *)pz_malloc(c, (size_t)mesh->nelem + 1, sizeof(int));
    L->pbot = (int *)pz_malloc(c, (size_t)mesh->nelem + 1, sizeof(int));
    L->active = (int *)pz_calloc(c, (size_t)mesh->nnode + 1, sizeof(int));
    L->node_dof = (int *)pz_malloc(c, 6 * (size_t)mesh->nnode + 1, sizeof(int));
    fixed = (unsigned *)pz_calloc(c, (size_t)mesh->nnode + 1, sizeof(unsigned));
    if (!L->elem_section || !L->ptop || !L->pbot || !L->active ||
        !L->node_dof || !fixed) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (e = 0; e < mesh->nelem; e++)
        L->elem_section[e] = L->ptop[e] = L->pbot[e] = -1;
    for (k = 0; k < md->nsection; k++) {
        const fe_section_def *s = &md->section[k];
        const fe_group *g = fe_group_need(c, mesh, s->group, s->name, &st);
        int j;
        if (g == NULL) goto done;
        if (s->nply <= 0) {
            st = AERR(c, "%s: no layers", s->name);
            goto done;
        }
        for (j = 0; j < s->nply; j++)
            if (!(s->ply[j].thickness > 0)) {
                st = AERR(c, "%s: layer %d: thickness %g "
                              "must be > 0", s->name, j + 1,
                              s->ply[j].thickness);
                goto done;
            }
        if (g->dim != 2) {
            st = AERR(c, "%s: group '%s' is not a surface "
                          "group", s->name, s->group);
            goto done;
        }
        for (j = 0; j < g->nelem; j++) {
            int el = g->elem[j];
            if (L->elem_section[el] >= 0) {
                st = AERR(c, "%s:%d: element %lld is in "
                              "two sections, %s and %s", mesh->path,
                              mesh->eline[el], (long long)mesh->etag[el],
                              md->section[L->elem_section[el]].name,
                              s->name);
                goto done;
            }
            L->elem_section[el] = k;
        }
    }
    if (md->nsection == 0) {
        st = AERR(c, "the model has no sections");
        goto done;
    }
    for (k = 0; k < md->npatch; k++) {
        const fe_patch_def *p = &md->patch[k];
        const fe_group *g;
        int j;
        snprintf(who, sizeof(who), "patch %s", p->name);
        g = fe_group_need(c, mesh, p->group, who, &st);
        if (g == NULL) goto done;
        if (g->dim != 2 || g->nelem == 0) {
            st = AERR(c, "%s: group '%s' has no surface "
                          "elements (an empty patch)", p->name, p->group);
            goto done;
        }
        if (p->mat == NULL || p->mat->type != FE_MAT_PIEZO) {
            st = AERR(c, "%s: the material is not "
                          "piezoelectric", p->name);
            goto done;
        }
        if (!(p->thickness > 0)) {
            st = AERR(c, "%s: thickness %g must be > 0",
                          p->name, p->thickness);
            goto done;
        }
        for (j = 0; j < g->nelem; j++) {
            int el = g->elem[j], *slot;
            if (L->elem_section[el] < 0) {
                st = AERR(c, "%s:%d: %s: element %lld "
                              "belongs to no section", mesh->path,
                              mesh->eline[el], p->name,
                              (long long)mesh->etag[el]);
                goto done;
            }
            slot = p->side == FE_SIDE_BOTTOM ? &L->pbot[el] : &L->ptop[el];
            if (*slot >= 0) {
                st = AERR(c, "%s:%d: patches %s and %s "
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
    for (e = 0; e < mesh->nelem; e++) {
        if (L->elem_section[e] < 0) continue;
        L->nshell++;
        for (i = mesh->eptr[e]; i < mesh->eptr[e + 1]; i++)
            L->active[mesh->enode[i]] = 1;
    }
    for (k = 0; k < md->nsupport; k++) {
        const fe_support_def *sp = &md->support[k];
        const fe_group *g = fe_group_need(c, mesh, sp->group, sp->name, &st);
        int j;
        if (g == NULL) goto done;
        for (j = 0; j < g->nnode; j++) {
            if (!L->active[g->node[j]]) {
                st = AERR(c, "%s: node %lld of group '%s' "
                              "is not a node of the shell", sp->name,
                              (long long)mesh->ntag[g->node[j]], sp->group);
                goto done;
            }
            fixed[g->node[j]] |= sp->fix;
        }
    }
    for (i = 0; i < mesh->nnode; i++)
        for (k = 0; k < 6; k++)
            L->node_dof[6 * i + k] =
                L->active[i] && !(fixed[i] & (1u << k)) ? n++ : -1;
    L->n = n;
    *out = L;
    L = NULL;
done:
    pz_free(c, fixed);
    fe_layout_free(c, &L);
    return st;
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

/* Symmetric-lower CSC pattern of K and M, and the scatter map into it.
 * The column of DOF d holds every DOF >= d of the nodes that share an
 * element, or one of the ncl extra cliques (cnode[cptr[k] .. cptr[k+1]):
 * the nodes of an open-circuit sensor channel, whose condensed stiffening
 * couples them all), with d's node (DOFs are numbered node by node, so rows come
 * sorted, node block after node block).  The node graph is built from
 * the node -> element lists with a marker (no sort of all pairs): nbr
 * lists, for each node b, the nodes q >= b sharing an element with it,
 * ascending (b itself first).  The scatter map: the entry (row r, column
 * d) of a node pair (q, b), q >= b, with q the k-th entry of b's list, is
 * at  p0[d] + boff[nptr[b] + k] + r. */
typedef struct pattern {
    pz_sparse *P;
    int64_t *nptr;      /* nnode + 1: b's list is nbr[nptr[b] .. nptr[b+1]) */
    int *nbr;
    int64_t *boff;      /* per list entry: rows before q's block in the
                           column minus q's first DOF                      */
    int64_t *p0;        /* per DOF d: p[d] - (d - first DOF of d's node)   */
} pattern;

/* Free the scatter map, keep P. */
static void pattern_free_map(pz_ctx *c, pattern *pt)
{
    pz_free(c, pt->nptr);
    pz_free(c, pt->nbr);
    pz_free(c, pt->boff);
    pz_free(c, pt->p0);
    pt->nptr = pt->boff = pt->p0 = NULL;
    pt->nbr = NULL;
}

static void pattern_free(pz_ctx *c, pattern *pt)
{
    pz_sparse_free(c, &pt->P);
    pz_free(c, pt->nptr);
    pz_free(c, pt->nbr);
    pz_free(c, pt->boff);
    pz_free(c, pt->p0);
    memset(pt, 0, sizeof(*pt));
}

static int build_pattern(pz_ctx *c, const fe_mesh *mesh,
                         const fe_system *S, int ncl, const int64_t *cptr,
                         const int *cnode, pattern *pt)
{
    int64_t np = 0, nent = 0, q, nnz = 0, nsum = 0;
    int64_t *eptr = NULL;
    int *elist = NULL, *mark = NULL, *first = NULL, *nfree = NULL;
    int e, a, b, nn = mesh->nnode, st = PZ_OK;
    char what[320];
    memset(pt, 0, sizeof(*pt));
    for (e = 0; e < mesh->nelem; e++)
        if (S->elem_section[e] >= 0) {
            int nv = mesh->eptr[e + 1] - mesh->eptr[e];
            np += (int64_t)nv * (nv + 1) / 2;   /* pairs q >= b */
            nsum += nv;
        }
    for (e = 0; e < ncl; e++) {                 /* extra cliques */
        int64_t nv = cptr[e + 1] - cptr[e];
        np += nv * (nv + 1) / 2;
        nsum += nv;
    }
    /* memory budget (core/mem.h), first the node graph: node -> element
     * lists (4 bytes per element node, 8 per node), the neighbour lists
     * and their offsets (4 + 8 bytes per node pair q >= b, before
     * duplicates are removed), three node arrays */
    snprintf(what, sizeof what, "fe: the node pairs of the mesh (%d nodes, "
             "%d elements)", nn, mesh->nelem);
    st = pz_mem_require(c, 4u * (uint64_t)nsum + 12u * (uint64_t)np +
                            28u * (uint64_t)nn, what, FE_MEM_HINT);
    if (st) goto done;
    eptr = (int64_t *)pz_calloc(c, (size_t)nn + 1, sizeof(int64_t));
    elist = (int *)pz_malloc(c, (size_t)nsum + 1, sizeof(int));
    mark = (int *)pz_malloc(c, (size_t)nn + 1, sizeof(int));
    first = (int *)pz_malloc(c, (size_t)nn + 1, sizeof(int));
    nfree = (int *)pz_calloc(c, (size_t)nn + 1, sizeof(int));
    pt->nptr = (int64_t *)pz_calloc(c, (size_t)nn + 1, sizeof(int64_t));
    pt->nbr = (int *)pz_malloc(c, (size_t)np + 1, sizeof(int));
    pt->boff = (int64_t *)pz_malloc(c, (size_t)np + 1, sizeof(int64_t));
    pt->p0 = (int64_t *)pz_malloc(c, (size_t)S->n + 1, sizeof(int64_t));
    if (!eptr || !elist || !mark || !first || !nfree || !pt->nptr ||
        !pt->nbr || !pt->boff || !pt->p0) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    /* node -> elements */
    for (e = 0; e < mesh->nelem; e++) {
        if (S->elem_section[e] < 0) continue;
        for (a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++)
            eptr[mesh->enode[a] + 1]++;
    }
    for (e = 0; e < ncl; e++)
        for (q = cptr[e]; q < cptr[e + 1]; q++) eptr[cnode[q] + 1]++;
    for (a = 0; a < nn; a++) eptr[a + 1] += eptr[a];
    for (e = 0; e < mesh->nelem; e++) {
        if (S->elem_section[e] < 0) continue;
        for (a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++)
            elist[eptr[mesh->enode[a]]++] = e;
    }
    for (e = 0; e < ncl; e++)          /* clique e is "element" nelem + e */
        for (q = cptr[e]; q < cptr[e + 1]; q++)
            elist[eptr[cnode[q]]++] = mesh->nelem + e;
    for (a = nn; a > 0; a--) eptr[a] = eptr[a - 1];
    eptr[0] = 0;
    /* free DOFs of each node: consecutive from first[] */
    for (b = 0; b < nn; b++) {
        first[b] = -1;
        mark[b] = -1;
        for (a = 0; a < 6; a++) {
            int d = S->node_dof[6 * b + a];
            if (d < 0) continue;
            if (first[b] < 0) first[b] = d;
            nfree[b]++;
        }
    }
    /* neighbour lists q >= b, ascending; offsets; column counts */
    for (b = 0; b < nn; b++) {
        int cnt = 0, i, j, *list = pt->nbr + nent;  /* sorted in place */
        int64_t cum = 0;
        for (q = eptr[b]; q < eptr[b + 1]; q++) {
            int el = elist[q];
            int64_t r0, r1, r;
            const int *nodes;
            if (el < mesh->nelem) {
                r0 = mesh->eptr[el];
                r1 = mesh->eptr[el + 1];
                nodes = mesh->enode;
            } else {
                r0 = cptr[el - mesh->nelem];
                r1 = cptr[el - mesh->nelem + 1];
                nodes = cnode;
            }
            for (r = r0; r < r1; r++) {
                int nq = nodes[r];
                if (nq < b || mark[nq] == b) continue;
                mark[nq] = b;
                list[cnt++] = nq;
            }
        }
        for (i = 1; i < cnt; i++) {                 /* insertion sort */
            int v = list[i];
            for (j = i; j > 0 && list[j - 1] > v; j--) list[j] = list[j - 1];
            list[j] = v;
        }
        for (i = 0; i < cnt; i++) {
            pt->boff[nent] = cum - (first[list[i]] >= 0 ? first[list[i]] : 0);
            cum += nfree[list[i]];
            nent++;
        }
        pt->nptr[b + 1] = nent;
        for (a = 0; a < nfree[b]; a++) nnz += cum - a;  /* column d = first+a */
    }
    /* then K and M, now that the pattern's size is known: the pattern
     * with K's values (16 bytes per entry; K is compacted in place), M's
     * values and rows (8 + 8), Rayleigh's Dd (16) and room for the merge
     * of stiffness entries outside the pattern (16): at most 64 bytes per
     * entry */
    snprintf(what, sizeof what, "fe: K and M of the mesh (%d DOFs, %lld "
             "nonzeros each in the lower triangle)", S->n, (long long)nnz);
    st = pz_mem_require(c, 64u * (uint64_t)nnz, what, FE_MEM_HINT);
    if (st) goto done;
    st = pz_sparse_new(c, S->n, S->n, nnz, 1, &pt->P);
    if (st) goto done;
    nnz = 0;
    pt->P->p[0] = 0;
    for (b = 0; b < nn; b++)
        for (a = 0; a < nfree[b]; a++) {
            int d = first[b] + a, r, cc;
            int64_t k;
            pt->p0[d] = nnz - a;
            for (k = pt->nptr[b]; k < pt->nptr[b + 1]; k++) {
                int nq = pt->nbr[k];
                for (cc = 0; cc < nfree[nq]; cc++) {
                    r = first[nq] + cc;
                    if (r >= d) {
                        pt->P->i[nnz] = r;
                        pt->P->x[nnz++] = 0;
                    }
                }
            }
            pt->P->p[d + 1] = nnz;
        }
done:
    pz_free(c, eptr);
    pz_free(c, elist);
    pz_free(c, mark);
    pz_free(c, first);
    pz_free(c, nfree);
    if (st) pattern_free(c, pt);
    return st;
}

/* Add element matrices K, M (nd x nd column-major, DOFs gd, -1 fixed) of
 * the nodes en[0..nv) into Kx, Mx at the pattern's positions. */
static void pattern_scatter(const pattern *pt, const int *en, int nv,
                            const int *gd, const double *K, const double *M,
                            double *Kx, double *Mx)
{
    int a, b, j, k, nd = 6 * nv;
    for (b = 0; b < nv; b++)
        for (a = 0; a < nv; a++) {
            int nb = en[b], na = en[a];
            int64_t ent, off;
            if (na < nb) continue;                   /* as (b, a) */
            for (ent = pt->nptr[nb]; pt->nbr[ent] != na; ent++) {}
            off = pt->boff[ent];
            for (k = 0; k < 6; k++) {
                int d = gd[6 * b + k];
                int64_t base;
                const double *Kc, *Mc;
                if (d < 0) continue;
                base = pt->p0[d] + off;
                Kc = K + (size_t)nd * (size_t)(6 * b + k) + 6 * a;
                Mc = M + (size_t)nd * (size_t)(6 * b + k) + 6 * a;
                for (j = 0; j < 6; j++) {
                    int r = gd[6 * a + j];
                    if (r < d) continue;         /* fixed, or upper */
                    Kx[base + r] += Kc[j];
                    Mx[base + r] += Mc[j];
                }
            }
        }
}

/* New CSC with the pattern of P and the values *x, exact zeros dropped:
 * *x is compacted in place and becomes the new matrix's values (*x is
 * NULL afterwards, also on failure, when it has been freed). */
static int pat_values(pz_ctx *c, const pz_sparse *P, double **x,
                      pz_sparse **A)
{
    int64_t q, nnz = 0, *ri = NULL;
    int j, st;
    double *v = *x;
    void *nv;
    *x = NULL;
    for (q = 0; q < P->p[P->n]; q++) nnz += v[q] != 0.0;
    st = pz_sparse_new(c, P->m, P->n, 1, 1, A);
    ri = (int64_t *)pz_malloc(c, (size_t)nnz + 1, sizeof(int64_t));
    if (st || ri == NULL) {
        pz_free(c, v);
        pz_free(c, ri);
        pz_sparse_free(c, A);
        return st ? st : PZ_ERR_NOMEM;
    }
    nnz = 0;
    (*A)->p[0] = 0;
    for (j = 0; j < P->n; j++) {
        for (q = P->p[j]; q < P->p[j + 1]; q++)
            if (v[q] != 0.0) {
                ri[nnz] = P->i[q];
                v[nnz++] = v[q];
            }
        (*A)->p[j + 1] = nnz;
    }
    nv = pz_realloc(c, v, (size_t)nnz + 1, sizeof(double));
    if (nv == NULL) {
        pz_free(c, v);
        pz_free(c, ri);
        pz_sparse_free(c, A);
        return PZ_ERR_NOMEM;
    }
    pz_free(c, (*A)->i);
    pz_free(c, (*A)->x);
    (*A)->i = ri;
    (*A)->x = (double *)nv;
    return PZ_OK;
}

/* Drop the exact zeros of P's values in place (its arrays shrunk). */
static int pat_compact(pz_ctx *c, pz_sparse *P)
{
    int64_t q, nnz = 0, start = 0;
    int j;
    void *ni, *nx;
    for (j = 0; j < P->n; j++) {
        int64_t end = P->p[j + 1];
        for (q = start; q < end; q++)
            if (P->x[q] != 0.0) {
                P->i[nnz] = P->i[q];
                P->x[nnz++] = P->x[q];
            }
        start = end;
        P->p[j + 1] = nnz;
    }
    ni = pz_realloc(c, P->i, (size_t)nnz + 1, sizeof(int64_t));
    if (ni == NULL) return PZ_ERR_NOMEM;
    P->i = (int64_t *)ni;
    nx = pz_realloc(c, P->x, (size_t)nnz + 1, sizeof(double));
    if (nx == NULL) return PZ_ERR_NOMEM;
    P->x = (double *)nx;
    return PZ_OK;
}

/* C = alpha A + beta B for sparse matrices of one shape with sorted
 * columns (both symmetric-lower here): a merge column by column, the
 * union of the two patterns (entries summing to zero kept), the values
 * alpha a + beta b in that order, as cholmod_l_add computes them. */
static int sparse_axpby(pz_ctx *c, double alpha, const pz_sparse *A,
                        double beta, const pz_sparse *B, pz_sparse **C)
{
    int64_t nnz = 0, pa, pb;
    int j, pass, st;
    *C = NULL;
    for (pass = 0; pass < 2; pass++) {
        nnz = 0;
        for (j = 0; j < A->n; j++) {
            int64_t ea = A->p[j + 1], eb = B->p[j + 1];
            pa = A->p[j];
            pb = B->p[j];
            while (pa < ea || pb < eb) {
                int64_t ra = pa < ea ? A->i[pa] : INT64_MAX;
                int64_t rb = pb < eb ? B->i[pb] : INT64_MAX;
                if (pass == 1) {
                    if (ra == rb) {
                        (*C)->i[nnz] = ra;
                        (*C)->x[nnz] = alpha * A->x[pa] + beta * B->x[pb];
                    } else if (ra < rb) {
                        (*C)->i[nnz] = ra;
                        (*C)->x[nnz] = alpha * A->x[pa];
                    } else {
                        (*C)->i[nnz] = rb;
                        (*C)->x[nnz] = beta * B->x[pb];
                    }
                }
                if (ra <= rb) pa++;
                if (rb <= ra) pb++;
                nnz++;
            }
            if (pass == 1) (*C)->p[j + 1] = nnz;
        }
        if (pass == 0) {
            st = pz_sparse_new(c, A->m, A->n, nnz, A->symmetric, C);
            if (st) return st;
            (*C)->p[0] = 0;
        }
    }
    return PZ_OK;
}

/* A = A + E (symmetric lower both); A replaced. */
static int sparse_add_to(pz_ctx *c, pz_sparse **A, const pz_sparse *E)
{
    pz_sparse *R = NULL;
    int st = sparse_axpby(c, 1.0, *A, 1.0, E, &R);
    if (st) return st;
    pz_sparse_free(c, A);
    *A = R;
    return PZ_OK;
}

/* ---- assembly -------------------------------------------------------- */

static int elem_min_node(const fe_mesh *mesh, int e)
{
    int a, m = mesh->enode[mesh->eptr[e]];
    for (a = mesh->eptr[e] + 1; a < mesh->eptr[e + 1]; a++)
        if (mesh->enode[a] < m) m = mesh->enode[a];
    return m;
}

int fe_assemble(pz_ctx *c, const fe_mesh *mesh, const fe_model *md,
                fe_system **out)
{
    fe_system *S = NULL;
    trip tK = {0, 0, NULL, NULL, NULL};
    trip tP = {0, 0, NULL, NULL, NULL}, tA = {0, 0, NULL, NULL, NULL};
    const int *ptop = NULL, *pbot = NULL, *active = NULL;
    int *pch = NULL;
    fe_layout *L = NULL;
    fe_layer *lay = NULL;
    double *kv = NULL;
    fe_shell_out *eo = NULL;
    pz_sparse *P = NULL;
    pattern pat = {NULL, NULL, NULL, NULL, NULL};
    int *order = NULL, *ocount = NULL, nact = 0, ie;
    pz_sparse *E = NULL;
    int64_t *cptr = NULL, ncnode = 0;
    int *cnode = NULL, *cmark = NULL, ncl = 0;
    double *Kx = NULL, *Mx = NULL;
    int st = PZ_OK, e, k, maxply = 0, n = 0, i;
    double drill = md->drill > 0 ? md->drill : FE_DRILL_DEFAULT;
    char who[256];

    *out = NULL;
    S = (fe_system *)pz_calloc(c, 1, sizeof(fe_system));
    if (S == NULL) return PZ_ERR_NOMEM;
    S->nnode = mesh->nnode;
    eo = (fe_shell_out *)pz_malloc(c, 1, sizeof(fe_shell_out));
    if (eo == NULL) { st = PZ_ERR_NOMEM; goto done; }
    /* sections -> elements, patches -> element faces, active nodes,
     * supports, DOF numbering */
    st = fe_layout_build(c, mesh, md, &L);
    if (st) goto done;
    S->elem_section = L->elem_section;
    S->node_dof = L->node_dof;
    L->elem_section = NULL;
    L->node_dof = NULL;
    ptop = L->ptop;
    pbot = L->pbot;
    active = L->active;
    n = L->n;
    for (k = 0; k < md->nsection; k++)
        if (md->section[k].nply > maxply) maxply = md->section[k].nply;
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
    /* the open-circuit (voltage) sensor channels couple all the nodes of
     * their patches: cliques of the pattern */
    for (k = 0; k < md->nchannel; k++) {
        const fe_channel_def *ch = &md->channel[k];
        int j;
        if (ch->role != FE_SENSOR || ch->output != FE_OUT_VOLTAGE) continue;
        for (j = 0; j < ch->npatch; j++) {
            const fe_group *g;
            if (ch->patch[j] < 0 || ch->patch[j] >= md->npatch) continue;
            g = fe_mesh_group(mesh, md->patch[ch->patch[j]].group);
            if (g != NULL) ncnode += g->nnode;
        }
        ncl++;
    }
    cptr = (int64_t *)pz_calloc(c, (size_t)ncl + 1, sizeof(int64_t));
    cnode = (int *)pz_malloc(c, (size_t)ncnode + 1, sizeof(int));
    cmark = (int *)pz_malloc(c, (size_t)mesh->nnode + 1, sizeof(int));
    if (!cptr || !cnode || !cmark) { st = PZ_ERR_NOMEM; goto done; }
    for (i = 0; i < mesh->nnode; i++) cmark[i] = -1;
    ncl = 0;
    ncnode = 0;
    for (k = 0; k < md->nchannel; k++) {
        const fe_channel_def *ch = &md->channel[k];
        int j, q;
        if (ch->role != FE_SENSOR || ch->output != FE_OUT_VOLTAGE) continue;
        for (j = 0; j < ch->npatch; j++) {
            const fe_group *g;
            if (ch->patch[j] < 0 || ch->patch[j] >= md->npatch) continue;
            g = fe_mesh_group(mesh, md->patch[ch->patch[j]].group);
            for (q = 0; g != NULL && q < g->nnode; q++)
                if (active[g->node[q]] && cmark[g->node[q]] != k) {
                    cmark[g->node[q]] = k;
                    cnode[ncnode++] = g->node[q];
                }
        }
        cptr[++ncl] = ncnode;
    }
    pz_free(c, cmark);
    cmark = NULL;
    st = build_pattern(c, mesh, S, ncl, cptr, cnode, &pat);
    pz_free(c, cptr);
    pz_free(c, cnode);
    cptr = NULL;
    cnode = NULL;
    if (st) goto done;
    P = pat.P;
    Kx = P->x;                        /* K's values in the pattern (zeros) */
    Mx = (double *)pz_calloc(c, (size_t)P->p[n] + 1, sizeof(double));
    if (Mx == NULL) { st = PZ_ERR_NOMEM; goto done; }
    /* elements in the order of their lowest node (a counting sort): the
     * scatter then walks the columns of K and M forward instead of at
     * random (gmsh numbers nodes and elements apart) */
    order = (int *)pz_malloc(c, (size_t)mesh->nelem + 1, sizeof(int));
    ocount = (int *)pz_calloc(c, (size_t)mesh->nnode + 1, sizeof(int));
    if (order == NULL || ocount == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (e = 0; e < mesh->nelem; e++) {
        if (S->elem_section[e] < 0) continue;
        ocount[elem_min_node(mesh, e) + 1]++;
    }
    for (i = 0; i < mesh->nnode; i++) ocount[i + 1] += ocount[i];
    for (e = 0; e < mesh->nelem; e++) {
        if (S->elem_section[e] < 0) continue;
        order[ocount[elem_min_node(mesh, e)]++] = e;
    }
    nact = ocount[mesh->nnode - 1 >= 0 ? mesh->nnode - 1 : 0];
    pz_free(c, ocount);
    ocount = NULL;
    for (ie = 0; ie < nact; ie++) {
        fe_shell_in in;
        int sec, nv, gd[24], a, b, side;
        e = order[ie];
        sec = S->elem_section[e];
        make_input(mesh, md, e, sec, ptop[e], pbot[e], drill, lay, &in);
        if (fe_shell_element(c, &in, eo) != PZ_OK) {
            /* report the first bad element in the file's order */
            c->status = PZ_OK;
            c->msg[0] = '\0';
            for (e = 0; e < mesh->nelem; e++) {
                sec = S->elem_section[e];
                if (sec < 0) continue;
                make_input(mesh, md, e, sec, ptop[e], pbot[e], drill, lay,
                           &in);
                if (fe_shell_element(c, &in, eo) != PZ_OK) break;
            }
            st = elem_error(c, mesh, e, md->section[sec].name);
            goto done;
        }
        S->nelem++;
        nv = mesh->eptr[e + 1] - mesh->eptr[e];
        for (a = 0; a < nv; a++)
            for (k = 0; k < 6; k++)
                gd[6 * a + k] =
                    S->node_dof[6 * mesh->enode[mesh->eptr[e] + a] + k];
        pattern_scatter(&pat, mesh->enode + mesh->eptr[e], nv, gd, eo->K,
                        eo->M, Kx, Mx);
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
    pattern_free_map(c, &pat);
    pz_free(c, order);
    order = NULL;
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
                /* into the pattern (the channel's clique is in it):
                 * rows nz[a] ascending, one walk down each column */
                for (b = 0; b < nnz && !st; b++) {
                    int64_t ptr = P->p[nz[b]], end = P->p[nz[b] + 1];
                    for (a = b; a < nnz && !st; a++) {
                        double v = kv[nz[a]] * kv[nz[b]] / cap;
                        while (ptr < end && P->i[ptr] < nz[a]) ptr++;
                        if (ptr < end && P->i[ptr] == nz[a])
                            Kx[ptr] += v;
                        else
                            st = trip_add(c, &tK, nz[a], nz[b], v);
                    }
                }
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
            g = fe_group_need(c, mesh, pt[k].group, who, &st);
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
     * triplets tK, compressed by CHOLMOD) added into the pattern where it
     * has the entry (springs: the diagonal), the rest merged */
    if (tK.n > 0) {
        int64_t q, r, kept = 0;
        int j;
        st = trip_compress(c, &tK, n, n, 1, &E);
        if (st) goto done;
        for (j = 0; j < n; j++) {
            int64_t start = kept;
            for (q = E->p[j]; q < E->p[j + 1]; q++) {
                int64_t lo = P->p[j], hi = P->p[j + 1] - 1, pos = -1;
                r = E->i[q];
                while (lo <= hi) {               /* rows of P sorted */
                    int64_t mid = lo + (hi - lo) / 2;
                    if (P->i[mid] == r) { pos = mid; break; }
                    if (P->i[mid] < r) lo = mid + 1;
                    else hi = mid - 1;
                }
                if (pos >= 0) {
                    Kx[pos] += E->x[q];
                } else {
                    E->i[kept] = r;
                    E->x[kept++] = E->x[q];
                }
            }
            E->p[j] = start;
        }
        E->p[n] = kept;
    }
    st = pat_values(c, P, &Mx, &S->M);   /* Mx becomes M's values */
    if (st) goto done;
    st = pat_compact(c, P);           /* K is the pattern, zeros dropped */
    if (st) goto done;
    S->K = P;
    pat.P = P = NULL;
    Kx = NULL;
    if (E != NULL && E->p[n] > 0) st = sparse_add_to(c, &S->K, E);
    pz_sparse_free(c, &E);
    if (st) goto done;
    trip_free(c, &tK);
    if (md->rayleigh) {
        st = sparse_axpby(c, md->alpha, S->M, md->beta, S->K, &S->Dd);
        if (st) goto done;
    }
    *out = S;
    S = NULL;
done:
    pz_free(c, cptr);
    pz_free(c, cnode);
    pz_free(c, cmark);
    pz_sparse_free(c, &E);
    trip_free(c, &tK);
    trip_free(c, &tP);
    trip_free(c, &tA);
    fe_layout_free(c, &L);           /* ptop, pbot, active */
    pz_free(c, order);
    pz_free(c, ocount);
    pz_free(c, lay);
    pz_free(c, kv);
    pz_free(c, pch);
    pz_free(c, eo);
    pz_free(c, Mx);
    pattern_free(c, &pat);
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
        g = fe_group_need(c, mesh, group, "area load", &st);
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
    g = fe_group_need(c, mesh, group, "line load", &st);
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
