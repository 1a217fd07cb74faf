/* stage.c: the reduce stage -- `piezoshell reduce CASE.yaml`.
 *
 * Reads fe/ (K M [Dd] Bu [Ew] Cy [Cm] [Bu_patch Cy_patch] .mtx and the
 * signal names of fe's manifest), computes the modes the case selects
 * (reduce.modes | reduce.fmax | reduce.mode_list), the state-space model
 * (1.6)-(1.8) with modal damping, the truth model (every mode below
 * reduce.truth_fmax, static correction on) and the participation table,
 * and writes reduce/ in the format of DESIGN.md "Artifacts":
 *   freq_hz.mtx A B E C D F Cm Phi_m .mtx, participation.yaml,
 *   truth/{freq_hz,A,B,E,C,D,F,Cm}.mtx, manifest data (nx, modes, freq_hz,
 *   zeta, inputs, disturbances, outputs, measurements, truth, checks).
 * fe's manifest may say data.free: true (rigid-body modes expected); the
 * static correction then uses K - sigma M (see reduce/ss.h).
 * Failure modes: PZ_ERR_INPUT for case values (with their file:line:col),
 * fe artifacts that are missing, tampered (pz_stage_open) or inconsistent
 * (sizes, signal-name counts), and the model faults of rd_modes_compute;
 * PZ_ERR_NUMERIC for missed modes and failed checks.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/case.h"
#include "core/mm.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "reduce/modes.h"
#include "reduce/modeview.h"
#include "reduce/participation.h"
#include "reduce/ss.h"
#include "reduce/stage.h"
#include "rd_internal.h"
#ifdef RD_HAVE_FE
#include "fe/mesh.h"
#include "fe/stage.h"
#include "reduce/energy.h"
/* fe's case reader lives in fe's stage object: referenced weakly, so that a
 * program with its own fe_stage (tests/reduce/test_stage.c) links without
 * it, and the energy overlap is then skipped with a note */
#pragma weak fe_case_model_read
#pragma weak fe_case_model_free
#pragma weak fe_case_mesh
#endif

static const pz_keydef rd_keys[] = {
    {"reduce.modes", PZ_KEY_INT, "", NULL, 1, 1e6, 0, 0,
     "number of lowest modes kept (one of modes, fmax, mode_list; default"
     " modes: 3)"},
    {"reduce.fmax", PZ_KEY_REAL, "Hz", NULL, 0, 1e9, 1, 0,
     "keep every mode below fmax (the inertia count proves none is missed)"},
    {"reduce.mode_list", PZ_KEY_REALS, "", NULL, 1, 1e6, 0, 0,
     "explicit mode numbers (1-based, ascending) to keep"},
    {"reduce.damping", PZ_KEY_ANY, "", "0.01", 0, 0, 0, 0,
     "modal damping: one ratio, a list (one per kept mode), or 'rayleigh'"
     " (project fe's Dd)"},
    {"reduce.static_correction", PZ_KEY_BOOL, "", "false", 0, 0, 0, 0,
     "residual flexibility of the truncated modes in D and F (the truth"
     " model always has it)"},
    {"reduce.truth_fmax", PZ_KEY_REAL, "Hz", "200", 0, 1e9, 1, 0,
     "the truth model keeps every mode below this frequency"},
    {"reduce.participation_modes", PZ_KEY_INT, "", "5", 1, 64, 0, 0,
     "modes in participation.yaml"},
    {"reduce.sigma", PZ_KEY_REAL, "rad^2/s^2", "0", -1e300, 0, 0, 0,
     "Lanczos shift (< 0); 0: automatic, -(2 pi 1 Hz)^2"},
    {"reduce.tol", PZ_KEY_REAL, "", "1e-6", 0, 0.1, 1, 0,
     "largest relative residual and M-orthonormality error accepted"},
};

static const char *const rd_sections[] = {"reduce", NULL};

/* fe's stage, when the program links it (the command does): used to refuse
 * a stale fe/ folder.  Weak, so that reduce builds and runs without fe. */
extern const pz_stage_def fe_stage __attribute__((weak));

/* PZ_ERR_INPUT when fe/ no longer matches what fe would read now (its case
 * sections, overrides, mesh, build): reduce would reduce an old model. */
static int rd_check_fe_fresh(pz_ctx *c, const pz_case *cs, const char *outdir)
{
    pz_record *rec = NULL;
    int st, state = PZ_STAGE_FRESH;
    char why[512] = "";

    if (&fe_stage == NULL) return PZ_OK;
    st = pz_stage_record(c, &fe_stage, cs, outdir, &rec);
    if (st == PZ_OK)
        st = pz_stage_freshness(c, outdir, "fe", rec, &state, why, sizeof why);
    pz_record_free(c, &rec);
    if (st == PZ_OK && state != PZ_STAGE_FRESH)
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s/fe/ is stale (%s): run 'piezoshell"
                      " fe' (or 'piezoshell run') first", outdir, why);
    return st;
}
static const char *const rd_upstream[] = {"fe", NULL};

/* Prefix the recorded message with a case location ("case.yaml:3:10:
 * reduce.fmax = 5: ..."), keeping the status. */
static int rd_blame(pz_ctx *c, const pz_case *cs, const char *path, int st)
{
    char where[512], tmp[PZ_MSG_LEN + 1024];
    const char *m = c->msg;
    const char *colon = strstr(m, ": ");
    pz_case_where(cs, path, where, sizeof where);
    /* drop the library function's "func: " prefix */
    if (colon != NULL && colon - m < 64) m = colon + 2;
    snprintf(tmp, sizeof tmp, "%s: %s: %s", where, path, m);
    memcpy(c->msg, tmp, PZ_MSG_LEN - 1);
    c->msg[PZ_MSG_LEN - 1] = '\0';
    return st;
}

/* The names of a signal map of fe's manifest ({u1: "A1L [V]", ...}, or a
 * list such as data.patches: [A1L_1, ...]): k channel names (before " [")
 * in out (rd_names_free); *node the map or list (may be NULL). */
typedef struct rd_names_t {
    char **v;              /* k channel names                              */
    int k;
} rd_names_t;

static int rd_names(pz_ctx *c, const pz_stage_in *in, const char *key,
                    int want, rd_names_t *out, const pz_ynode **node)
{
    const pz_ynode *m = pz_stage_in_data(in, key);
    int k = m ? m->n : 0;
    char **v;

    out->v = NULL;
    out->k = 0;
    *node = m;
    if (m != NULL && m->kind == PZ_Y_SCALAR)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s/manifest.yaml: data.%s is not a"
                        " mapping or list of signal names", in->dir, key);
    if (want >= 0 && k != want)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s/manifest.yaml: data.%s names %d"
                        " signals, the matrix has %d: fe artifacts are"
                        " inconsistent", in->dir, key, k, want);
    v = (char **)pz_calloc(c, (size_t)(k > 0 ? k : 1), sizeof *v);
    if (v == NULL) return PZ_ERR_NOMEM;
    for (int j = 0; j < k; j++) {
        /* a mapping {u1: "A1L [V]"} or a list [A1L_1, ...]: the value */
        const char *s = m->vals[j]->str ? m->vals[j]->str
                        : (m->kind == PZ_Y_MAP ? m->keys[j]->str : "?");
        const char *b = strstr(s, " [");
        size_t len = b ? (size_t)(b - s) : strlen(s);
        v[j] = (char *)pz_malloc(c, len + 1, 1);
        if (v[j] == NULL) {
            for (int q = 0; q < j; q++) pz_free(c, v[q]);
            pz_free(c, v);
            return PZ_ERR_NOMEM;
        }
        memcpy(v[j], s, len);
        v[j][len] = '\0';
    }
    out->v = v;
    out->k = k;
    return PZ_OK;
}

static void rd_names_free(pz_ctx *c, rd_names_t *n)
{
    if (n->v == NULL) return;
    for (int j = 0; j < n->k; j++) pz_free(c, n->v[j]);
    PZ_FREE(c, &n->v);
    n->k = 0;
}

/* 1 when fe's manifest lists the file */
static int rd_fe_has(const pz_stage_in *in, const char *name)
{
    const pz_ynode *f = pz_ynode_at(in->manifest->root, "files");
    return f != NULL && pz_ymap_get(f, name) != NULL;
}

static int rd_read_dense(pz_ctx *c, const pz_stage_in *in, const char *name,
                         int optional, pz_mat **A)
{
    char *p = NULL;
    int st;
    *A = NULL;
    if (optional && !rd_fe_has(in, name)) return PZ_OK;
    st = pz_stage_in_path(c, in, name, &p);
    if (st == PZ_OK) st = pz_mm_read_any_dense(c, p, A);
    pz_free(c, p);
    return st;
}

static int rd_read_sparse(pz_ctx *c, const pz_stage_in *in, const char *name,
                          int optional, pz_sparse **A)
{
    char *p = NULL;
    int st;
    *A = NULL;
    if (optional && !rd_fe_has(in, name)) return PZ_OK;
    st = pz_stage_in_path(c, in, name, &p);
    if (st == PZ_OK) st = pz_mm_read_sparse(c, p, A);
    pz_free(c, p);
    return st;
}

int rd_write_ss(pz_ctx *c, pz_stage_writer *w, const char *prefix,
                const rd_modes *md, const rd_ss *ss)
{
    const struct { const char *name; const pz_mat *A; } f[] = {
        {"A", ss->A}, {"B", ss->B}, {"E", ss->E}, {"C", ss->C},
        {"D", ss->D}, {"F", ss->F}, {"Cm", ss->Cm}};
    char name[64];
    int st = PZ_OK;
    pz_mat fq = {md->r, 1, md->freq_hz};

    snprintf(name, sizeof name, "%sfreq_hz.mtx", prefix);
    st = pz_stage_write_dense(c, w, name, &fq, "natural frequencies, Hz");
    for (size_t k = 0; k < sizeof f / sizeof f[0] && st == PZ_OK; k++) {
        snprintf(name, sizeof name, "%s%s.mtx", prefix, f[k].name);
        st = pz_stage_write_dense(c, w, name, f[k].A, "piezoshell reduce, x "
                                  "= [z; dz/dt] (1.5), modal, "
                                  "mass-normalized");
    }
    return st;
}

int rd_damping_opts(pz_ctx *c, const pz_case *cs, int r, int have_dd,
                    const char *no_dd, rd_ss_opts *o, double **zetas)
{
    const pz_ynode *n = pz_case_node(cs, "reduce.damping");
    char where[512];
    *zetas = NULL;
    o->damping = RD_DAMP_ZETA;
    o->zeta = 0.01;
    if (n == NULL) return PZ_OK;
    pz_case_where(cs, "reduce.damping", where, sizeof where);
    if (n->kind == PZ_Y_SCALAR && n->str != NULL &&
        strcmp(n->str, "rayleigh") == 0) {
        if (!have_dd)
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: reduce.damping = rayleigh,"
                            " but %s (give fe its Rayleigh coefficients)",
                            where, no_dd);
        o->damping = RD_DAMP_MATRIX;
        return PZ_OK;
    }
    if (n->kind == PZ_Y_SCALAR) {
        int st = pz_ynode_real(c, cs->doc, n, "reduce.damping", &o->zeta);
        if (st == PZ_OK && !(o->zeta >= 0.0 && o->zeta < 1.0))
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: reduce.damping = %g is out of"
                          " range [0, 1)", where, o->zeta);
        return st;
    }
    if (n->kind == PZ_Y_SEQ) {
        double *z = (double *)pz_malloc(c, (size_t)(r > 0 ? r : 1), sizeof *z);
        if (z == NULL) return PZ_ERR_NOMEM;
        for (int i = 0; i < r; i++) {
            /* entries beyond the list (truth modes) repeat the last */
            const pz_ynode *e = n->n > 0 ? n->vals[i < n->n ? i : n->n - 1] : NULL;
            int st = e ? pz_ynode_real(c, cs->doc, e, "reduce.damping", &z[i])
                       : PZ_ERROR(c, PZ_ERR_INPUT, "%s: reduce.damping is an"
                                  " empty list", where);
            if (st == PZ_OK && !(z[i] >= 0.0 && z[i] < 1.0))
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: reduce.damping[%d] = %g"
                              " is out of range [0, 1)", where, i, z[i]);
            if (st != PZ_OK) { pz_free(c, z); return st; }
        }
        o->damping = RD_DAMP_ZETAS;
        o->zetas = z;
        o->nzetas = r;
        *zetas = z;
        return PZ_OK;
    }
    return PZ_ERROR(c, PZ_ERR_INPUT, "%s: reduce.damping must be a ratio, a"
                    " list of ratios, or rayleigh", where);
}

/* Mode pictures (reduce/modeview.h) from fe's mesh.vtu and dofmap.mtx:
 * modes.vtu, modes.pvd, modes/, mode_<k>.png for the first RD_PICTURES
 * modes; data.mode_view says what was written, or why nothing was (a
 * model without a mesh, such as the synthetic one). */
int rd_pictures_manifest(pz_ctx *c, pz_ynode *man, const int *number,
                         int npng)
{
    pz_ynode *seq = pz_ynode_new_seq(c);
    int st = seq ? pz_ymap_set_at(c, man, "data.mode_view.pictures", seq)
                 : PZ_ERR_NOMEM;
    for (int i = 0; i < npng && st == PZ_OK; i++) {
        char name[64];
        snprintf(name, sizeof name, "mode_%d.png", number[i]);
        st = pz_yseq_push(c, seq, pz_ynode_new_str(c, name));
    }
    if (st == PZ_OK && npng == 0)
        st = pz_ymap_set_str(c, man, "data.mode_view.pictures_skipped",
                             "gnuplot missing or failed (see the warning)");
    return st;
}

static int rd_stage_modeview(pz_ctx *c, const pz_stage_in *in,
                             pz_stage_writer *w, const rd_modes *md,
                             const pz_mat *dm, const char *dmname)
{
    pz_ynode *man = pz_stage_manifest(w);
    rd_vtu_mesh *mesh = NULL;
    pz_mat *U = NULL;
    char *p = NULL;
    int st, npng = 0;

    if (!rd_fe_has(in, "mesh.vtu") || dm == NULL)
        return pz_ymap_set_str(c, man, "data.mode_view.skipped", "fe wrote no"
                               " mesh.vtu and dofmap.mtx (a model without a"
                               " mesh): no modes.vtu, modes.pvd, pictures");
    st = pz_stage_in_path(c, in, "mesh.vtu", &p);
    if (st == PZ_OK) st = rd_vtu_mesh_read(c, p, &mesh);
    if (st == PZ_OK) st = rd_modes_on_mesh(c, mesh, dm, dmname, md->Phi, &U);
    if (st == PZ_OK)
        st = rd_modes_view_write(c, pz_stage_dir(w), mesh, U, md->freq_hz,
                                 md->number, RD_PICTURES, &npng);
    if (st >= 0) {
        int s2 = pz_ymap_set_str(c, man, "data.mode_view.vtu", "modes.vtu");
        if (s2 == PZ_OK) s2 = pz_ymap_set_str(c, man, "data.mode_view.pvd",
                                              "modes.pvd");
        if (s2 == PZ_OK) s2 = rd_pictures_manifest(c, man, md->number, npng);
        if (s2 != PZ_OK) st = s2;
    }
    rd_vtu_mesh_free(c, &mesh);
    pz_mat_free(c, &U);
    pz_free(c, p);
    return st;
}

#ifdef RD_HAVE_FE
static int ends_with(const char *s, const char *t)
{
    size_t a = strlen(s), b = strlen(t);
    return a >= b && strcmp(s + a - b, t) == 0;
}

/* The strain-energy overlap of the first P modes with each patch region
 * (reduce/energy.h) into the participation tree part; the mesh is fe's
 * mesh.msh (a .geo case) or the case's .msh (fe/ is fresh, so both are
 * the ones fe assembled).  *note: why it was skipped (NULL: computed). */
static int rd_stage_energy(pz_ctx *c, const pz_case *cs,
                           const pz_stage_in *in, const rd_modes *md, int P,
                           const pz_mat *dm, const char *dmname,
                           const rd_names_t *pn, pz_ynode *part,
                           const char **note)
{
    fe_case_model *cm = NULL;
    fe_mesh *mesh = NULL;
    pz_mat *E = NULL;
    double *area = NULL;
    char *p = NULL;
    int st;

    *note = NULL;
    if (&fe_case_model_read == NULL || &fe_case_model_free == NULL ||
        &fe_case_mesh == NULL) {
        *note = "this program does not link fe's case reader";
        return PZ_OK;
    }
    if (dm == NULL || pn->k < 1 || pz_case_node(cs, "patches") == NULL) {
        *note = "no patches, mesh or dofmap.mtx in fe/";
        return PZ_OK;
    }
    st = fe_case_model_read(c, cs, &cm);
    if (st != PZ_OK) goto done;
    if (cm->model.npatch != pn->k) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s/manifest.yaml: fe wrote %d patches,"
                      " the case has %d: fe artifacts are inconsistent",
                      in->dir, pn->k, cm->model.npatch);
        goto done;
    }
    for (int j = 0; j < pn->k; j++)
        if (strcmp(cm->model.patch[j].name, pn->v[j]) != 0) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s/manifest.yaml: patch %d is %s,"
                          " the case's is %s: fe artifacts are inconsistent",
                          in->dir, j + 1, pn->v[j], cm->model.patch[j].name);
            goto done;
        }
    if (rd_fe_has(in, "mesh.msh")) {
        st = pz_stage_in_path(c, in, "mesh.msh", &p);
        if (st == PZ_OK) st = fe_mesh_read(c, p, &mesh);
    } else if (!ends_with(cm->mesh_path, ".geo")) {
        st = fe_case_mesh(c, cs, cm, in->dir, &mesh);
    } else {
        *note = "fe/ holds no mesh.msh for the case's .geo";
        goto done;
    }
    if (st == PZ_OK)
        st = rd_patch_energy(c, mesh, &cm->model, dm, dmname, md, P, &E, &area);
    if (st == PZ_OK)
        st = rd_participation_add_energy(c, part, (const char *const *)pn->v,
                                         E, area);
done:
    pz_mat_free(c, &E);
    pz_free(c, area);
    pz_free(c, p);
    fe_mesh_free(c, &mesh);
    fe_case_model_free(c, &cm);
    return st;
}
#endif

int rd_stage_run(pz_ctx *c, const pz_case *cs, const char *outdir,
                 pz_stage_writer *w)
{
    int st = PZ_OK, is_free = 0, sc = 0, npm = 5, nlist = 0;
    int nu, nw, ny, np = 0;
    long lv = 0;
    double fmax = 0.0, truth_fmax = 200.0, sigma = 0.0, tol = 1e-6;
    double *listd = NULL, *zetas = NULL, *tzetas = NULL;
    int *list = NULL;
    const char *sel_key = "reduce.modes";
    pz_stage_in *in = NULL;
    pz_sparse *K = NULL, *M = NULL, *Dd = NULL;
    pz_mat *Bu = NULL, *Ew = NULL, *Cy = NULL, *Cm = NULL, *Bp = NULL, *Cp = NULL;
    rd_names_t un = {NULL, 0}, wn = {NULL, 0}, yn = {NULL, 0}, mn = {NULL, 0};
    rd_names_t pn = {NULL, 0};
    double *nums = NULL;
    const pz_ynode *unode, *wnode, *ynode, *mnode, *pnode;
    rd_modes_opts mo, to;
    rd_modes *md = NULL, *tm = NULL;
    rd_ss_opts so, tso;
    rd_ss *ss = NULL, *ts = NULL;
    pz_ynode *part = NULL, *man;
    char *path = NULL, *text = NULL, *dmname = NULL;
    pz_mat *dm = NULL;
    size_t len = 0;

    /* ---- the case ---- */
    if (pz_case_node(cs, "reduce.fmax") != NULL) {
        sel_key = "reduce.fmax";
        st = pz_case_real(c, cs, "reduce.fmax", &fmax);
    } else if (pz_case_node(cs, "reduce.mode_list") != NULL) {
        sel_key = "reduce.mode_list";
        st = pz_case_reals(c, cs, "reduce.mode_list", &listd, &nlist);
    } else if (pz_case_node(cs, "reduce.modes") != NULL) {
        st = pz_case_int(c, cs, "reduce.modes", &lv);
    } else {
        lv = 3;
    }
    if (st == PZ_OK && ((pz_case_node(cs, "reduce.fmax") != NULL) +
                        (pz_case_node(cs, "reduce.mode_list") != NULL) +
                        (pz_case_node(cs, "reduce.modes") != NULL)) > 1) {
        char where[512];
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: give one of reduce.modes,"
                      " reduce.fmax, reduce.mode_list",
                      pz_case_where(cs, "reduce", where, sizeof where));
    }
    if (st == PZ_OK) st = pz_case_bool(c, cs, "reduce.static_correction", &sc);
    if (st == PZ_OK) st = pz_case_real(c, cs, "reduce.truth_fmax", &truth_fmax);
    if (st != PZ_OK) goto done;
    {
        long pm = 5;
        st = pz_case_int(c, cs, "reduce.participation_modes", &pm);
        npm = (int)pm;
    }
    if (st == PZ_OK) st = pz_case_real(c, cs, "reduce.sigma", &sigma);
    if (st == PZ_OK) st = pz_case_real(c, cs, "reduce.tol", &tol);
    if (st != PZ_OK) goto done;
    if (listd != NULL) {
        list = (int *)pz_malloc(c, (size_t)nlist, sizeof *list);
        if (list == NULL) { st = PZ_ERR_NOMEM; goto done; }
        for (int k = 0; k < nlist; k++) {
            list[k] = (int)listd[k];
            if ((double)list[k] != listd[k]) {
                char where[512];
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: reduce.mode_list[%d] = %g"
                              " is not a mode number", pz_case_where(cs,
                              "reduce.mode_list", where, sizeof where), k,
                              listd[k]);
                goto done;
            }
        }
    }

    /* ---- fe's artifacts ---- */
    st = rd_check_fe_fresh(c, cs, outdir);
    if (st == PZ_OK) st = pz_stage_open(c, outdir, "fe", &in);
    if (st != PZ_OK) goto done;
    {
        const pz_ynode *f = pz_stage_in_data(in, "free");
        if (f != NULL) st = pz_ynode_bool(c, in->manifest, f, "data.free", &is_free);
        if (st != PZ_OK) goto done;
    }
    st = rd_read_sparse(c, in, "K.mtx", 0, &K);
    if (st == PZ_OK) st = rd_read_sparse(c, in, "M.mtx", 0, &M);
    if (st == PZ_OK) st = rd_read_sparse(c, in, "Dd.mtx", 1, &Dd);
    if (st == PZ_OK) st = rd_read_dense(c, in, "Bu.mtx", 0, &Bu);
    if (st == PZ_OK) st = rd_read_dense(c, in, "Ew.mtx", 1, &Ew);
    if (st == PZ_OK) st = rd_read_dense(c, in, "Cy.mtx", 0, &Cy);
    if (st == PZ_OK) st = rd_read_dense(c, in, "Cm.mtx", 1, &Cm);
    if (st == PZ_OK) st = rd_read_dense(c, in, "Bu_patch.mtx", 1, &Bp);
    if (st == PZ_OK) st = rd_read_dense(c, in, "Cy_patch.mtx", 1, &Cp);
    if (st != PZ_OK) goto done;
    nu = Bu->n;
    nw = Ew ? Ew->n : 0;
    ny = Cy->m;
    st = rd_names(c, in, "inputs", nu, &un, &unode);
    if (st == PZ_OK) st = rd_names(c, in, "disturbances", nw, &wn, &wnode);
    if (st == PZ_OK) st = rd_names(c, in, "outputs", ny, &yn, &ynode);
    if (st == PZ_OK) st = rd_names(c, in, "measurements", Cm ? Cm->m : 0, &mn, &mnode);
    if (st == PZ_OK && (Bp || Cp)) {
        np = Bp ? Bp->n : Cp->m;
        st = rd_names(c, in, "patches", -1, &pn, &pnode);
        if (st == PZ_OK && pnode != NULL && pnode->n != np)
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s/manifest.yaml: data.patches"
                          " names %d patches, Bu_patch/Cy_patch have %d",
                          in->dir, pnode->n, np);
        if (st == PZ_OK && pnode == NULL) {       /* unnamed: patch1, ... */
            rd_names_free(c, &pn);
            pn.v = (char **)pz_calloc(c, (size_t)np, sizeof *pn.v);
            if (pn.v == NULL) { st = PZ_ERR_NOMEM; goto done; }
            pn.k = np;
            for (int j = 0; j < np && st == PZ_OK; j++) {
                pn.v[j] = pz_asprintf(c, "patch%d", j + 1);
                if (pn.v[j] == NULL) st = PZ_ERR_NOMEM;
            }
        }
    }
    if (st != PZ_OK) goto done;
    if (K->n != M->n || Bu->m != K->n || Cy->n != K->n ||
        (Ew && Ew->m != K->n) || (Cm && Cm->n != K->n) ||
        (Bp && Bp->m != K->n) || (Cp && Cp->n != K->n) ||
        (Bp && Cp && Bp->n != Cp->m)) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: fe artifacts are inconsistent: K"
                      " is %d x %d, M %d x %d, Bu %d x %d, Cy %d x %d", in->dir,
                      K->m, K->n, M->m, M->n, Bu->m, Bu->n, Cy->m, Cy->n);
        goto done;
    }

    /* ---- the modes ---- */
    rd_modes_opts_init(&mo);
    mo.sigma = sigma;
    mo.tol = tol;
    mo.free = is_free;
    if (fmax > 0.0) {
        mo.select = RD_SELECT_BAND;
        mo.fmax_hz = fmax;
    } else if (list != NULL) {
        mo.select = RD_SELECT_LIST;
        mo.list = list;
        mo.nlist = nlist;
    } else {
        mo.count = (int)lv;
    }
    /* The truth set first: every mode below truth_fmax, complete by its
     * inertia count; the design modes are a subset of it when it reaches
     * far enough (one solve instead of two), else they get their own. */
    rd_modes_opts_init(&to);
    to.sigma = sigma;
    to.tol = tol;
    to.free = is_free;
    to.select = RD_SELECT_BAND;
    to.fmax_hz = truth_fmax;
    {
        long below = 0;
        st = rd_modes_count_below(c, K, M, pow(2 * M_PI * truth_fmax, 2), &below);
        if (st != PZ_OK) goto done;
        if (below < 1 || below > K->n - 1) {
            /* nothing below truth_fmax, or more than the solver gives: the
             * truth model is the design model */
            to = mo;
        }
    }
    st = rd_modes_compute(c, K, M, &to, &tm);
    if (st < 0) {
        if (st == PZ_ERR_INPUT && to.select == mo.select && to.fmax_hz == mo.fmax_hz &&
            (strstr(c->msg, "band") || strstr(c->msg, "modes") ||
             strstr(c->msg, "mode_list")) &&
            !strstr(c->msg, "rigid") && !strstr(c->msg, "positive"))
            st = rd_blame(c, cs, sel_key, st);
        goto done;
    }
    st = rd_modes_subset(c, tm, &mo, &md);
    if (st == PZ_WARNING) {                      /* beyond the truth band */
        st = rd_modes_compute(c, K, M, &mo, &md);
        if (st == PZ_ERR_INPUT && (strstr(c->msg, "band") ||
                                   strstr(c->msg, "modes") ||
                                   strstr(c->msg, "mode_list")) &&
            !strstr(c->msg, "rigid") && !strstr(c->msg, "positive"))
            st = rd_blame(c, cs, sel_key, st);
        if (st >= 0 && md->r > tm->r) {          /* truth at least the design */
            rd_modes_opts all;
            int *pos = (int *)pz_malloc(c, (size_t)md->r, sizeof *pos);
            if (pos == NULL) { st = PZ_ERR_NOMEM; goto done; }
            for (int k = 0; k < md->r; k++) pos[k] = k + 1;
            rd_modes_opts_init(&all);               /* every pair of md */
            all.select = RD_SELECT_LIST;
            all.list = pos;
            all.nlist = md->r;
            rd_modes_free(c, &tm);
            st = rd_modes_subset(c, md, &all, &tm);
            pz_free(c, pos);
            if (st == PZ_WARNING) st = PZ_ERR_INTERNAL;
        }
    } else if (st == PZ_ERR_INPUT) {
        st = rd_blame(c, cs, sel_key, st);
    }
    if (st < 0) goto done;
    st = PZ_OK;

    /* ---- state space ---- */
    rd_ss_opts_init(&so);
    st = rd_damping_opts(c, cs, md->r, Dd != NULL, "fe wrote no Dd.mtx", &so,
                         &zetas);
    if (st != PZ_OK) goto done;
    if (so.damping == RD_DAMP_MATRIX) so.Dd = Dd;
    so.static_correction = sc;
    so.free = is_free;
    st = rd_ss_build(c, K, M, md, Bu, Ew, Cy, Cm, &so, &ss);
    if (st != PZ_OK) goto done;
    rd_ss_opts_init(&tso);
    st = rd_damping_opts(c, cs, tm->r, Dd != NULL, "fe wrote no Dd.mtx",
                         &tso, &tzetas);
    if (st != PZ_OK) goto done;
    if (tso.damping == RD_DAMP_MATRIX) tso.Dd = Dd;
    tso.static_correction = 1;
    tso.free = is_free;
    st = rd_ss_build(c, K, M, tm, Bu, Ew, Cy, Cm, &tso, &ts);
    if (st != PZ_OK) goto done;

    /* ---- files ---- */
    st = rd_write_ss(c, w, "", md, ss);
    if (st != PZ_OK) goto done;
    path = pz_stage_path(c, w, "truth");
    if (path == NULL) { st = PZ_ERR_NOMEM; goto done; }
    st = pz_mkdirs(c, path);
    PZ_FREE(c, &path);
    if (st == PZ_OK) st = rd_write_ss(c, w, "truth/", tm, ts);
    if (st != PZ_OK) goto done;
    st = pz_stage_write_dense(c, w, "Phi_m.mtx", md->Phi, "mass-normalized "
                              "mode shapes (Phi_m' M Phi_m = I), rows: fe "
                              "DOFs (dofmap.mtx)");
    if (st != PZ_OK) goto done;
    st = rd_participation_yaml(c, md, npm, Bp, Cp, (const char *const *)pn.v,
                               Bu, (const char *const *)un.v, Cy,
                               (const char *const *)yn.v, &part);
    if (st == PZ_OK && rd_fe_has(in, "dofmap.mtx"))
        st = rd_read_dense(c, in, "dofmap.mtx", 1, &dm);
    if (st == PZ_OK) {
        const char *note = "reduce was built without fe";
        int P = npm < md->r ? npm : md->r;
        dmname = pz_asprintf(c, "%s/dofmap.mtx", in->dir);
        if (dmname == NULL) st = PZ_ERR_NOMEM;
        if (P > 64) P = 64;
#ifdef RD_HAVE_FE
        if (st == PZ_OK)
            st = rd_stage_energy(c, cs, in, md, P, dm, dmname, &pn, part, &note);
#endif
        if (st == PZ_OK)
            st = note ? pz_ymap_set_str(c, pz_stage_manifest(w),
                                        "data.participation.energy_skipped",
                                        note)
                      : pz_ymap_set_at(c, pz_stage_manifest(w),
                                       "data.participation.energy",
                                       pz_ynode_new_plain(c, "true"));
    }
    if (st == PZ_OK) st = pz_yaml_emit(c, part, &text, &len);
    if (st == PZ_OK) {
        path = pz_stage_path(c, w, "participation.yaml");
        st = path ? pz_write_file(c, path, text, len) : PZ_ERR_NOMEM;
    }
    if (st != PZ_OK) goto done;
    st = rd_stage_modeview(c, in, w, md, dm, dmname);
    if (st < 0) goto done;
    st = PZ_OK;

    /* ---- manifest data ---- */
    man = pz_stage_manifest(w);
    st = pz_ymap_set_int(c, man, "data.nx", ss->nx);
    if (st == PZ_OK) st = pz_ymap_set_int(c, man, "data.modes", md->r);
    if (st == PZ_OK) st = pz_ymap_set_reals(c, man, "data.freq_hz", md->freq_hz, md->r);
    if (st == PZ_OK) st = pz_ymap_set_reals(c, man, "data.zeta", ss->zeta, md->r);
    {
        const struct { const char *key; const pz_ynode *n; } sig[] = {
            {"data.inputs", unode}, {"data.disturbances", wnode},
            {"data.outputs", ynode}, {"data.measurements", mnode}};
        for (size_t k = 0; k < 4 && st == PZ_OK; k++) {
            pz_ynode *d = sig[k].n ? pz_ynode_dup(c, sig[k].n) : pz_ynode_new_map(c);
            st = pz_ymap_set_at(c, man, sig[k].key, d);
        }
    }
    nums = (double *)pz_malloc(c, (size_t)md->r, sizeof *nums);
    if (nums == NULL) st = PZ_ERR_NOMEM;
    for (int i = 0; st == PZ_OK && i < md->r; i++) nums[i] = md->number[i];
    if (st == PZ_OK) st = pz_ymap_set_reals(c, man, "data.mode_numbers", nums, md->r);
    if (st == PZ_OK) st = pz_ymap_set_at(c, man, "data.static_correction.on",
                                         pz_ynode_new_plain(c, sc ? "true" : "false"));
    if (st == PZ_OK) st = pz_ymap_set_str(c, man, "data.static_correction.from",
                                          is_free ? "K - sigma M" : "K");
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.checks.max_residual", md->max_resid);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.checks.residual_floor", md->max_floor);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.checks.orthonormality", md->orth);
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
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.truth.fmax_hz", truth_fmax);
    if (st == PZ_OK) st = pz_ymap_set_real(c, man, "data.truth.max_residual", tm->max_resid);
done:
    pz_free(c, path);
    pz_free(c, text);
    pz_free(c, dmname);
    pz_mat_free(c, &dm);
    pz_ynode_free(c, part);
    rd_ss_free(c, &ss);
    rd_ss_free(c, &ts);
    rd_modes_free(c, &md);
    rd_modes_free(c, &tm);
    pz_free(c, zetas);
    pz_free(c, tzetas);
    pz_free(c, list);
    pz_free(c, listd);
    pz_free(c, nums);
    rd_names_free(c, &un);
    rd_names_free(c, &wn);
    rd_names_free(c, &yn);
    rd_names_free(c, &mn);
    rd_names_free(c, &pn);
    pz_sparse_free(c, &K);
    pz_sparse_free(c, &M);
    pz_sparse_free(c, &Dd);
    pz_mat_free(c, &Bu);
    pz_mat_free(c, &Ew);
    pz_mat_free(c, &Cy);
    pz_mat_free(c, &Cm);
    pz_mat_free(c, &Bp);
    pz_mat_free(c, &Cp);
    pz_stage_in_free(c, &in);
    return st;
}

const pz_stage_def rd_stage = {
    "reduce",
    "modes of fe's K, M (shift-invert Lanczos), state space, truth model",
    "Reads OUTDIR/fe/, writes OUTDIR/reduce/: freq_hz A B E C D F Cm Phi_m"
    " .mtx, participation.yaml, truth/ (docs/reduce.md).",
    1,
    rd_sections,
    rd_upstream,
    rd_keys,
    (int)(sizeof rd_keys / sizeof rd_keys[0]),
    NULL,
    rd_stage_run,
};
