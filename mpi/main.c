/* main.c: piezoshell-mpi, the distributed fe + reduce path (docs/mpi.md).
 *
 *   mpirun -np N piezoshell-mpi reduce CASE.yaml [-o OUTDIR] [--set k=v]...
 *          [--shapes] [-q|-v] [-- PETSc/SLEPc options]
 *
 * Every rank reads the case; rank 0 runs the stage driver (core/pipeline.h:
 * input record, OUTDIR/reduce.tmp/, atomic commit) and tells the others
 * when its run() starts; all ranks then assemble and solve together
 * (assemble.c, solve.c) and rank 0 writes the reduce/ artifacts of
 * docs/reduce.md with reduce's own state-space builder (reduce/ss.h) and
 * participation table, in the modal coordinates of the solved set.
 * Exit codes: 0, 2 (an input at fault, named), 1 (anything else); every
 * rank exits with rank 0's code.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "core/case.h"
#include "core/hash.h"
#include "core/mem.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "reduce/participation.h"
#include "reduce/ss.h"
#include "reduce/stage.h"
#include "pzm.h"
#include "rd_internal.h"


static int opt_shapes = 0;
static int run_started = 0;

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- the case's reduce section (the keys of reduce's stage) ------------ */

typedef struct ropts {
    rd_modes_opts mo;
    int sc, npm, nlist;
    double fmax, truth_fmax, sigma, tol;
    double *listd;
    int *list;
    const char *sel_key;
} ropts;

static int read_ropts(pz_ctx *c, const pz_case *cs, ropts *r)
{
    int st = PZ_OK;
    long lv = 3, pm = 5;
    memset(r, 0, sizeof *r);
    r->truth_fmax = 200.0;
    r->tol = 1e-6;
    r->sel_key = "reduce.modes";
    if (pz_case_node(cs, "reduce.fmax") != NULL) {
        r->sel_key = "reduce.fmax";
        st = pz_case_real(c, cs, "reduce.fmax", &r->fmax);
    } else if (pz_case_node(cs, "reduce.mode_list") != NULL) {
        r->sel_key = "reduce.mode_list";
        st = pz_case_reals(c, cs, "reduce.mode_list", &r->listd, &r->nlist);
    } else if (pz_case_node(cs, "reduce.modes") != NULL) {
        st = pz_case_int(c, cs, "reduce.modes", &lv);
    }
    if (st == PZ_OK && ((pz_case_node(cs, "reduce.fmax") != NULL) +
                        (pz_case_node(cs, "reduce.mode_list") != NULL) +
                        (pz_case_node(cs, "reduce.modes") != NULL)) > 1) {
        char where[512];
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: give one of reduce.modes,"
                      " reduce.fmax, reduce.mode_list",
                      pz_case_where(cs, "reduce", where, sizeof where));
    }
    if (st == PZ_OK) st = pz_case_bool(c, cs, "reduce.static_correction", &r->sc);
    if (st == PZ_OK) st = pz_case_real(c, cs, "reduce.truth_fmax", &r->truth_fmax);
    if (st == PZ_OK) st = pz_case_int(c, cs, "reduce.participation_modes", &pm);
    if (st == PZ_OK) st = pz_case_real(c, cs, "reduce.sigma", &r->sigma);
    if (st == PZ_OK) st = pz_case_real(c, cs, "reduce.tol", &r->tol);
    if (st != PZ_OK) return st;
    r->npm = (int)pm;
    if (r->listd != NULL) {
        r->list = (int *)pz_malloc(c, (size_t)r->nlist + 1, sizeof(int));
        if (r->list == NULL) return PZ_ERR_NOMEM;
        for (int k = 0; k < r->nlist; k++) {
            r->list[k] = (int)r->listd[k];
            if ((double)r->list[k] != r->listd[k]) {
                char where[512];
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s: reduce.mode_list[%d] = "
                                "%g is not a mode number", pz_case_where(cs,
                                "reduce.mode_list", where, sizeof where), k,
                                r->listd[k]);
            }
        }
    }
    rd_modes_opts_init(&r->mo);
    r->mo.sigma = r->sigma;
    r->mo.tol = r->tol;
    if (r->fmax > 0.0) {
        r->mo.select = RD_SELECT_BAND;
        r->mo.fmax_hz = r->fmax;
    } else if (r->list != NULL) {
        r->mo.select = RD_SELECT_LIST;
        r->mo.list = r->list;
        r->mo.nlist = r->nlist;
    } else {
        r->mo.count = (int)lv;
    }
    return PZ_OK;
}

/* ---- state space in the modal coordinates of a solved set --------------- */

/* sub: a selection (rd_modes_subset) of set->md; D0, F0: Cy A^{-1} Bu, Ew
 * with A = K - s M (or NULL: no static correction) */
static int build_ss(pz_ctx *c, const pz_case *cs, const pzm_model *m,
                    const pzm_modes *set, const rd_modes *sub, int sc,
                    double s, const pz_mat *D0, const pz_mat *F0, rd_ss **ss)
{
    rd_ss_opts so;
    double *z = NULL;
    pz_sparse *Dd = NULL;
    int st, R = set->r, r = sub->r;
    rd_ss_opts_init(&so);
    /* reduce.damping as reduce's stage reads it; rayleigh: fe's alpha M +
     * beta K projected here */
    st = rd_damping_opts(c, cs, r, m->cm->model.rayleigh,
                         "the case has no damping.alpha or damping.beta",
                         &so, &z);
    if (st != PZ_OK) goto done;
    if (so.damping == RD_DAMP_MATRIX) {  /* Phi' (alpha M + beta K) Phi */
        int64_t q = 0;
        st = pz_sparse_new(c, R, R, (int64_t)R * (R + 1) / 2, 1, &Dd);
        if (st != PZ_OK) goto done;
        for (int j = 0; j < R; j++) {
            Dd->p[j] = q;
            for (int i = j; i < R; i++) {
                Dd->i[q] = i;
                Dd->x[q++] = m->cm->model.alpha * PZ_AT(set->PMP, i, j) +
                             m->cm->model.beta * PZ_AT(set->PKP, i, j);
            }
        }
        Dd->p[R] = q;
        so.Dd = Dd;
    }
    so.static_correction = 0;
    st = rd_ss_build(c, NULL, NULL, sub, set->Bu, m->nw ? set->Ew : NULL,
                     set->Cy, m->nm ? set->Cm : NULL, &so, ss);
    if (st != PZ_OK || !sc) goto done;
    /* residual flexibility: D = Cy A^{-1} Bu - (Cy Phi) (Omega - s)^{-1}
     * (Phi' Bu), F alike (reduce/ss.h) */
    for (int t = 0; t < 2; t++) {
        const pz_mat *O = t ? F0 : D0, *Bm = t ? set->Ew : set->Bu;
        pz_mat *X = t ? (*ss)->F : (*ss)->D;
        int nc = t ? m->nw : m->nu;
        for (int j = 0; j < nc; j++)
            for (int i = 0; i < m->ny; i++) {
                double v = PZ_AT(O, i, j);
                for (int k = 0; k < r; k++) {
                    double cphi = 0, phib = 0;
                    for (int a = 0; a < R; a++) {
                        cphi += PZ_AT(set->Cy, i, a) * PZ_AT(sub->Phi, a, k);
                        phib += PZ_AT(sub->Phi, a, k) * PZ_AT(Bm, a, j);
                    }
                    v -= cphi * phib / (sub->lambda[k] - s);
                }
                PZ_AT(X, i, j) = v;
            }
    }
    (*ss)->static_correction = 1;
    (*ss)->sc_shift = s;
done:
    pz_free(c, z);
    pz_sparse_free(c, &Dd);
    return st;
}

/* {u1: "A1L [V]", ...} at data.<what> */
static int names_map(pz_ctx *c, pz_ynode *man, const char *what,
                     const char *pfx, int n, const char *const *names,
                     const char *const *units)
{
    pz_ynode *mp = pz_ynode_new_map(c);
    int st = mp ? PZ_OK : PZ_ERR_NOMEM;
    char key[64], path[128];
    for (int k = 0; k < n && st == PZ_OK; k++) {
        char *v = pz_asprintf(c, "%s [%s]", names[k], units[k]);
        pz_ynode *s = v ? pz_ynode_new_str(c, v) : NULL;
        pz_free(c, v);
        if (s == NULL) { st = PZ_ERR_NOMEM; break; }
        snprintf(key, sizeof key, "%s%d", pfx, k + 1);
        st = pz_ymap_set(c, mp, key, s);
    }
    if (st != PZ_OK) { pz_ynode_free(c, mp); return st; }
    snprintf(path, sizeof path, "data.%s", what);
    return pz_ymap_set_at(c, man, path, mp);
}

/* names (without units) of actuators, shakers, sensors, meas, patches */
typedef struct signames {
    const char **v[5];
    const char **u[5];
    int k[5];
} signames;

static int make_names(pz_ctx *c, const fe_case_model *cm, signames *s)
{
    int nmax = cm->model.nchannel + cm->model.npatch + cm->model.nmeas +
               cm->model.nshaker + 1;
    memset(s, 0, sizeof *s);
    for (int t = 0; t < 5; t++) {
        s->v[t] = (const char **)pz_calloc(c, (size_t)nmax, sizeof(char *));
        s->u[t] = (const char **)pz_calloc(c, (size_t)nmax, sizeof(char *));
        if (s->v[t] == NULL || s->u[t] == NULL) return PZ_ERR_NOMEM;
    }
    for (int k = 0; k < cm->model.nchannel; k++) {
        int t = cm->chan[k].role == FE_ACTUATOR ? 0 : 2;
        s->v[t][s->k[t]] = cm->chan[k].name;
        s->u[t][s->k[t]++] = t == 0 ? "V" : cm->chan[k].output == FE_OUT_CHARGE
                                                ? "C" : "V";
    }
    for (int k = 0; k < cm->model.nshaker; k++) {
        s->v[1][s->k[1]] = cm->shaker[k].name;
        s->u[1][s->k[1]++] = "N";
    }
    for (int k = 0; k < cm->model.nmeas; k++) {
        s->v[3][s->k[3]] = cm->meas[k].name;
        s->u[3][s->k[3]++] = "m";
    }
    for (int k = 0; k < cm->model.npatch; k++) {
        s->v[4][s->k[4]] = cm->patch[k].name;
        s->u[4][s->k[4]++] = "V";
    }
    return PZ_OK;
}

static void free_names(pz_ctx *c, signames *s)
{
    for (int t = 0; t < 5; t++) {
        pz_free(c, s->v[t]);
        pz_free(c, s->u[t]);
    }
}

/* indices into set of the pairs of sub */
static int sub_cols(pz_ctx *c, const pzm_modes *set, const rd_modes *sub,
                    int **cols)
{
    *cols = (int *)pz_malloc(c, (size_t)sub->r + 1, sizeof(int));
    if (*cols == NULL) return PZ_ERR_NOMEM;
    for (int k = 0; k < sub->r; k++) {
        (*cols)[k] = 0;
        for (int j = 0; j < set->r; j++)
            if (PZ_AT(sub->Phi, j, k) == 1.0) (*cols)[k] = j;
    }
    return PZ_OK;
}

/* Prefix a mode-selection fault with the case key's location, as reduce's
 * stage does ("case.yaml:L:C: reduce.fmax: ..."). */
static int blame(pz_ctx *c, const pz_case *cs, const char *key, int st)
{
    char where[512], tmp[PZ_MSG_LEN + 600];
    const char *msg = c->msg, *colon = strstr(c->msg, ": ");
    if (st != PZ_ERR_INPUT || strstr(c->msg, "rigid") ||
        strstr(c->msg, "positive") ||
        !(strstr(c->msg, "band") || strstr(c->msg, "modes") ||
          strstr(c->msg, "mode_list")))
        return st;
    if (colon != NULL && colon - msg < 64) msg = colon + 2;
    pz_case_where(cs, key, where, sizeof where);
    snprintf(tmp, sizeof tmp, "%s: %s: %s", where, key, msg);
    memcpy(c->msg, tmp, PZ_MSG_LEN - 1);
    c->msg[PZ_MSG_LEN - 1] = '\0';
    return st;
}

/* every pair of a solved set, as an rd_modes selection of it */
static int all_of(pz_ctx *c, const pzm_modes *set, rd_modes **out)
{
    rd_modes_opts all;
    int st, *pos = (int *)pz_malloc(c, (size_t)set->r + 1, sizeof *pos);
    if (pos == NULL) return PZ_ERR_NOMEM;
    for (int k = 0; k < set->r; k++) pos[k] = k + 1;
    rd_modes_opts_init(&all);
    all.select = RD_SELECT_LIST;
    all.list = pos;
    all.nlist = set->r;
    st = rd_modes_subset(c, set->md, &all, out);
    pz_free(c, pos);
    return st == PZ_WARNING ? PZ_ERR_INTERNAL : st;
}

/* ---- the run ---------------------------------------------------------- */

static int mpi_run(pz_ctx *c, const pz_case *cs, const char *outdir,
                   pz_stage_writer *w)
{
    int st = PZ_OK, go = 1, is_free, *cols = NULL;
    ropts ro;
    rd_modes_opts to;
    pzm_model m;
    pzm_modes *tset = NULL, *dset = NULL;
    rd_modes *md = NULL, *tm = NULL;
    const pzm_modes *dsrc, *tsrc;
    rd_ss *ss = NULL, *ts = NULL;
    pz_mat *D0 = NULL, *F0 = NULL, *D1 = NULL, *F1 = NULL, *dm = NULL;
    pz_mat *Ep = NULL;
    double *Earea = NULL;
    int npe, npng = 0;
    pz_ynode *part = NULL, *man;
    char *text = NULL, *path = NULL;
    char dir[4096] = "";
    size_t len = 0;
    double t_all = now(), t_modes = 0, s_design = 0, s_truth = 0;
    signames sn;
    long below = 0;

    (void)outdir;
    memset(&m, 0, sizeof m);
    memset(&sn, 0, sizeof sn);
    if (pzm_rank == 0) {
        run_started = 1;
        MPI_Bcast(&go, 1, MPI_INT, 0, PETSC_COMM_WORLD);
        snprintf(dir, sizeof dir, "%s", pz_stage_dir(w));
    }
    MPI_Bcast(dir, (int)sizeof dir, MPI_CHAR, 0, PETSC_COMM_WORLD);
    snprintf(pzm_tmpdir, sizeof pzm_tmpdir, "%s", dir);
    st = pzm_agree(c, read_ropts(c, cs, &ro));
    if (st < 0) goto done;
    st = pzm_model_build(c, cs, dir, &m);
    if (st < 0) goto done;
    is_free = m.cm->free;
    ro.mo.free = is_free;
    pz_log(c, 2, "piezoshell-mpi: %d DOFs, %d shell elements on %d rank(s) "
           "(%s), %d here; mesh %.2f s, partition %.2f s, assembly %.2f s",
           m.n, m.nelem, pzm_size, m.partitioner, m.nelem_local, m.t_mesh,
           m.t_partition, m.t_assemble);

    /* the truth set first (every mode below truth_fmax), then the design
     * modes from it, as reduce's stage does */
    t_modes = now();
    rd_modes_opts_init(&to);
    to.sigma = ro.sigma;
    to.tol = ro.tol;
    to.free = is_free;
    to.select = RD_SELECT_BAND;
    to.fmax_hz = ro.truth_fmax;
    st = pzm_count_below(c, &m, pow(2 * M_PI * ro.truth_fmax, 2), &below);
    st = pzm_agree(c, st);
    if (st < 0) goto done;
    if (below < 1 || below > m.n - 1) to = ro.mo;
    st = pzm_modes_compute(c, &m, &to, &tset);
    if (st < 0) {
        if (to.select == ro.mo.select && to.fmax_hz == ro.mo.fmax_hz)
            st = blame(c, cs, ro.sel_key, st);
        goto done;
    }
    st = rd_modes_subset(c, tset->md, &ro.mo, &md);
    dsrc = tset;
    tsrc = tset;
    tm = NULL;
    if (st == PZ_WARNING) {                     /* beyond the truth band */
        c->status = PZ_OK;
        st = pzm_modes_compute(c, &m, &ro.mo, &dset);
        if (st < 0) {
            st = blame(c, cs, ro.sel_key, st);
            goto done;
        }
        dsrc = dset;
        st = all_of(c, dset, &md);
        if (st == PZ_OK && dset->r > tset->r)
            tsrc = dset;                        /* truth at least the design */
    }
    if (st == PZ_OK) st = all_of(c, tsrc, &tm);
    if (st == PZ_ERR_INPUT) st = blame(c, cs, ro.sel_key, st);
    st = pzm_agree(c, st < 0 ? st : PZ_OK);
    if (st < 0) goto done;
    t_modes = now() - t_modes;

    /* static responses for the residual flexibility */
    s_truth = is_free ? tsrc->md->sigma : 0.0;
    s_design = is_free ? dsrc->md->sigma : 0.0;
    st = pzm_static(c, &m, s_truth, &D0, &F0);
    if (st < 0) goto done;
    if (ro.sc && s_design != s_truth) {
        st = pzm_static(c, &m, s_design, &D1, &F1);
        if (st < 0) goto done;
    }
    st = build_ss(c, cs, &m, dsrc, md, ro.sc, s_design, D1 ? D1 : D0,
                  F1 ? F1 : F0, &ss);
    if (st == PZ_OK)
        st = build_ss(c, cs, &m, tsrc, tm, 1, s_truth, D0, F0, &ts);
    st = pzm_agree(c, st);
    if (st < 0) goto done;

    /* the kept pairs of the design set */
    st = pzm_agree(c, sub_cols(c, dsrc, md, &cols));
    if (st < 0) goto done;
    /* strain-energy overlap of the first P modes (collective) */
    npe = ro.npm < md->r ? ro.npm : md->r;
    if (npe > 64) npe = 64;
    if (m.np > 0 && npe >= 1) {
        st = pzm_patch_energy(c, &m, dsrc, cols, md->lambda, npe, &Ep, &Earea);
        if (st < 0) goto done;
    }
    /* shapes on request (collective), in fe's DOF order, and as VTK
     * pieces */
    if (opt_shapes) {
        char *sp = pz_asprintf(c, "%s/Phi_m.petsc", dir);
        st = pzm_agree(c, sp ? PZ_OK : PZ_ERR_NOMEM);
        if (st == PZ_OK) st = pzm_write_shapes(c, &m, dsrc, cols, md->r, sp);
        pz_free(c, sp);
        if (st < 0) goto done;
        {
            double t_vtk = now();
            st = pzm_write_modes_vtk(c, &m, dsrc, cols, md->r, md->freq_hz,
                                     md->number, dir);
            pz_log(c, 2, "piezoshell-mpi: VTK pieces of %d modes written in "
                   "%.3f s (rank 0)", md->r, now() - t_vtk);
        }
        if (st < 0) goto done;
    }

    /* the pictures of the first RD_PICTURES modes, as serial reduce draws
     * them (the shapes gathered to rank 0) */
    st = pzm_write_pictures(c, &m, dsrc, cols, md->r, md->freq_hz, md->number,
                            RD_PICTURES, dir, &npng);
    if (st < 0) goto done;

    /* ---- rank 0 writes ---- */
    if (pzm_rank != 0) goto done;
    st = rd_write_ss(c, w, "", md, ss);
    path = pz_stage_path(c, w, "truth");
    if (st == PZ_OK) st = path ? pz_mkdirs(c, path) : PZ_ERR_NOMEM;
    PZ_FREE(c, &path);
    if (st == PZ_OK) st = rd_write_ss(c, w, "truth/", tm, ts);
    if (st == PZ_OK) st = make_names(c, m.cm, &sn);
    if (st == PZ_OK)
        st = rd_participation_yaml(c, md, ro.npm, m.np ? dsrc->Bp : NULL,
                                   m.np ? dsrc->Cp : NULL, sn.v[4], dsrc->Bu,
                                   sn.v[0], dsrc->Cy, sn.v[2], &part);
    if (st == PZ_OK && Ep != NULL)
        st = rd_participation_add_energy(c, part, sn.v[4], Ep, Earea);
    if (st == PZ_OK) st = pz_yaml_emit(c, part, &text, &len);
    if (st == PZ_OK) {
        path = pz_stage_path(c, w, "participation.yaml");
        st = path ? pz_write_file(c, path, text, len) : PZ_ERR_NOMEM;
        PZ_FREE(c, &path);
    }
    if (st == PZ_OK && opt_shapes) {
        st = pz_mat_new(c, m.n, 2, &dm);
        for (int k = 0; st == PZ_OK && k < m.n; k++) {
            PZ_AT(dm, k, 0) = (double)m.fin->dof_tag[k];
            PZ_AT(dm, k, 1) = (double)m.fin->dof_comp[k];
        }
        if (st == PZ_OK)
            st = pz_stage_write_dense(c, w, "dofmap.mtx", dm, "piezoshell-mpi:"
                                      " rows of Phi_m.petsc -> (node tag, "
                                      "component 1-6: ux uy uz rx ry rz)");
    }
    if (st != PZ_OK) goto done;
    man = pz_stage_manifest(w);
    st = pz_ymap_set_int(c, man, "data.nx", ss->nx);
    if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.modes", md->r);
    if (st == PZ_OK) st = pz_ymap_set_reals(c, man, "data.freq_hz", md->freq_hz, md->r);
    if (st == PZ_OK) st = pz_ymap_set_reals(c, man, "data.zeta", ss->zeta, md->r);
    if (st == PZ_OK) st = names_map(c, man, "inputs", "u", sn.k[0], sn.v[0], sn.u[0]);
    if (st == PZ_OK) st = names_map(c, man, "disturbances", "w", sn.k[1], sn.v[1], sn.u[1]);
    if (st == PZ_OK) st = names_map(c, man, "outputs", "y", sn.k[2], sn.v[2], sn.u[2]);
    if (st == PZ_OK) st = names_map(c, man, "measurements", "m", sn.k[3], sn.v[3], sn.u[3]);
    {
        double *nums = (double *)pz_malloc(c, (size_t)md->r + 1, sizeof *nums);
        if (nums == NULL && st == PZ_OK) st = PZ_ERR_NOMEM;
        for (int i = 0; st == PZ_OK && i < md->r; i++) nums[i] = md->number[i];
        if (st == PZ_OK) st = pz_ymap_set_reals(c, man, "data.mode_numbers", nums, md->r);
        pz_free(c, nums);
    }
    if (st == PZ_OK) st = pz_ymap_set_at(c, man, "data.static_correction.on",
                                         pz_ynode_new_plain(c, ro.sc ? "true" : "false"));
    if (st == PZ_OK) st = pz_ymap_set_str(c, man, "data.static_correction.from",
                                          is_free ? "K - sigma M" : "K");
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.checks.max_residual", md->max_resid);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.checks.residual_floor", md->max_floor);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.checks.orthonormality", dsrc->md->orth);
    if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.checks.inertia_count", md->count_below);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.checks.count_shift", md->count_shift);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.checks.sigma", md->sigma);
    if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.checks.lanczos_runs", md->nruns);
    if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.checks.rigid_body_modes", md->nrigid);
    if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.truth.nx", ts->nx);
    if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.truth.modes", tm->r);
    if (st == PZ_OK) st = pz_ymap_set_reals(c, man, "data.truth.freq_hz", tm->freq_hz, tm->r);
    if (st == PZ_OK) st = pz_ymap_set_at(c, man, "data.truth.static_correction",
                                         pz_ynode_new_plain(c, "true"));
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.truth.fmax_hz", ro.truth_fmax);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.truth.max_residual", tm->max_resid);
    if (st == PZ_OK)
        st = Ep ? pz_ymap_set_at(c, man, "data.participation.energy",
                                 pz_ynode_new_plain(c, "true"))
                : pz_ymap_set_str(c, man, "data.participation.energy_skipped",
                                  "no patches");
    if (st == PZ_OK && opt_shapes) {
        st = pz_ymap_set_str(c, man, "data.mode_view.pvtu", "modes.pvtu");
        if (st == PZ_OK) st = pz_ymap_set_str(c, man, "data.mode_view.pvd", "modes.pvd");
        if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.mode_view.pieces", pzm_size);
    } else if (st == PZ_OK) {
        st = pz_ymap_set_str(c, man, "data.mode_view.pvtu_skipped",
                             "not asked for (--shapes writes modes.pvtu,"
                             " modes.pvd and Phi_m.petsc)");
    }
    /* the pictures as reduce lists them */
    if (st == PZ_OK) st = rd_pictures_manifest(c, man, md->number, npng);
    if (st == PZ_OK) st = pz_ymap_set_str(c, man, "data.shapes", opt_shapes
                                          ? "Phi_m.petsc (PETSc binary vectors, rows: dofmap.mtx)"
                                          : "not written (--shapes)");
    if (st == PZ_OK) st = pz_ymap_set_str(c, man, "data.backend.program", "piezoshell-mpi");
    if (st == PZ_OK) st = pz_ymap_set_str(c, man, "data.backend.solver",
                                          "SLEPc Krylov-Schur, shift-and-invert, MUMPS Cholesky");
    if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.backend.ranks", pzm_size);
    if (st == PZ_OK) st = pz_ymap_set_str(c, man, "data.backend.partitioner", m.partitioner);
    if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.backend.ndof", m.n);
    if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.backend.nelem", m.nelem);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.backend.mass_kg", m.mass);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.backend.area_m2", m.area);
    if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.backend.assembly_mallocs", m.mallocs);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.backend.time_s.assemble",
                                           m.t_mesh + m.t_partition + m.t_assemble);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.backend.time_s.modes", t_modes);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.backend.time_s.total", now() - t_all);
done:
    st = pzm_agree(c, st);
    pzm_tmpdir[0] = '\0';
    pz_free(c, text);
    pz_free(c, path);
    pz_free(c, cols);
    pz_mat_free(c, &Ep);
    pz_free(c, Earea);
    pz_ynode_free(c, part);
    free_names(c, &sn);
    pz_mat_free(c, &dm);
    pz_mat_free(c, &D0);
    pz_mat_free(c, &F0);
    pz_mat_free(c, &D1);
    pz_mat_free(c, &F1);
    rd_ss_free(c, &ss);
    rd_ss_free(c, &ts);
    rd_modes_free(c, &md);
    rd_modes_free(c, &tm);
    pzm_modes_free(c, &tset);
    pzm_modes_free(c, &dset);
    pzm_model_free(c, &m);
    pz_free(c, ro.listd);
    pz_free(c, ro.list);
    return st;
}

static const char *const mpi_sections[] = {
    "mesh", "geometry", "materials", "sections", "patches", "channels",
    "supports", "shaker", "measurements", "damping", "reduce", NULL};
static const char *const mpi_upstream[] = {NULL};

static const pz_stage_def mpi_stage = {
    "reduce",
    "fe and reduce on PETSc/SLEPc under MPI",
    "Reads the case and its mesh, writes OUTDIR/reduce/ (docs/mpi.md).",
    1,
    mpi_sections,
    mpi_upstream,
    NULL,
    0,
    fe_record_mesh,
    mpi_run,
};

static void usage(FILE *f)
{
    fprintf(f, "usage: mpirun -np N piezoshell-mpi reduce CASE.yaml [-o OUTDIR]"
            " [--set key=value]... [--shapes] [-q|-v] [-- PETSc options]\n\n"
            "The fe and reduce stages together on PETSc/SLEPc: each rank "
            "assembles its share of\nthe elements, SLEPc finds the modes "
            "(Krylov-Schur, shift-and-invert, MUMPS), rank 0\nwrites "
            "OUTDIR/reduce/ (docs/mpi.md, docs/reduce.md); --shapes also "
            "writes Phi_m.petsc,\ndofmap.mtx and the shapes for ParaView "
            "(modes.pvtu, modes.pvd, one piece per rank\nin modes/, "
            "binary VTK XML); rank 0 draws mode_<k>.png of the first 6 "
            "modes (gnuplot).\nOUTDIR defaults to out/<case name>.\n");
}

static void print_warnings(pz_ctx *c)
{
    char *p = c->warnings, *nl;
    if (c->verbosity < 1 || pzm_rank != 0) return;
    while (*p != '\0') {
        nl = strchr(p, '\n');
        if (nl == NULL) nl = p + strlen(p);
        fprintf(stderr, "piezoshell-mpi: warning: %.*s\n", (int)(nl - p), p);
        p = *nl ? nl + 1 : nl;
    }
    c->warnings[0] = '\0';
}

static void log_sink(int level, const char *line, void *data)
{
    (void)level;
    (void)data;
    if (pzm_rank == 0) fprintf(stderr, "%s\n", line);
}

enum { MAX_SET = 64 };

int main(int argc, char **argv)
{
    pz_ctx ctx;
    pz_case *cs = NULL;
    pz_registry *reg = NULL;
    const char *casepath = NULL, *outopt = NULL, *sets[MAX_SET];
    char *outdir = NULL;
    int nsets = 0, verbosity = 1, st = PZ_OK, rc = 0, i, help = 0;
    int usage_err = 0;
    char uerr[512] = "";

    if (SlepcInitialize(&argc, &argv, NULL, NULL) != 0) return 1;
    PetscPushErrorHandler(PetscReturnErrorHandler, NULL);
    MPI_Comm_rank(PETSC_COMM_WORLD, &pzm_rank);
    MPI_Comm_size(PETSC_COMM_WORLD, &pzm_size);
    pz_ctx_init(&ctx);
    pz_suitesparse_install(&ctx);

    /* arguments (everything after "--" is PETSc's) */
    for (i = 1; i < argc && !usage_err; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--") == 0) break;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) help = 1;
        else if (strcmp(a, "--version") == 0) {
            if (pzm_rank == 0)
                printf("piezoshell-mpi %s (build %s)\n", pz_version(),
                       pz_build_id());
            goto finish;
        } else if (i == 1) {
            if (strcmp(a, "reduce") != 0) {
                snprintf(uerr, sizeof uerr, "unknown command '%s' (only "
                         "'reduce'; see --help)", a);
                usage_err = 1;
            }
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--out") == 0) {
            if (i + 1 >= argc) {
                snprintf(uerr, sizeof uerr, "%s needs a folder", a);
                usage_err = 1;
            } else outopt = argv[++i];
        } else if (strcmp(a, "--set") == 0 || strncmp(a, "--set=", 6) == 0) {
            const char *v = a[5] == '=' ? a + 6 : (i + 1 < argc ? argv[++i] : NULL);
            if (v == NULL || nsets >= MAX_SET) {
                snprintf(uerr, sizeof uerr, "--set needs key=value (at most "
                         "%d)", MAX_SET);
                usage_err = 1;
            } else sets[nsets++] = v;
        } else if (strcmp(a, "--shapes") == 0) opt_shapes = 1;
        else if (strcmp(a, "-q") == 0) verbosity = 0;
        else if (strcmp(a, "-v") == 0) verbosity = 2;
        else if (strcmp(a, "--force") == 0) { /* always runs */ }
        else if (a[0] == '-') {
            snprintf(uerr, sizeof uerr, "unknown option '%s' (PETSc options "
                     "go after --; see --help)", a);
            usage_err = 1;
        } else if (casepath == NULL) casepath = a;
        else {
            snprintf(uerr, sizeof uerr, "unexpected argument '%s' (one case "
                     "file only)", a);
            usage_err = 1;
        }
    }
    if (help) {
        if (pzm_rank == 0) usage(stdout);
        goto finish;
    }
    if (!usage_err && (argc < 2 || casepath == NULL)) {
        snprintf(uerr, sizeof uerr, "no case file given (piezoshell-mpi "
                 "reduce CASE.yaml; see --help)");
        usage_err = 1;
    }
    if (usage_err) {
        if (pzm_rank == 0) fprintf(stderr, "piezoshell-mpi: %s\n", uerr);
        rc = 2;
        goto finish;
    }
    ctx.verbosity = verbosity;
    if (verbosity >= 2 || (verbosity >= 1 && isatty(2))) ctx.log = log_sink;

    st = pz_registry_new(&ctx, &reg);
    if (st == PZ_OK)
        st = pz_registry_add(&ctx, reg, fe_stage.name, fe_stage.keys,
                             fe_stage.nkeys);
    if (st == PZ_OK)
        st = pz_registry_add(&ctx, reg, rd_stage.name, rd_stage.keys,
                             rd_stage.nkeys);
    if (st == PZ_OK) st = pz_case_load(&ctx, casepath, sets, nsets, &cs);
    if (st == PZ_OK) st = pz_case_check(&ctx, cs, reg);
    if (st >= 0) {
        outdir = outopt ? pz_strdup(&ctx, outopt)
                        : pz_asprintf(&ctx, "out/%s", cs->name);
        if (outdir == NULL) st = PZ_ERR_NOMEM;
    }
    st = pzm_agree(&ctx, st < 0 ? st : PZ_OK);
    print_warnings(&ctx);
    if (st >= 0) {
        if (pzm_rank == 0) {
            int ran = 0, go = 0;
            st = pz_stage_execute(&ctx, &mpi_stage, cs, outdir, 1, &ran);
            if (!run_started) {          /* failed before run(): tell them */
                MPI_Bcast(&go, 1, MPI_INT, 0, PETSC_COMM_WORLD);
            }
        } else {
            int go = 0;
            MPI_Bcast(&go, 1, MPI_INT, 0, PETSC_COMM_WORLD);
            if (go) st = mpi_run(&ctx, cs, outdir, NULL);
        }
        /* rank 0's outcome (the commit included) for everyone */
        {
            int s0 = st;
            char msg[PZ_MSG_LEN];
            memcpy(msg, ctx.msg, PZ_MSG_LEN);
            MPI_Bcast(&s0, 1, MPI_INT, 0, PETSC_COMM_WORLD);
            MPI_Bcast(msg, PZ_MSG_LEN, MPI_CHAR, 0, PETSC_COMM_WORLD);
            st = s0;
            memcpy(ctx.msg, msg, PZ_MSG_LEN);
        }
    }
    print_warnings(&ctx);
    if (st < 0) {
        if (pzm_rank == 0)
            fprintf(stderr, "piezoshell-mpi: error: %s\n",
                    ctx.msg[0] ? ctx.msg : "failed (no message)");
        rc = pz_exit_code(st);
    } else if (pzm_rank == 0 && verbosity >= 1) {
        printf("piezoshell-mpi: wrote %s/reduce/ (%d rank%s)\n", outdir,
               pzm_size, pzm_size == 1 ? "" : "s");
    }
finish:
    pz_free(&ctx, outdir);
    pz_case_free(&ctx, &cs);
    pz_registry_free(&ctx, &reg);
    if (ctx.live_blocks != 0 && verbosity >= 2)
        fprintf(stderr, "piezoshell-mpi: rank %d: %ld blocks not freed "
                "(internal)\n", pzm_rank, (long)ctx.live_blocks);
    pz_suitesparse_install(NULL);
    SlepcFinalize();
    return rc;
}
