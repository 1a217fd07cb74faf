/* energy.c: strain-energy fraction of each mode in each patch region
 * (definitions: reduce/energy.h).
 *
 * Method, per patch p: the region R_p (the elements of the patch's mesh
 * group) becomes a mesh of its own (fe_mesh_build: its elements in their
 * node order, its nodes) with one group per section and per patch that
 * meets it; a model with those sections and patches (no supports,
 * channels, springs, shaker or measurement points) is assembled by
 * fe_assemble, which runs the same element kernel on the same elements, so
 * K_p is exactly the sum of R_p's element stiffness matrices.  The region's
 * DOFs map back to fe's DOFs by (node tag, component) through dofmap.mtx;
 * DOFs fixed in the full model (absent from the dofmap) are zero in every
 * mode.  Then energy(p, i) = x' K_p x / lambda_i with x the mode on the
 * region.  Cost: one small assembly per patch and P sparse products.
 * Workspace: the region mesh and its system, three index arrays.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "reduce/energy.h"
#include "rd_internal.h"

/* full[6 k + comp - 1] = fe DOF of (mesh node k, comp), -1 when fixed */
static int rd_full_dofs(pz_ctx *c, const fe_mesh *mesh, const pz_mat *dm,
                        const char *dmname, int n, int **full)
{
    int *f;
    if (dm->m != n || dm->n != 2)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s is %d x %d, the modes have %d"
                        " DOFs (n x 2 expected: node tag, component)", dmname,
                        dm->m, dm->n, n);
    f = (int *)pz_malloc(c, 6 * (size_t)mesh->nnode, sizeof *f);
    if (f == NULL) return PZ_ERR_NOMEM;
    for (size_t k = 0; k < 6 * (size_t)mesh->nnode; k++) f[k] = -1;
    for (int d = 0; d < n; d++) {
        double tg = PZ_AT(dm, d, 0), cp = PZ_AT(dm, d, 1);
        int k = (int)cp, node;
        if (!(tg >= 1 && tg < 9.007199254740992e15 && tg == floor(tg)) ||
            (double)k != cp || k < 1 || k > 6) {
            pz_free(c, f);
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: row %d: (%g, %g) is not a"
                            " node tag and a component 1-6", dmname, d + 1, tg,
                            cp);
        }
        node = fe_mesh_node_index(mesh, (int64_t)tg);
        if (node < 0) {
            pz_free(c, f);
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: row %d: node tag %lld is not"
                            " in the mesh %s (fe artifacts are inconsistent)",
                            dmname, d + 1, (long long)tg, mesh->path);
        }
        f[6 * node + k - 1] = d;
    }
    *full = f;
    return PZ_OK;
}

/* The region mesh of patch p and the model on it; assembled into *sys.
 * nodes (new): region node k is mesh node nodes[k]. */
static int rd_region_system(pz_ctx *c, const fe_mesh *mesh,
                            const fe_model *model, const unsigned char *emask,
                            int p, fe_system **sys, int **nodes_out)
{
    const fe_group *g = fe_mesh_group(mesh, model->patch[p].group);
    int st = PZ_OK, ns = 0, ne, nsec = 0, npat = 0;
    int *map = NULL, *nodes = NULL, *etype = NULL, *enode = NULL, *sub = NULL;
    int *eloc = NULL;
    double *xyz = NULL;
    fe_mesh *sm = NULL;
    fe_section_def *sec = NULL;
    fe_patch_def *pat = NULL;
    fe_model smd;
    char (*gname)[32] = NULL;
    size_t nen = 0;

    *sys = NULL;
    *nodes_out = NULL;
    if (g == NULL || g->nelem == 0)
        return PZ_ERROR(c, PZ_ERR_INPUT, "patch %s: the mesh %s has no"
                        " elements in group %s", model->patch[p].name,
                        mesh->path, model->patch[p].group);
    ne = 0;
    for (int j = 0; j < g->nelem; j++)
        ne += emask == NULL || emask[g->elem[j]];
    if (ne == 0) return PZ_OK;             /* none of the region here */
    map = (int *)pz_malloc(c, (size_t)mesh->nnode, sizeof *map);
    eloc = (int *)pz_malloc(c, (size_t)mesh->nelem, sizeof *eloc);
    sub = (int *)pz_malloc(c, (size_t)ne, sizeof *sub);
    etype = (int *)pz_malloc(c, (size_t)ne, sizeof *etype);
    sec = (fe_section_def *)pz_calloc(c, (size_t)model->nsection + 1, sizeof *sec);
    pat = (fe_patch_def *)pz_calloc(c, (size_t)model->npatch + 1, sizeof *pat);
    gname = (char (*)[32])pz_malloc(c, (size_t)(model->nsection + model->npatch),
                                    sizeof *gname);
    if (!map || !eloc || !sub || !etype || !sec || !pat || !gname) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (int k = 0; k < mesh->nnode; k++) map[k] = -1;
    for (int e = 0; e < mesh->nelem; e++) eloc[e] = -1;
    for (int j = 0, q = 0; q < g->nelem; q++) {
        int e = g->elem[q];
        if (emask != NULL && !emask[e]) continue;
        eloc[e] = j;
        etype[j] = mesh->etype[e];
        nen += (size_t)(mesh->eptr[e + 1] - mesh->eptr[e]);
        for (int a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++)
            if (map[mesh->enode[a]] < 0) map[mesh->enode[a]] = ns++;
        j++;
    }
    nodes = (int *)pz_malloc(c, (size_t)ns, sizeof *nodes);
    xyz = (double *)pz_malloc(c, 3 * (size_t)ns, sizeof *xyz);
    enode = (int *)pz_malloc(c, nen, sizeof *enode);
    if (!nodes || !xyz || !enode) { st = PZ_ERR_NOMEM; goto done; }
    for (int k = 0; k < mesh->nnode; k++)
        if (map[k] >= 0) {
            nodes[map[k]] = k;
            memcpy(xyz + 3 * map[k], mesh->xyz + 3 * k, 3 * sizeof *xyz);
        }
    nen = 0;
    for (int q = 0; q < g->nelem; q++) {
        int e = g->elem[q];
        if (emask != NULL && !emask[e]) continue;
        for (int a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++)
            enode[nen++] = map[mesh->enode[a]];
    }
    st = fe_mesh_build(c, ns, xyz, ne, etype, enode, &sm);
    if (st != PZ_OK) goto done;
    /* one group per section and per patch that meets the region */
    for (int s = 0; s < model->nsection + model->npatch && st == PZ_OK; s++) {
        int is_sec = s < model->nsection;
        const char *gn = is_sec ? model->section[s].group
                                : model->patch[s - model->nsection].group;
        const fe_group *h = fe_mesh_group(mesh, gn);
        int k = 0;
        if (h == NULL) continue;
        for (int j = 0; j < h->nelem; j++)
            if (eloc[h->elem[j]] >= 0) sub[k++] = eloc[h->elem[j]];
        if (k == 0) continue;
        snprintf(gname[s], sizeof gname[s], "rd_region_%d", s);
        st = fe_mesh_group_add(c, sm, gname[s], 2, k, sub);
        if (st != PZ_OK) break;
        if (is_sec) {
            sec[nsec] = model->section[s];
            sec[nsec++].group = gname[s];
        } else {
            pat[npat] = model->patch[s - model->nsection];
            pat[npat++].group = gname[s];
        }
    }
    if (st != PZ_OK) goto done;
    memset(&smd, 0, sizeof smd);
    smd.drill = model->drill;
    smd.nsection = nsec;
    smd.section = sec;
    smd.npatch = npat;
    smd.patch = pat;
    st = fe_assemble(c, sm, &smd, sys);
    if (st == PZ_OK) {
        *nodes_out = nodes;
        nodes = NULL;
    }
done:
    fe_mesh_free(c, &sm);
    pz_free(c, map);
    pz_free(c, eloc);
    pz_free(c, sub);
    pz_free(c, etype);
    pz_free(c, enode);
    pz_free(c, nodes);
    pz_free(c, xyz);
    pz_free(c, sec);
    pz_free(c, pat);
    pz_free(c, gname);
    return st;
}

int rd_patch_energy_raw(pz_ctx *c, const fe_mesh *mesh,
                        const fe_model *model, const unsigned char *emask,
                        const int *full, const pz_mat *X, int P,
                        pz_mat *raw, double *area)
{
    int st = PZ_OK, np = model->npatch;
    int *nodes = NULL;
    double *x = NULL, *y = NULL;
    fe_system *sys = NULL;

    if (P < 1 || P > X->n || raw->m != np || raw->n != P)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "patch energy: P = %d of %d modes,"
                        " %d patches", P, X->n, np);
    for (int p = 0; p < np && st == PZ_OK; p++) {
        int ns;
        st = rd_region_system(c, mesh, model, emask, p, &sys, &nodes);
        if (st != PZ_OK) break;
        for (int i = 0; i < P; i++) PZ_AT(raw, p, i) = 0.0;
        area[p] = 0.0;
        if (sys == NULL) continue;            /* no element of it here */
        ns = sys->n;
        x = (double *)pz_malloc(c, (size_t)ns, sizeof *x);
        y = (double *)pz_malloc(c, (size_t)ns, sizeof *y);
        if (x == NULL || y == NULL) { st = PZ_ERR_NOMEM; break; }
        area[p] = sys->area;
        for (int i = 0; i < P; i++) {
            double e = 0.0;
            for (int d = 0; d < ns; d++) {
                /* region tags are 1..nnode of the region mesh */
                int k = nodes[sys->dof_tag[d] - 1];
                int f = full[6 * k + sys->dof_comp[d] - 1];
                x[d] = f >= 0 ? PZ_AT(X, f, i) : 0.0;
            }
            rd_sparse_mv(sys->K, x, y);                  /* y = K_p x */
            for (int d = 0; d < ns; d++) e += x[d] * y[d];
            PZ_AT(raw, p, i) = e;
        }
        PZ_FREE(c, &x);
        PZ_FREE(c, &y);
        PZ_FREE(c, &nodes);
        fe_system_free(c, &sys);
    }
    fe_system_free(c, &sys);
    pz_free(c, nodes);
    pz_free(c, x);
    pz_free(c, y);
    return st;
}

int rd_patch_energy(pz_ctx *c, const fe_mesh *mesh, const fe_model *model,
                    const pz_mat *dofmap, const char *dofmap_name,
                    const rd_modes *md, int P, pz_mat **energy, double **area)
{
    int st = PZ_OK, np = model->npatch;
    int *full = NULL;

    *energy = NULL;
    *area = NULL;
    if (P < 1 || P > md->r || np < 1)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "patch energy: P = %d of %d modes,"
                        " %d patches", P, md->r, np);
    st = rd_full_dofs(c, mesh, dofmap, dofmap_name, md->n, &full);
    if (st == PZ_OK) st = pz_mat_new(c, np, P, energy);
    if (st != PZ_OK) goto done;
    *area = (double *)pz_calloc(c, (size_t)np, sizeof(double));
    if (*area == NULL) { st = PZ_ERR_NOMEM; goto done; }
    st = rd_patch_energy_raw(c, mesh, model, NULL, full, md->Phi, P, *energy,
                             *area);
    /* fraction of the mode's strain energy, phi' K phi = lambda */
    for (int p = 0; st == PZ_OK && p < np; p++)
        for (int i = 0; i < P; i++)
            PZ_AT(*energy, p, i) = md->lambda[i] > 0
                                   ? PZ_AT(*energy, p, i) / md->lambda[i] : 0.0;
done:
    if (st != PZ_OK) {
        pz_mat_free(c, energy);
        PZ_FREE(c, area);
    }
    pz_free(c, full);
    return st;
}
