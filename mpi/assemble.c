/* assemble.c: the distributed model (pzm.h).
 *
 * Every rank holds the whole mesh (rank 0 reads the file, or meshes the
 * .geo, and broadcasts its bytes) and fe's DOF numbering (fe_layout_build).
 * The shell elements are partitioned through PETSc: their dual graph
 * (elements sharing an edge, i.e. two nodes) as an MPIAdj matrix, split by
 * MatPartitioning (PT-Scotch; "current" on one rank).  A node belongs to the
 * lowest rank among its elements' owners; the PETSc numbering takes the
 * ranks' nodes in turn, each node's free DOFs in fe's order, so that every
 * rank's rows are contiguous.  Each rank assembles its elements with fe's
 * own routine (fe_part_assemble) into MPIAIJ K and M preallocated from the
 * node graph; the patch couplings are gathered and summed on every rank,
 * and fe_part_finish gives springs, open-circuit stiffening, Bu, Cy, Ew,
 * Cm, which every rank adds for its own rows.
 * Memory per rank: the mesh and numbering (O(nodes)), its share of K and M.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "core/mem.h"
#include "core/stage.h"
#include "pzm.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* rank 0 reads or meshes, broadcasts the file bytes, others parse */
static int read_mesh(pz_ctx *c, const pz_case *cs, const fe_case_model *cm,
                     const char *dir, fe_mesh **mesh)
{
    int st = PZ_OK;
    char *buf = NULL, name[4096] = "";
    size_t len = 0;
    long long blen = 0;
    if (pzm_rank == 0) {
        st = fe_case_mesh(c, cs, cm, dir, mesh);
        if (st == PZ_OK && pzm_size > 1) {
            snprintf(name, sizeof name, "%s", (*mesh)->path);
            st = pz_read_file(c, (*mesh)->path, &buf, &len);
            blen = (long long)len;
        }
    }
    st = pzm_agree(c, st);
    if (st < 0 || pzm_size == 1) goto done;
    MPI_Bcast(name, (int)sizeof name, MPI_CHAR, 0, PETSC_COMM_WORLD);
    MPI_Bcast(&blen, 1, MPI_LONG_LONG, 0, PETSC_COMM_WORLD);
    if (pzm_rank != 0) {
        buf = (char *)pz_malloc(c, (size_t)blen + 1, 1);
        if (buf == NULL) st = PZ_ERR_NOMEM;
    }
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    for (long long off = 0; off < blen;) {       /* in chunks below 2 GiB */
        long long k = blen - off > (1LL << 30) ? (1LL << 30) : blen - off;
        MPI_Bcast(buf + off, (int)k, MPI_CHAR, 0, PETSC_COMM_WORLD);
        off += k;
    }
    if (pzm_rank != 0) st = fe_mesh_parse(c, name, buf, (size_t)blen, mesh);
    st = pzm_agree(c, st);
done:
    pz_free(c, buf);
    return st;
}

/* owner[k] of each of the ns shell elements (shell[k] mesh indices) */
static int partition(pz_ctx *c, pzm_model *m, const int *shell, int ns,
                     int *owner)
{
    const fe_mesh *mesh = m->mesh;
    int st = PZ_OK, k, e0, e1, nloc, *nptr = NULL, *nel = NULL, *mark = NULL;
    int *cnt = NULL, *sid = NULL;
    PetscInt *ia = NULL, *ja = NULL;
    Mat adj = NULL;
    MatPartitioning part = NULL;
    IS is = NULL, isall = NULL;
    const PetscInt *idx;

    if (pzm_size == 1) {
        for (k = 0; k < ns; k++) owner[k] = 0;
        m->partitioner = "current";
        return PZ_OK;
    }
    e0 = (int)((long long)ns * pzm_rank / pzm_size);
    e1 = (int)((long long)ns * (pzm_rank + 1) / pzm_size);
    nloc = e1 - e0;
    /* node -> shell elements (indices into shell[]) */
    nptr = (int *)pz_calloc(c, (size_t)mesh->nnode + 1, sizeof(int));
    sid = (int *)pz_malloc(c, (size_t)mesh->nelem + 1, sizeof(int));
    if (nptr == NULL || sid == NULL) { st = PZ_ERR_NOMEM; goto agree; }
    for (k = 0; k < ns; k++) {
        int e = shell[k], a;
        sid[e] = k;
        for (a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++)
            nptr[mesh->enode[a] + 1]++;
    }
    for (k = 0; k < mesh->nnode; k++) nptr[k + 1] += nptr[k];
    nel = (int *)pz_malloc(c, (size_t)nptr[mesh->nnode] + 1, sizeof(int));
    mark = (int *)pz_malloc(c, (size_t)ns + 1, sizeof(int));
    cnt = (int *)pz_calloc(c, (size_t)ns + 1, sizeof(int));
    if (nel == NULL || mark == NULL || cnt == NULL) {
        st = PZ_ERR_NOMEM;
        goto agree;
    }
    {
        int *fill = (int *)pz_malloc(c, (size_t)mesh->nnode + 1, sizeof(int));
        if (fill == NULL) { st = PZ_ERR_NOMEM; goto agree; }
        memcpy(fill, nptr, (size_t)mesh->nnode * sizeof(int));
        for (k = 0; k < ns; k++) {
            int e = shell[k], a;
            for (a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++)
                nel[fill[mesh->enode[a]]++] = k;
        }
        pz_free(c, fill);
    }
    for (k = 0; k < ns; k++) mark[k] = -1;
    /* dual graph rows of the local elements: neighbours sharing >= 2
     * nodes (an edge) */
    PZM_TRY(c, st, PetscMalloc1(nloc + 1, &ia));
    if (st == PZ_OK) {
        int cap = 8 * nloc + 8, used = 0;
        PZM_TRY(c, st, PetscMalloc1(cap, &ja));
        if (st == PZ_OK) ia[0] = 0;
        for (k = e0; st == PZ_OK && k < e1; k++) {
            int e = shell[k], a, q;
            int list[64], nl = 0;
            for (a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++) {
                int v = mesh->enode[a];
                for (q = nptr[v]; q < nptr[v + 1]; q++) {
                    int o = nel[q];
                    if (o == k) continue;
                    if (mark[o] != k) {
                        mark[o] = k;
                        cnt[o] = 0;
                    }
                    if (++cnt[o] == 2 && nl < 64) list[nl++] = o;
                }
            }
            if (used + nl > cap) {
                PetscInt *nj = NULL;
                cap = 2 * (used + nl);
                PZM_TRY(c, st, PetscMalloc1(cap, &nj));
                if (st != PZ_OK) break;
                memcpy(nj, ja, (size_t)used * sizeof(PetscInt));
                PZM_TRY(c, st, PetscFree(ja));
                ja = nj;
            }
            /* sorted, as MPIAdj wants */
            for (a = 1; a < nl; a++) {
                int v = list[a], b;
                for (b = a; b > 0 && list[b - 1] > v; b--) list[b] = list[b - 1];
                list[b] = v;
            }
            for (a = 0; a < nl; a++) ja[used++] = list[a];
            ia[k - e0 + 1] = used;
        }
    }
agree:
    /* the local graph is made: every rank's status before the collective
     * partitioning */
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    PZM_CALL(c, st, MatCreateMPIAdj(PETSC_COMM_WORLD, nloc, ns, ia, ja, NULL,
                                    &adj));
    ia = NULL;                       /* owned by adj now */
    ja = NULL;
    PZM_CALL(c, st, MatPartitioningCreate(PETSC_COMM_WORLD, &part));
    PZM_CALL(c, st, MatPartitioningSetAdjacency(part, adj));
    PZM_CALL(c, st, MatPartitioningSetNParts(part, pzm_size));
#ifdef PETSC_HAVE_PTSCOTCH
    PZM_CALL(c, st, MatPartitioningSetType(part, MATPARTITIONINGPTSCOTCH));
    m->partitioner = "ptscotch";
#else
    PZM_CALL(c, st, MatPartitioningSetType(part, MATPARTITIONINGAVERAGE));
    m->partitioner = "average";
#endif
    PZM_CALL(c, st, MatPartitioningSetFromOptions(part));
    {
        MatPartitioningType t;
        PZM_CALL(c, st, MatPartitioningGetType(part, &t));
        if (strcmp(t, m->partitioner) != 0) m->partitioner = t;
    }
    PZM_CALL(c, st, MatPartitioningApply(part, &is));
    PZM_CALL(c, st, ISAllGather(is, &isall));
    PZM_CALL(c, st, ISGetIndices(isall, &idx));
    for (k = 0; k < ns; k++) owner[k] = (int)idx[k];
    PZM_CALL(c, st, ISRestoreIndices(isall, &idx));
done:
    if (ia) PetscFree(ia);
    if (ja) PetscFree(ja);
    ISDestroy(&is);
    ISDestroy(&isall);
    MatPartitioningDestroy(&part);
    MatDestroy(&adj);
    pz_free(c, nptr);
    pz_free(c, nel);
    pz_free(c, mark);
    pz_free(c, cnt);
    pz_free(c, sid);
    return st;
}

/* vectors of the columns of a sparse n x k (cols = 1) or the rows of a
 * k x n (cols = 0) in PETSc order */
static int make_vecs(pz_ctx *c, pzm_model *m, const pz_sparse *A, int cols,
                     int k, Vec **out)
{
    int st = PZ_OK, j;
    int64_t q;
    Vec *v = NULL;
    *out = NULL;
    if (k == 0) return PZ_OK;
    v = (Vec *)pz_calloc(c, (size_t)k, sizeof(Vec));
    st = pzm_agree(c, v ? PZ_OK : PZ_ERR_NOMEM);
    if (st < 0) return st;
    for (j = 0; j < k; j++) {
        PZM_CALL(c, st, MatCreateVecs(m->K, &v[j], NULL));
        PZM_CALL(c, st, VecSet(v[j], 0.0));
    }
    for (j = 0; st == PZ_OK && j < A->n; j++)
        for (q = A->p[j]; st == PZ_OK && q < A->p[j + 1]; q++) {
            int dof = cols ? (int)A->i[q] : j, which = cols ? j : (int)A->i[q];
            PetscInt gi = m->perm[dof];
            if (gi < m->rstart || gi >= m->rend) continue;
            PZM_TRY(c, st, VecSetValue(v[which], gi, A->x[q], INSERT_VALUES));
        }
    st = pzm_agree(c, st);              /* before the collective assembly */
    if (st < 0) goto done;
    for (j = 0; j < k; j++) {
        PZM_CALL(c, st, VecAssemblyBegin(v[j]));
        PZM_CALL(c, st, VecAssemblyEnd(v[j]));
    }
    *out = v;
    v = NULL;
done:
    if (v != NULL) {
        for (j = 0; j < k; j++) VecDestroy(&v[j]);
        pz_free(c, v);
    }
    return st;
}

static void free_vecs(pz_ctx *c, Vec **v, int k)
{
    if (*v == NULL) return;
    for (int j = 0; j < k; j++) VecDestroy(&(*v)[j]);
    PZ_FREE(c, v);
}

void pzm_model_free(pz_ctx *c, pzm_model *m)
{
    free_vecs(c, &m->Bu, m->nu);
    free_vecs(c, &m->Ew, m->nw);
    free_vecs(c, &m->Bp, m->np);
    free_vecs(c, &m->Cy, m->ny);
    free_vecs(c, &m->Cm, m->nm);
    free_vecs(c, &m->Cp, m->np);
    MatDestroy(&m->K);
    MatDestroy(&m->M);
    pz_free(c, m->perm);
    pz_free(c, m->iperm);
    pz_free(c, m->mine);
    fe_system_free(c, &m->fin);
    fe_layout_free(c, &m->L);
    fe_mesh_free(c, &m->mesh);
    fe_case_model_free(c, &m->cm);
    memset(m, 0, sizeof *m);
}

/* add the symmetric-lower CSC A (rows/cols through map[] to fe DOFs, -1
 * dropped; map NULL: identity) to the matrix B; only_own: rows this rank
 * owns (the other half mirrored by their owners) */
static int add_sym(pz_ctx *c, pzm_model *m, Mat B, const pz_sparse *A,
                   const int *map, int only_own)
{
    int st = PZ_OK, j;
    int64_t q;
    PetscInt *rows = NULL;
    PetscScalar *vals = NULL;
    int maxc = 1;
    for (j = 0; j < A->n; j++)
        if (A->p[j + 1] - A->p[j] > maxc) maxc = (int)(A->p[j + 1] - A->p[j]);
    rows = (PetscInt *)pz_malloc(c, (size_t)maxc, sizeof *rows);
    vals = (PetscScalar *)pz_malloc(c, (size_t)maxc, sizeof *vals);
    if (rows == NULL || vals == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (j = 0; j < A->n; j++) {
        int dj = map ? map[j] : j, nr = 0, nrow = 0;
        PetscInt gj;
        if (dj < 0) continue;
        gj = m->perm[dj];
        for (q = A->p[j]; q < A->p[j + 1]; q++) {
            int di = map ? map[A->i[q]] : (int)A->i[q];
            PetscInt gi;
            if (di < 0) continue;
            gi = m->perm[di];
            /* (gi, gj) */
            if (!only_own || (gi >= m->rstart && gi < m->rend))
                PZM_TRY(c, st, MatSetValue(B, gi, gj, A->x[q], ADD_VALUES));
            if (st != PZ_OK) goto done;
            /* mirrored (gj, gi) */
            if (A->i[q] != j) {
                rows[nr] = gi;
                vals[nr++] = A->x[q];
            }
            nrow++;
        }
        if (nr > 0 && (!only_own || (gj >= m->rstart && gj < m->rend)))
            PZM_TRY(c, st, MatSetValues(B, 1, &gj, nr, rows, vals,
                                        ADD_VALUES));
        if (st != PZ_OK) goto done;
        (void)nrow;
    }
done:
    pz_free(c, rows);
    pz_free(c, vals);
    return st;
}

int pzm_model_build(pz_ctx *c, const pz_case *cs, const char *scratch_dir,
                    pzm_model *m)
{
    int st = PZ_OK, k, ns = 0, *shell = NULL, *owner = NULL, *nown = NULL;
    int *mine = NULL, nmine = 0, *cntr = NULL;
    fe_part *P = NULL;
    const fe_mesh *mesh;
    const fe_layout *L;
    double t0 = now();
    PetscInt *dnz = NULL, *onz = NULL, nloc;

    memset(m, 0, sizeof *m);
    st = fe_case_model_read(c, cs, &m->cm);
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    st = read_mesh(c, cs, m->cm, scratch_dir, &m->mesh);
    if (st < 0) goto done;
    mesh = m->mesh;
    m->t_mesh = now() - t0;
    st = fe_layout_build(c, mesh, &m->cm->model, &m->L);
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    L = m->L;
    m->n = L->n;
    if (m->n == 0) {
        st = pzm_agree(c, PZ_ERROR(c, PZ_ERR_INPUT, "the model has no free "
                                   "DOFs"));
        goto done;
    }

    /* partition the shell elements */
    t0 = now();
    shell = (int *)pz_malloc(c, (size_t)L->nshell + 1, sizeof(int));
    owner = (int *)pz_malloc(c, (size_t)L->nshell + 1, sizeof(int));
    nown = (int *)pz_malloc(c, (size_t)mesh->nnode + 1, sizeof(int));
    m->perm = (int *)pz_malloc(c, (size_t)m->n + 1, sizeof(int));
    m->iperm = (int *)pz_malloc(c, (size_t)m->n + 1, sizeof(int));
    cntr = (int *)pz_calloc(c, (size_t)pzm_size + 1, sizeof(int));
    if (!shell || !owner || !nown || !m->perm || !m->iperm || !cntr)
        st = PZ_ERR_NOMEM;
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    for (k = 0; k < mesh->nelem; k++)
        if (L->elem_section[k] >= 0) shell[ns++] = k;
    m->nelem = ns;
    st = partition(c, m, shell, ns, owner);
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    /* node owner: the lowest rank among its elements' */
    for (k = 0; k < mesh->nnode; k++) nown[k] = pzm_size;
    for (k = 0; k < ns; k++) {
        int e = shell[k], a;
        for (a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++)
            if (owner[k] < nown[mesh->enode[a]]) nown[mesh->enode[a]] = owner[k];
    }
    /* PETSc numbering: ranks in turn, nodes ascending, fe's DOF order */
    for (k = 0; k < mesh->nnode; k++)
        if (nown[k] < pzm_size)
            for (int a = 0; a < 6; a++)
                if (L->node_dof[6 * k + a] >= 0) cntr[nown[k] + 1]++;
    for (k = 0; k < pzm_size; k++) cntr[k + 1] += cntr[k];
    m->rstart = cntr[pzm_rank];
    m->rend = cntr[pzm_rank + 1];
    for (k = 0; k < mesh->nnode; k++)
        if (nown[k] < pzm_size)
            for (int a = 0; a < 6; a++) {
                int d = L->node_dof[6 * k + a];
                if (d < 0) continue;
                m->perm[d] = cntr[nown[k]]++;
                m->iperm[m->perm[d]] = d;
            }
    m->t_partition = now() - t0;

    /* the local elements, fe's routine */
    t0 = now();
    mine = (int *)pz_malloc(c, (size_t)ns + 1, sizeof(int));
    if (mine == NULL) st = PZ_ERR_NOMEM;
    for (k = 0; st == PZ_OK && k < ns; k++)
        if (owner[k] == pzm_rank) mine[nmine++] = shell[k];
    m->nelem_local = nmine;
    if (st == PZ_OK)
        st = fe_part_assemble(c, mesh, &m->cm->model, L, nmine, mine, &P);
    st = pzm_agree(c, st);
    if (st < 0) goto done;

    /* patch couplings and capacitances, summed on every rank */
    {
        int np = m->cm->model.npatch, nloc_t = 0, *counts = NULL, *displ = NULL;
        int64_t *ti = NULL, *tj = NULL, *ai = NULL, *aj = NULL;
        double *tx = NULL, *ax = NULL, *cap = NULL, *capsum = NULL;
        double ma[2] = {0, 0}, mb[2];
        pz_sparse *Kuv = NULL;
        long long tot = 0;
        const fe_system *S = P->sys;
        if (S != NULL) nloc_t = (int)S->Kuv->p[S->Kuv->n];
        counts = (int *)pz_malloc(c, (size_t)pzm_size, sizeof(int));
        displ = (int *)pz_malloc(c, (size_t)pzm_size, sizeof(int));
        ti = (int64_t *)pz_malloc(c, (size_t)nloc_t + 1, sizeof(int64_t));
        tj = (int64_t *)pz_malloc(c, (size_t)nloc_t + 1, sizeof(int64_t));
        tx = (double *)pz_malloc(c, (size_t)nloc_t + 1, sizeof(double));
        cap = (double *)pz_calloc(c, (size_t)np + 1, sizeof(double));
        capsum = (double *)pz_calloc(c, (size_t)np + 1, sizeof(double));
        if (!counts || !displ || !ti || !tj || !tx || !cap || !capsum)
            st = PZ_ERR_NOMEM;
        if (st == PZ_OK && S != NULL) {
            int nt = 0;
            for (int j = 0; j < S->Kuv->n; j++)
                for (int64_t q = S->Kuv->p[j]; q < S->Kuv->p[j + 1]; q++) {
                    int d = P->gdof[S->Kuv->i[q]];
                    if (d < 0) continue;
                    ti[nt] = d;
                    tj[nt] = P->gpatch[j];
                    tx[nt++] = S->Kuv->x[q];
                }
            nloc_t = nt;
            for (int j = 0; j < S->npatch; j++) cap[P->gpatch[j]] += S->cap[j];
            ma[0] = S->mass;
            ma[1] = S->area;
        }
        st = pzm_agree(c, st);
        if (st == PZ_OK) {
            MPI_Allgather(&nloc_t, 1, MPI_INT, counts, 1, MPI_INT,
                          PETSC_COMM_WORLD);
            for (int r = 0; r < pzm_size; r++) {
                displ[r] = (int)tot;
                tot += counts[r];
            }
            ai = (int64_t *)pz_malloc(c, (size_t)tot + 1, sizeof(int64_t));
            aj = (int64_t *)pz_malloc(c, (size_t)tot + 1, sizeof(int64_t));
            ax = (double *)pz_malloc(c, (size_t)tot + 1, sizeof(double));
            if (!ai || !aj || !ax) st = PZ_ERR_NOMEM;
        }
        st = pzm_agree(c, st);
        if (st == PZ_OK) {
            MPI_Allgatherv(ti, nloc_t, MPI_INT64_T, ai, counts, displ,
                           MPI_INT64_T, PETSC_COMM_WORLD);
            MPI_Allgatherv(tj, nloc_t, MPI_INT64_T, aj, counts, displ,
                           MPI_INT64_T, PETSC_COMM_WORLD);
            MPI_Allgatherv(tx, nloc_t, MPI_DOUBLE, ax, counts, displ,
                           MPI_DOUBLE, PETSC_COMM_WORLD);
            MPI_Allreduce(cap, capsum, np, MPI_DOUBLE, MPI_SUM,
                          PETSC_COMM_WORLD);
            MPI_Allreduce(ma, mb, 2, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
            m->mass = mb[0];
            m->area = mb[1];
            st = pz_sparse_from_triplets(c, m->n, np, 0, (int64_t)tot, ai, aj,
                                         ax, &Kuv);
            if (st == PZ_OK)
                st = fe_part_finish(c, mesh, &m->cm->model, L, Kuv, capsum,
                                    &m->fin);
        }
        pz_sparse_free(c, &Kuv);
        pz_free(c, counts);
        pz_free(c, displ);
        pz_free(c, ti);
        pz_free(c, tj);
        pz_free(c, tx);
        pz_free(c, ai);
        pz_free(c, aj);
        pz_free(c, ax);
        pz_free(c, cap);
        pz_free(c, capsum);
        st = pzm_agree(c, st);
        if (st < 0) goto done;
    }

    /* preallocation from the node graph (all elements at a node, any
     * owner) and the extra entries of finish's K */
    nloc = m->rend - m->rstart;
    dnz = (PetscInt *)pz_calloc(c, (size_t)nloc + 1, sizeof(PetscInt));
    onz = (PetscInt *)pz_calloc(c, (size_t)nloc + 1, sizeof(PetscInt));
    if (dnz == NULL || onz == NULL) st = PZ_ERR_NOMEM;
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    {
        int *nptr = (int *)pz_calloc(c, (size_t)mesh->nnode + 1, sizeof(int));
        int *nel = NULL, *mark = NULL;
        if (nptr == NULL) st = PZ_ERR_NOMEM;
        for (k = 0; st == PZ_OK && k < ns; k++)
            for (int a = mesh->eptr[shell[k]]; a < mesh->eptr[shell[k] + 1]; a++)
                nptr[mesh->enode[a] + 1]++;
        for (k = 0; st == PZ_OK && k < mesh->nnode; k++) nptr[k + 1] += nptr[k];
        if (st == PZ_OK) {
            nel = (int *)pz_malloc(c, (size_t)nptr[mesh->nnode] + 1, sizeof(int));
            mark = (int *)pz_malloc(c, (size_t)mesh->nnode + 1, sizeof(int));
            if (nel == NULL || mark == NULL) st = PZ_ERR_NOMEM;
        }
        if (st == PZ_OK) {
            int *fill = nown;            /* reused as a fill pointer */
            memcpy(fill, nptr, (size_t)mesh->nnode * sizeof(int));
            for (k = 0; k < ns; k++)
                for (int a = mesh->eptr[shell[k]]; a < mesh->eptr[shell[k] + 1]; a++)
                    nel[fill[mesh->enode[a]]++] = shell[k];
            for (k = 0; k < mesh->nnode; k++) mark[k] = -1;
            for (int b = 0; b < mesh->nnode; b++) {
                int d0 = -1, nd = 0, on = 0;
                for (int a = 0; a < 6; a++) {
                    int d = L->node_dof[6 * b + a];
                    if (d < 0) continue;
                    if (m->perm[d] < m->rstart || m->perm[d] >= m->rend) break;
                    on = 1;
                    if (d0 < 0) d0 = d;
                }
                if (!on) continue;
                for (int q = nptr[b]; q < nptr[b + 1]; q++) {
                    int e = nel[q];
                    for (int a = mesh->eptr[e]; a < mesh->eptr[e + 1]; a++) {
                        int v = mesh->enode[a];
                        if (mark[v] == b) continue;
                        mark[v] = b;
                        for (int cc = 0; cc < 6; cc++) {
                            int d = L->node_dof[6 * v + cc];
                            if (d < 0) continue;
                            if (m->perm[d] >= m->rstart && m->perm[d] < m->rend) nd++;
                            else onz[m->perm[d0] - m->rstart]++;
                        }
                    }
                }
                for (int a = 0; a < 6; a++) {
                    int d = L->node_dof[6 * b + a];
                    if (d < 0) continue;
                    dnz[m->perm[d] - m->rstart] = nd;
                    if (d != d0) onz[m->perm[d] - m->rstart] = onz[m->perm[d0] - m->rstart];
                }
            }
            /* finish's K (springs, stiffening cliques): both triangles */
            for (int j = 0; j < m->fin->K->n; j++)
                for (int64_t q = m->fin->K->p[j]; q < m->fin->K->p[j + 1]; q++) {
                    PetscInt gi = m->perm[m->fin->K->i[q]], gj = m->perm[j];
                    for (int t = 0; t < (m->fin->K->i[q] != j ? 2 : 1); t++) {
                        PetscInt r = t ? gj : gi, col = t ? gi : gj;
                        if (r < m->rstart || r >= m->rend) continue;
                        if (col >= m->rstart && col < m->rend) dnz[r - m->rstart]++;
                        else onz[r - m->rstart]++;
                    }
                }
            for (k = 0; k < nloc; k++) {
                if (dnz[k] > nloc) dnz[k] = nloc;
                if (onz[k] > m->n - nloc) onz[k] = m->n - nloc;
            }
        }
        pz_free(c, nptr);
        pz_free(c, nel);
        pz_free(c, mark);
        st = pzm_agree(c, st);
        if (st < 0) goto done;
    }
    PZM_CALL(c, st, MatCreateAIJ(PETSC_COMM_WORLD, nloc, nloc, m->n, m->n, 0,
                                 dnz, 0, onz, &m->K));
    PZM_CALL(c, st, MatCreateAIJ(PETSC_COMM_WORLD, nloc, nloc, m->n, m->n, 0,
                                 dnz, 0, onz, &m->M));
    PZM_CALL(c, st, MatSetOption(m->K, MAT_NEW_NONZERO_ALLOCATION_ERR,
                                 PETSC_FALSE));
    PZM_CALL(c, st, MatSetOption(m->M, MAT_NEW_NONZERO_ALLOCATION_ERR,
                                 PETSC_FALSE));
    if (P->sys != NULL) {
        st = add_sym(c, m, m->K, P->sys->K, P->gdof, 0);
        if (st == PZ_OK) st = add_sym(c, m, m->M, P->sys->M, P->gdof, 0);
    }
    if (st == PZ_OK) st = add_sym(c, m, m->K, m->fin->K, NULL, 1);
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    fe_part_free(c, &P);            /* before the matrices grow */
    PZM_CALL(c, st, MatAssemblyBegin(m->K, MAT_FINAL_ASSEMBLY));
    PZM_CALL(c, st, MatAssemblyEnd(m->K, MAT_FINAL_ASSEMBLY));
    PZM_CALL(c, st, MatAssemblyBegin(m->M, MAT_FINAL_ASSEMBLY));
    PZM_CALL(c, st, MatAssemblyEnd(m->M, MAT_FINAL_ASSEMBLY));
    PZM_CALL(c, st, MatSetOption(m->K, MAT_SYMMETRIC, PETSC_TRUE));
    PZM_CALL(c, st, MatSetOption(m->M, MAT_SYMMETRIC, PETSC_TRUE));
    PZM_CALL(c, st, MatSetOption(m->K, MAT_SYMMETRY_ETERNAL, PETSC_TRUE));
    PZM_CALL(c, st, MatSetOption(m->M, MAT_SYMMETRY_ETERNAL, PETSC_TRUE));
    {
        MatInfo info;
        double a = 0, b = 0;
        PZM_CALL(c, st, MatGetInfo(m->K, MAT_GLOBAL_SUM, &info));
        a = info.mallocs;
        PZM_CALL(c, st, MatGetInfo(m->M, MAT_GLOBAL_SUM, &info));
        b = info.mallocs;
        m->mallocs = (long)(a + b);
    }
    /* inputs and outputs */
    m->nu = m->fin->nact;
    m->nw = m->fin->nshaker;
    m->ny = m->fin->nsens;
    m->nm = m->fin->nmeas;
    m->np = m->fin->npatch;
    st = make_vecs(c, m, m->fin->Bu, 1, m->nu, &m->Bu);
    if (st == PZ_OK) st = make_vecs(c, m, m->fin->Ew, 1, m->nw, &m->Ew);
    if (st == PZ_OK) st = make_vecs(c, m, m->fin->Bu_patch, 1, m->np, &m->Bp);
    if (st == PZ_OK) st = make_vecs(c, m, m->fin->Cy, 0, m->ny, &m->Cy);
    if (st == PZ_OK) st = make_vecs(c, m, m->fin->Cm, 0, m->nm, &m->Cm);
    if (st == PZ_OK) st = make_vecs(c, m, m->fin->Cy_patch, 0, m->np, &m->Cp);
    m->t_assemble = now() - t0;
    m->mine = mine;                 /* kept: the energy and shape output */
    mine = NULL;
done:
    st = pzm_agree(c, st);
    fe_part_free(c, &P);
    pz_free(c, shell);
    pz_free(c, owner);
    pz_free(c, nown);
    pz_free(c, mine);
    pz_free(c, cntr);
    pz_free(c, dnz);
    pz_free(c, onz);
    return st;
}
