/* stage.c: the 'design' stage (design/stage.h): case-file keys, reading
 * reduce/, running the design (design.h), writing design/ and its manifest
 * data.  The artifact names and the manifest data follow the team brief
 * (THE CONTROLLER FORM); docs/design.md documents every key.
 */
#define _POSIX_C_SOURCE 200809L   /* posix_spawnp, waitpid */
#include "design/stage.h"

#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <sys/wait.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/mm.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "design/design.h"
#include "design/truth.h"

/* room for one "file:line:col" or "--set ..." position */
enum { DSN_WHERE_LEN = 256 };

#define INF HUGE_VAL

const pz_keydef dsn_keys[] = {
    {"design.T", PZ_KEY_REAL, "s", "1.0e-3", 0.0, 1.0, 1, 0,
     "sample time of the controller (default 1 kHz)"},
    {"design.actuators", PZ_KEY_STRINGS, "", NULL, 0, 0, 0, 1,
     "actuator channels used (names of reduce's inputs, e.g. [A2R])"},
    {"design.sensors", PZ_KEY_STRINGS, "", NULL, 0, 0, 0, 1,
     "sensor channels used (names of reduce's outputs, e.g. [S2L])"},
    {"design.frequencies", PZ_KEY_REALS, "Hz", NULL, 0.0, INF, 1, 1,
     "disturbance/reference tones of the additional dynamics (2.3)"},
    {"design.multiplicity", PZ_KEY_REALS, "", NULL, 1.0, 8.0, 0, 0,
     "multiplicity m_i of each tone in delta(z) (2.3); default all 1"},
    {"design.internal_model", PZ_KEY_STRING, "", "rotation", 0, 0, 0, 0,
     "rotation (one exact 2x2 block per tone and output) or companion "
     "(2.4 exactly)"},
    {"design.Q", PZ_KEY_ANY, "", "identity", 0, 0, 0, 0,
     "LQ state weight (2.8) of the design model: identity, a number (times "
     "I), a list (diagonal) or a list of rows"},
    {"design.R", PZ_KEY_ANY, "V^-2", "10", 0, 0, 0, 0,
     "LQ input weight (2.8) on the patch volts: number, list, or rows"},
    {"design.Qw", PZ_KEY_ANY, "N^2", "1.0", 0, 0, 0, 0,
     "process-noise covariance on the disturbance inputs (2.12)"},
    {"design.Rv", PZ_KEY_ANY, "V^2", "1.0e-6", 0, 0, 0, 0,
     "measurement-noise covariance of the sensors (2.11)"},
    {"design.solver", PZ_KEY_STRING, "", "qz", 0, 0, 0, 0,
     "preferred DARE solver: qz (balanced extended pencil) or sda "
     "(doubling); the other one always cross-checks"},
    {"design.eig_tolerance", PZ_KEY_REAL, "", "1.0e-6", 0.0, 0.1, 1, 0,
     "largest relative error of eig(Phi_a) against the tones"},
    {"design.plots", PZ_KEY_BOOL, "", "true", 0, 0, 0, 0,
     "write freqresp.png (disturbance to sensor, open and closed loop) with "
     "gnuplot; a warning when gnuplot is missing"},
    {"design.truth_check", PZ_KEY_STRING, "", "error", 0, 0, 0, 0,
     "close the loop with reduce/truth/ (all modes to truth_fmax, static "
     "correction): error (an unstable loop is refused, exit 2), warn, or "
     "off"},
};
const int dsn_nkeys = (int)(sizeof(dsn_keys) / sizeof(dsn_keys[0]));

static const char *const dsn_sections[] = {"design", "hardware", NULL};
static const char *const dsn_upstream[] = {"reduce", NULL};

/* ---- reading the case ------------------------------------------------- */

/* a weight from a PZ_KEY_ANY node: identity | number | [d1, d2, ..] |
 * [[row], [row], ..]; *vals allocated when needed */
static int read_weight(pz_ctx *c, const pz_case *cs, const char *path,
                       const char *dflt, dsn_weight *w, double **vals,
                       char *text, size_t textsz)
{
    const pz_ynode *n = pz_case_node(cs, path);
    char where[256];
    int st = PZ_OK, i, j, rows, cols;
    memset(w, 0, sizeof(*w));
    *vals = NULL;
    pz_case_where(cs, path, where, sizeof(where));
    if (n == NULL) {
        if (strcmp(dflt, "identity") == 0) {
            w->kind = DSN_W_IDENTITY;
        } else {
            w->kind = DSN_W_SCALAR;
            w->s = strtod(dflt, NULL);
        }
        snprintf(text, textsz, "%s", dflt);
        return PZ_OK;
    }
    if (n->kind == PZ_Y_SCALAR) {
        snprintf(text, textsz, "%s", n->str);
        if (strcmp(n->str, "identity") == 0 || strcmp(n->str, "I") == 0) {
            w->kind = DSN_W_IDENTITY;
            return PZ_OK;
        }
        {
            char *end = NULL;
            (void)strtod(n->str, &end);
            if (n->quoted || end == n->str || *end != '\0')
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s = %s: must be "
                                "identity, a number (times I), a list "
                                "(diagonal) or a list of rows", where, path,
                                n->str);
        }
        w->kind = DSN_W_SCALAR;
        return pz_ynode_real(c, cs->doc, n, path, &w->s);
    }
    if (n->kind != PZ_Y_SEQ || n->n < 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s must be identity, a number,"
                        " a list (diagonal) or a list of rows", where, path);
    snprintf(text, textsz, "%s", n->vals[0]->kind == PZ_Y_SEQ ? "matrix"
                                                              : "diagonal");
    if (n->vals[0]->kind == PZ_Y_SCALAR) {
        *vals = (double *)pz_malloc(c, (size_t)n->n, sizeof(double));
        if (*vals == NULL) return PZ_ERR_NOMEM;
        for (i = 0; i < n->n && st == PZ_OK; i++) {
            if (n->vals[i]->kind != PZ_Y_SCALAR)
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s[%d] is not a number",
                              where, path, i);
            else
                st = pz_ynode_real(c, cs->doc, n->vals[i], path, &(*vals)[i]);
        }
        w->kind = DSN_W_DIAG;
        w->v = *vals;
        w->nv = n->n;
        return st;
    }
    rows = n->n;
    cols = n->vals[0]->n;
    if (rows != cols)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s has %d rows of %d values: "
                        "not square", where, path, rows, cols);
    *vals = (double *)pz_malloc(c, (size_t)rows * (size_t)cols,
                                sizeof(double));
    if (*vals == NULL) return PZ_ERR_NOMEM;
    for (i = 0; i < rows && st == PZ_OK; i++) {
        const pz_ynode *r = n->vals[i];
        if (r->kind != PZ_Y_SEQ || r->n != cols) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s row %d does not have %d "
                          "values", where, path, i, cols);
            break;
        }
        for (j = 0; j < cols && st == PZ_OK; j++) {
            if (r->vals[j]->kind != PZ_Y_SCALAR)
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s[%d][%d] is not a "
                              "number", where, path, i, j);
            else
                st = pz_ynode_real(c, cs->doc, r->vals[j], path,
                                   &(*vals)[i + (size_t)j * rows]);
        }
    }
    w->kind = DSN_W_FULL;
    w->v = *vals;
    w->nv = rows * cols;
    return st;
}

/* the strings of a PZ_KEY_STRINGS key (pointers into the case tree) */
static int read_strings(pz_ctx *c, const pz_case *cs, const char *path,
                        const char ***out, int *n)
{
    const pz_ynode *node = pz_case_node(cs, path);
    char where[256];
    int i;
    *out = NULL;
    *n = 0;
    pz_case_where(cs, path, where, sizeof(where));
    if (node == NULL)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: missing required key %s", where,
                        path);
    if (node->kind == PZ_Y_SCALAR) {
        *out = (const char **)pz_malloc(c, 1, sizeof(char *));
        if (*out == NULL) return PZ_ERR_NOMEM;
        (*out)[0] = node->str;
        *n = 1;
        return PZ_OK;
    }
    if (node->kind != PZ_Y_SEQ || node->n < 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s must be a list of channel "
                        "names", where, path);
    *out = (const char **)pz_malloc(c, (size_t)node->n, sizeof(char *));
    if (*out == NULL) return PZ_ERR_NOMEM;
    for (i = 0; i < node->n; i++) {
        if (node->vals[i]->kind != PZ_Y_SCALAR) {
            pz_free(c, *out);
            *out = NULL;
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s[%d] is not a channel "
                            "name", where, path, i);
        }
        (*out)[i] = node->vals[i]->str;
    }
    *n = node->n;
    return PZ_OK;
}

/* ---- reading reduce/ -------------------------------------------------- */

typedef struct chanlist {
    int n;
    char **name;      /* "A2R"          */
    char **label;     /* "A2R [V]"      */
} chanlist;

static void chan_free(pz_ctx *c, chanlist *l)
{
    int i;
    for (i = 0; i < l->n; i++) {
        if (l->name) pz_free(c, l->name[i]);
        if (l->label) pz_free(c, l->label[i]);
    }
    pz_free(c, l->name);
    pz_free(c, l->label);
    memset(l, 0, sizeof(*l));
}

/* data.<key> of the reduce manifest: {u1: "A1L [V]", ...} in order 1..n */
static int read_channels(pz_ctx *c, const pz_stage_in *in, const char *key,
                         char prefix, int n, chanlist *l)
{
    const pz_ynode *m = pz_stage_in_data(in, key);
    int i, st = PZ_OK;
    memset(l, 0, sizeof(*l));
    if (m == NULL || m->kind != PZ_Y_MAP || m->n != n)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s/manifest.yaml: data.%s must map "
                        "%c1..%c%d to channel names", in->dir, key, prefix,
                        prefix, n);
    l->name = (char **)pz_calloc(c, (size_t)n, sizeof(char *));
    l->label = (char **)pz_calloc(c, (size_t)n, sizeof(char *));
    if (l->name == NULL || l->label == NULL) { st = PZ_ERR_NOMEM; goto done; }
    l->n = n;
    for (i = 0; i < n; i++) {
        const char *k = m->keys[i]->str, *v = m->vals[i]->str, *sp;
        char *end = NULL;
        long idx = (k[0] == prefix) ? strtol(k + 1, &end, 10) : -1;
        if (idx < 1 || idx > n || end == NULL || *end != '\0' || v == NULL
            || l->name[idx - 1] != NULL) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s/manifest.yaml: data.%s.%s is "
                          "not a channel %c1..%c%d", in->dir, key, k, prefix,
                          prefix, n);
            goto done;
        }
        sp = strchr(v, ' ');
        l->label[idx - 1] = pz_strdup(c, v);
        l->name[idx - 1] = pz_strdup(c, v);
        if (l->label[idx - 1] == NULL || l->name[idx - 1] == NULL) {
            st = PZ_ERR_NOMEM;
            goto done;
        }
        if (sp != NULL) l->name[idx - 1][sp - v] = '\0';
    }
done:
    if (st != PZ_OK) chan_free(c, l);
    return st;
}

static int read_mat(pz_ctx *c, const pz_stage_in *in, const char *name,
                    int optional, pz_mat **A)
{
    char *path = NULL;
    const pz_ynode *files = pz_ymap_get(in->manifest->root, "files");
    int st;
    *A = NULL;
    if (optional && pz_ymap_get(files, name) == NULL) return PZ_OK;
    if ((st = pz_stage_in_path(c, in, name, &path)) != PZ_OK) return st;
    st = pz_mm_read_any_dense(c, path, A);
    pz_free(c, path);
    return st;
}

/* ---- plots ------------------------------------------------------------ */

extern char **environ;

/* run "gnuplot script" with stdin/stdout/stderr on /dev/null; returns the
 * exit status, or -1 when gnuplot could not be started */
static int run_gnuplot(pz_ctx *c, const char *dir, const char *script)
{
    posix_spawn_file_actions_t fa;
    pid_t pid;
    int status = 0, rc;
    char *argv[5], *cd = pz_asprintf(c, "cd '%s'", dir);
    if (cd == NULL) return -1;
    argv[0] = (char *)"gnuplot";
    argv[1] = (char *)"-e";
    argv[2] = cd;
    argv[3] = (char *)script;
    argv[4] = NULL;
    if (posix_spawn_file_actions_init(&fa) != 0) return -1;
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    rc = posix_spawnp(&pid, "gnuplot", &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    pz_free(c, cd);
    if (rc != 0) return -1;
    if (waitpid(pid, &status, 0) < 0) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/* freqresp.dat/.gp/.png (disturbance -> sensor, open and closed loop); a
 * missing gnuplot is a warning, the data files are written anyway */
static int write_plots(pz_ctx *c, pz_stage_writer *w, const dsn_design *d)
{
    const dsn_analysis *a = d->an;
    char *dat = NULL, *gp = NULL, *png = NULL, *buf = NULL;
    size_t cap, len = 0;
    int st = PZ_OK, i, j, npair = a->ny * a->nw, rc;
    double floor_ = 0.0;
    dat = pz_stage_path(c, w, "freqresp.dat");
    gp = pz_stage_path(c, w, "freqresp.gp");
    png = pz_stage_path(c, w, "freqresp.png");
    cap = (size_t)a->nf * (size_t)(2 * npair + 1) * 26 + 4096;
    buf = (char *)pz_malloc(c, cap, 1);
    if (dat == NULL || gp == NULL || png == NULL || buf == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    len = (size_t)snprintf(buf, cap, "# f [Hz], then |G_wy| open and closed"
                           " loop per sensor y_i and disturbance w_j "
                           "(y1_w1 open, y1_w1 closed, ...)\n");
    for (i = 0; i < a->nf; i++) {
        len += (size_t)snprintf(buf + len, cap - len, "%.9g", a->f[i]);
        for (j = 0; j < npair; j++)
            len += (size_t)snprintf(buf + len, cap - len, " %.9g %.9g",
                                    a->ol[(size_t)i * npair + j],
                                    a->cl[(size_t)i * npair + j]);
        len += (size_t)snprintf(buf + len, cap - len, "\n");
    }
    if ((st = pz_write_file(c, dat, buf, len)) != PZ_OK) goto done;
    /* the plot's floor: 1e-9 of the largest open-loop response; a
     * closed-loop notch deeper than that (the internal model rejects its
     * tone exactly, often to 0, which a log axis would drop) is drawn down
     * to the floor, so that every tone's notch is visible */
    for (i = 0; i < a->nf * npair; i++)
        if (a->ol[i] > floor_) floor_ = a->ol[i];
    floor_ = floor_ > 0.0 ? 1e-9 * floor_ : 1e-30;
    len = (size_t)snprintf(buf, cap,
                           "set terminal pngcairo size 1000,640\n"
                           "set output 'freqresp.png'\n"
                           "set logscale xy\nset grid\nset format y '%%g'\n"
                           "set xlabel 'frequency [Hz]'\n"
                           "set ylabel '|y / w| [V/N]'\n"
                           "set title 'disturbance to sensor: open and "
                           "closed loop (T = %g s)'\n"
                           "set key outside right\n"
                           "fl = %.3e\nset yrange [fl:*]\nplot ", d->T,
                           floor_);
    for (j = 0; j < npair; j++)
        len += (size_t)snprintf(buf + len, cap - len,
                                "%s'freqresp.dat' using 1:($%d > fl ? $%d : "
                                "fl) with lines title 'y%d w%d open', '' "
                                "using 1:($%d > fl ? $%d : fl) with lines "
                                "title 'y%d w%d closed'", j ? ", " : "",
                                2 + 2 * j, 2 + 2 * j,
                                j % a->ny + 1, j / a->ny + 1, 3 + 2 * j,
                                3 + 2 * j, j % a->ny + 1, j / a->ny + 1);
    len += (size_t)snprintf(buf + len, cap - len, "\n");
    if ((st = pz_write_file(c, gp, buf, len)) != PZ_OK) goto done;
    rc = run_gnuplot(c, pz_stage_dir(w), "freqresp.gp");
    if (rc != 0) {
        char *p = pz_stage_path(c, w, "freqresp.png");
        if (p != NULL) { remove(p); pz_free(c, p); }
        st = PZ_WARN(c, "%s: no plot written (gnuplot %s); the data are in "
                     "freqresp.dat", "design",
                     rc < 0 ? "not found" : "failed");
    }
done:
    pz_free(c, dat);
    pz_free(c, gp);
    pz_free(c, png);
    pz_free(c, buf);
    return st;
}

/* ---- writing design/ -------------------------------------------------- */


static int write_yaml(pz_ctx *c, pz_stage_writer *w, const char *name,
                      const pz_ynode *node, const char *header)
{
    char *path = pz_stage_path(c, w, name), *text = NULL, *all = NULL;
    size_t len = 0;
    int st;
    if (path == NULL) return PZ_ERR_NOMEM;
    st = pz_yaml_emit(c, node, &text, &len);
    if (st == PZ_OK) {
        all = pz_asprintf(c, "%s%s", header, text);
        if (all == NULL) st = PZ_ERR_NOMEM;
    }
    if (st == PZ_OK) st = pz_write_file(c, path, all, strlen(all));
    pz_free(c, path);
    pz_free(c, text);
    pz_free(c, all);
    return st;
}

#define TRY(e) do { if ((st = (e)) != PZ_OK) goto done; } while (0)

static int seq_of_strings(pz_ctx *c, pz_ynode *map, const char *key,
                          const char *const *v, int n)
{
    pz_ynode *s = pz_ynode_new_seq(c);
    int i, st = PZ_OK;
    if (s == NULL) return PZ_ERR_NOMEM;
    for (i = 0; i < n && st == PZ_OK; i++) {
        pz_ynode *x = pz_ynode_new_str(c, v[i]);
        st = x ? pz_yseq_push(c, s, x) : PZ_ERR_NOMEM;
    }
    if (st == PZ_OK) return pz_ymap_set_at(c, map, key, s);
    pz_ynode_free(c, s);
    return st;
}

/* a weight in the manifest: the number for a scalar, the values for a
 * diagonal, else the word (identity, matrix) */
static int set_weight(pz_ctx *c, pz_ynode *map, const char *key,
                      const dsn_weight *w, const char *text)
{
    if (w->kind == DSN_W_SCALAR) return pz_ymap_set_real(c, map, key, w->s);
    if (w->kind == DSN_W_DIAG) return pz_ymap_set_reals(c, map, key, w->v,
                                                         w->nv);
    return pz_ymap_set_str(c, map, key, text);
}

static int dare_node(pz_ctx *c, pz_ynode *map, const char *prefix,
                     const dsn_dare_info *i)
{
    char k[128];
    int st = PZ_OK;
    struct { const char *name; double v; } f[] = {
        {"residual", i->residual}, {"cond", i->cond},
        {"cond_P", i->cond_P}, {"min_eig", i->min_eig},
        {"asymmetry", i->asymmetry},
        {"spectral_radius", i->spectral_radius}, {"digits", i->digits},
        {"qz_residual", i->qz_residual}, {"sda_residual", i->sda_residual},
        {"crosscheck_gain_diff", i->crosscheck_diff},
        {"error_estimate", i->error_estimate}};
    size_t q;
    for (q = 0; q < sizeof(f) / sizeof(f[0]) && st == PZ_OK; q++) {
        snprintf(k, sizeof(k), "%s.%s", prefix, f[q].name);
        if (isfinite(f[q].v)) st = pz_ymap_set_real(c, map, k, f[q].v);
        else st = pz_ymap_set_str(c, map, k, ".inf");
    }
    if (st != PZ_OK) return st;
    snprintf(k, sizeof(k), "%s.solver", prefix);
    st = pz_ymap_set_str(c, map, k, i->method == DSN_DARE_QZ ? "qz" : "sda");
    if (st != PZ_OK) return st;
    snprintf(k, sizeof(k), "%s.newton_estimate", prefix);
    if ((st = pz_ymap_set_int(c, map, k, i->newton_estimate)) != PZ_OK)
        return st;
    snprintf(k, sizeof(k), "%s.newton_steps", prefix);
    if ((st = pz_ymap_set_int(c, map, k, i->newton_steps)) != PZ_OK)
        return st;
    snprintf(k, sizeof(k), "%s.sda_iterations", prefix);
    return pz_ymap_set_int(c, map, k, i->sda_iterations);
}

/* ---- the truth check -------------------------------------------------- */

typedef struct truth_rec {
    int done;              /* 1: the check ran                             */
    dsn_truth_result r;
    int modes;             /* truth modes (n / 2)                          */
    double fmax_truth;     /* highest truth mode, Hz (0: unknown)          */
    double fmax_design;    /* highest design-model mode, Hz (0: unknown)   */
    int static_corr;       /* truth D nonzero                              */
} truth_rec;

static double max_entry(const pz_mat *A)
{
    double m = 0.0;
    int i;
    if (A == NULL) return 0.0;
    for (i = 0; i < A->m * A->n; i++)
        if (A->x[i] > m) m = A->x[i];
    return m;
}

/* the loop of reduce/truth/ with the controller (truth.h); PZ_OK when there
 * is no truth model (tr->done = 0) */
static int dsn_stage_truth(pz_ctx *c, const pz_stage_in *in, const char *mode,
                       const dsn_design *d, const char *const *acts,
                       const char *const *sens, truth_rec *tr)
{
    pz_mat *A = NULL, *B = NULL, *C = NULL, *D = NULL, *ft = NULL,
           *fd = NULL;
    const pz_ynode *files = pz_ymap_get(in->manifest->root, "files");
    char al[256], sl[256];
    int st = PZ_OK, i;
    size_t len;
    memset(tr, 0, sizeof(*tr));
    if (strcmp(mode, "off") == 0 || pz_ymap_get(files, "truth/A.mtx") == NULL)
        return PZ_OK;
    if ((st = read_mat(c, in, "truth/A.mtx", 0, &A)) != PZ_OK) goto done;
    if ((st = read_mat(c, in, "truth/B.mtx", 0, &B)) != PZ_OK) goto done;
    if ((st = read_mat(c, in, "truth/C.mtx", 0, &C)) != PZ_OK) goto done;
    if ((st = read_mat(c, in, "truth/D.mtx", 1, &D)) != PZ_OK) goto done;
    if ((st = read_mat(c, in, "truth/freq_hz.mtx", 1, &ft)) != PZ_OK)
        goto done;
    if ((st = read_mat(c, in, "freq_hz.mtx", 1, &fd)) != PZ_OK) goto done;
    if ((st = dsn_truth_loop(c, A, B, C, D, d->iu, d->nu, d->iy, d->ny, d->T,
                             d->ctrl, &tr->r)) != PZ_OK)
        goto done;
    tr->done = 1;
    tr->modes = A->n / 2;
    tr->fmax_truth = max_entry(ft);
    tr->fmax_design = max_entry(fd);
    tr->static_corr = D != NULL && pz_mat_norm_max(D) > 0.0;
    if (tr->r.rho < 1.0) goto done;
    al[0] = sl[0] = '\0';
    for (i = 0, len = 0; i < d->nu && len + 8 < sizeof(al); i++)
        len += (size_t)snprintf(al + len, sizeof(al) - len, "%s%s",
                                i ? ", " : "", acts[i]);
    for (i = 0, len = 0; i < d->ny && len + 8 < sizeof(sl); i++)
        len += (size_t)snprintf(sl + len, sizeof(sl) - len, "%s%s",
                                i ? ", " : "", sens[i]);
    {
        const char *fmt =
            "design.truth_check: the controller destabilizes the truth model"
            " (%s/truth: %d modes to %.5g Hz%s): closed-loop spectral radius"
            " %.6g >= 1, %d unstable pole(s), the worst %s %.5g Hz (|z| = "
            "%.9g) -- spillover from the modes the design model (%d modes to"
            " %.5g Hz) leaves out.  Design on more modes (reduce.modes), "
            "lower the estimator bandwidth (a larger design.Rv or a smaller "
            "design.Qw), or choose other channels than design.actuators "
            "[%s], design.sensors [%s] (docs/design.md, 'Spillover'); "
            "design.truth_check: warn keeps the design anyway";
        const char *what = tr->r.im > 0.0 ? "pole pair at" : "real pole, at";
        if (strcmp(mode, "warn") == 0)
            st = PZ_WARN(c, fmt, in->dir, tr->modes, tr->fmax_truth,
                         tr->static_corr ? ", static correction" : "",
                         tr->r.rho, tr->r.unstable, what, tr->r.freq_hz,
                         tr->r.rho, d->n_model / 2, tr->fmax_design, al, sl);
        else
            st = PZ_ERROR(c, PZ_ERR_INPUT, fmt, in->dir, tr->modes,
                          tr->fmax_truth,
                          tr->static_corr ? ", static correction" : "",
                          tr->r.rho, tr->r.unstable, what, tr->r.freq_hz,
                          tr->r.rho, d->n_model / 2, tr->fmax_design, al, sl);
    }
done:
    pz_mat_free(c, &A); pz_mat_free(c, &B); pz_mat_free(c, &C);
    pz_mat_free(c, &D); pz_mat_free(c, &ft); pz_mat_free(c, &fd);
    return st;
}

/* truth.* in a map (manifest data or analysis.yaml) */
static int truth_node(pz_ctx *c, pz_ynode *map, const char *prefix,
                      const char *mode, const truth_rec *tr)
{
    char k[128];
    int st;
    snprintf(k, sizeof(k), "%s.check", prefix);
    if ((st = pz_ymap_set_str(c, map, k, mode)) != PZ_OK) return st;
    if (!tr->done) {
        snprintf(k, sizeof(k), "%s.checked", prefix);
        return pz_ymap_set_at(c, map, k, pz_ynode_new_plain(c, "false"));
    }
    snprintf(k, sizeof(k), "%s.spectral_radius", prefix);
    if ((st = pz_ymap_set_real(c, map, k, tr->r.rho)) != PZ_OK) return st;
    snprintf(k, sizeof(k), "%s.stable", prefix);
    if ((st = pz_ymap_set_at(c, map, k, pz_ynode_new_plain(
             c, tr->r.rho < 1.0 ? "true" : "false"))) != PZ_OK)
        return st;
    snprintf(k, sizeof(k), "%s.unstable_poles", prefix);
    if ((st = pz_ymap_set_int(c, map, k, tr->r.unstable)) != PZ_OK) return st;
    snprintf(k, sizeof(k), "%s.worst_pole_freq_hz", prefix);
    if ((st = pz_ymap_set_real(c, map, k, tr->r.freq_hz)) != PZ_OK) return st;
    snprintf(k, sizeof(k), "%s.modes", prefix);
    if ((st = pz_ymap_set_int(c, map, k, tr->modes)) != PZ_OK) return st;
    snprintf(k, sizeof(k), "%s.static_correction", prefix);
    return pz_ymap_set_at(c, map, k, pz_ynode_new_plain(
        c, tr->static_corr ? "true" : "false"));
}

static int dsn_stage_run(pz_ctx *c, const pz_case *cs, const char *outdir,
                         pz_stage_writer *w)
{
    dsn_options o;
    dsn_model m;
    dsn_design *d = NULL;
    pz_stage_in *in = NULL;
    pz_mat *A = NULL, *B = NULL, *E = NULL, *C = NULL, *D = NULL, *F = NULL;
    chanlist ins, outs;
    const char **acts = NULL, **sens = NULL, *form = NULL, *solver = NULL,
               *tmode = NULL;
    truth_rec tr;
    double *freqs = NULL, *multd = NULL, *qv = NULL, *rv = NULL, *qwv = NULL,
           *rvv = NULL;
    int *mult = NULL, nfreq = 0, nmult = 0, st = PZ_OK, rst = PZ_OK, i, q,
        plots = 1;
    char where[256], qtext[64], rtext[64], qwtext[64], rvtext[64],
         twhere[DSN_WHERE_LEN], *fwhere = NULL;
    const char **fwp = NULL;
    pz_ynode *man, *an = NULL, *tones = NULL, *x = NULL;
    memset(&ins, 0, sizeof(ins));
    memset(&outs, 0, sizeof(outs));
    memset(&tr, 0, sizeof(tr));
    dsn_options_init(&o);
    /* the case */
    TRY(pz_case_real(c, cs, "design.T", &o.T));
    TRY(read_strings(c, cs, "design.actuators", &acts, &o.nact));
    TRY(read_strings(c, cs, "design.sensors", &sens, &o.nsens));
    TRY(pz_case_reals(c, cs, "design.frequencies", &freqs, &nfreq));
    o.actuators = acts;
    o.sensors = sens;
    o.freq_hz = freqs;
    o.ntones = nfreq;
    /* the positions of the tones and of T in the case file, for the
     * internal model's messages (dsn_intmodel_new) */
    {
        const pz_ynode *fl = pz_case_node(cs, "design.frequencies");
        fwhere = (char *)pz_malloc(c, (size_t)nfreq + 1, DSN_WHERE_LEN);
        fwp = (const char **)pz_malloc(c, (size_t)nfreq + 1, sizeof *fwp);
        if (fwhere == NULL || fwp == NULL) { st = PZ_ERR_NOMEM; goto done; }
        for (i = 0; i < nfreq; i++) {
            char *pw = fwhere + (size_t)i * DSN_WHERE_LEN;
            if (fl != NULL && fl->kind == PZ_Y_SEQ && i < fl->n)
                pz_ynode_where(cs->doc, fl->vals[i], pw, DSN_WHERE_LEN);
            else
                pz_case_where(cs, "design.frequencies", pw, DSN_WHERE_LEN);
            fwp[i] = pw;
        }
        pz_case_where(cs, "design.T", twhere, sizeof(twhere));
        o.freq_where = fwp;
        o.T_where = twhere;
    }
    if (pz_case_node(cs, "design.multiplicity") != NULL) {
        TRY(pz_case_reals(c, cs, "design.multiplicity", &multd, &nmult));
        pz_case_where(cs, "design.multiplicity", where, sizeof(where));
        if (nmult != nfreq) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: design.multiplicity has %d "
                          "values for %d design.frequencies", where, nmult,
                          nfreq);
            goto done;
        }
        mult = (int *)pz_malloc(c, (size_t)nmult, sizeof(int));
        if (mult == NULL) { st = PZ_ERR_NOMEM; goto done; }
        for (i = 0; i < nmult; i++) {
            if (multd[i] != floor(multd[i])) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: design.multiplicity[%d] "
                              "= %g is not an integer", where, i, multd[i]);
                goto done;
            }
            mult[i] = (int)multd[i];
        }
        o.mult = mult;
    }
    TRY(pz_case_string(c, cs, "design.internal_model", &form));
    pz_case_where(cs, "design.internal_model", where, sizeof(where));
    if (strcmp(form, "rotation") == 0) o.form = DSN_IM_ROTATION;
    else if (strcmp(form, "companion") == 0) o.form = DSN_IM_COMPANION;
    else {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: design.internal_model = %s: use "
                      "rotation or companion", where, form);
        goto done;
    }
    TRY(pz_case_string(c, cs, "design.solver", &solver));
    pz_case_where(cs, "design.solver", where, sizeof(where));
    if (strcmp(solver, "qz") == 0) o.solver = DSN_DARE_QZ;
    else if (strcmp(solver, "sda") == 0) o.solver = DSN_DARE_SDA;
    else {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: design.solver = %s: use qz or "
                      "sda", where, solver);
        goto done;
    }
    TRY(pz_case_real(c, cs, "design.eig_tolerance", &o.im_rtol));
    TRY(pz_case_bool(c, cs, "design.plots", &plots));
    TRY(pz_case_string(c, cs, "design.truth_check", &tmode));
    pz_case_where(cs, "design.truth_check", where, sizeof(where));
    if (strcmp(tmode, "error") != 0 && strcmp(tmode, "warn") != 0
        && strcmp(tmode, "off") != 0) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: design.truth_check = %s: use "
                      "error, warn or off", where, tmode);
        goto done;
    }
    TRY(read_weight(c, cs, "design.Q", "identity", &o.Q, &qv, qtext,
                    sizeof(qtext)));
    TRY(read_weight(c, cs, "design.R", "10", &o.R, &rv, rtext,
                    sizeof(rtext)));
    TRY(read_weight(c, cs, "design.Qw", "1.0", &o.Qw, &qwv, qwtext,
                    sizeof(qwtext)));
    TRY(read_weight(c, cs, "design.Rv", "1.0e-6", &o.Rv, &rvv, rvtext,
                    sizeof(rvtext)));
    /* reduce/ */
    TRY(pz_stage_open(c, outdir, "reduce", &in));
    TRY(read_mat(c, in, "A.mtx", 0, &A));
    TRY(read_mat(c, in, "B.mtx", 0, &B));
    TRY(read_mat(c, in, "E.mtx", 0, &E));
    TRY(read_mat(c, in, "C.mtx", 0, &C));
    TRY(read_mat(c, in, "D.mtx", 1, &D));
    TRY(read_mat(c, in, "F.mtx", 1, &F));
    TRY(read_channels(c, in, "inputs", 'u', B->n, &ins));
    TRY(read_channels(c, in, "outputs", 'y', C->m, &outs));
    memset(&m, 0, sizeof(m));
    m.A = A; m.B = B; m.E = E; m.C = C; m.D = D; m.F = F;
    m.nu = B->n;
    m.ny = C->m;
    m.input_names = (const char *const *)ins.name;
    m.output_names = (const char *const *)outs.name;
    m.where = in->dir;
    rst = dsn_design_run(c, &m, &o, &d);
    if (rst < 0) { st = rst; goto done; }
    /* spillover: the controller against reduce/truth/ */
    st = dsn_stage_truth(c, in, tmode, d, acts, sens, &tr);
    if (st < 0) goto done;
    if (st == PZ_WARNING) rst = PZ_WARNING;
    st = PZ_OK;
    /* artifacts */
    TRY(pz_stage_write_dense(c, w, "Phi.mtx", d->Phi, d->held_input
                  ? "[Phi 0; 0 0], Phi = e^{AT} (2.2), state [x; u[k-1]]"
                  : "Phi = e^{AT} (2.2)"));
    TRY(pz_stage_write_dense(c, w, "Gamma.mtx", d->Gamma, d->held_input
                  ? "[Gamma; I], Gamma = int_0^T e^{At} dt B, chosen "
                    "actuators (2.2), state [x; u[k-1]]"
                  : "Gamma = int_0^T e^{At} dt B, chosen actuators (2.2)"));
    TRY(pz_stage_write_dense(c, w, "Eps.mtx", d->Eps, "Eps = int_0^T e^{At} dt E (2.2)"));
    TRY(pz_stage_write_dense(c, w, "Cy.mtx", d->Cy,
                  d->held_input
                      ? "measurement matrix of the design plant: [C D] of "
                        "the chosen sensors and actuators (state [x; u[k-1]])"
                      : "measurement matrix of the design plant: the chosen "
                        "sensor rows of C"));
    TRY(pz_stage_write_dense(c, w, "Phi_a.mtx", d->im->Phi_a,
                  o.form == DSN_IM_ROTATION
                      ? "internal model: rotation blocks, output-major"
                      : "internal model: companion form (2.4), per output "
                        "(2.5)"));
    TRY(pz_stage_write_dense(c, w, "Gamma_a.mtx", d->im->Gamma_a,
                  "internal-model input matrix (driven by the measured y)"));
    TRY(pz_stage_write_dense(c, w, "Phi_d.mtx", d->Phi_d, "design model (2.7)"));
    TRY(pz_stage_write_dense(c, w, "Gamma_d.mtx", d->Gamma_d, "design model (2.7)"));
    TRY(pz_stage_write_dense(c, w, "L.mtx", d->L,
                  "LQ gain (2.9), u = -L xd; L1 = first nx_plant columns"));
    TRY(pz_stage_write_dense(c, w, "Lest.mtx", d->Lest,
                  "steady-state CURRENT estimator gain (2.10)-(2.11)"));
    TRY(pz_stage_write_dense(c, w, "Ac.mtx", d->ctrl->Ac, "controller: s[k+1] = Ac s + "
                  "Bc y + Bcu (u_app - u)"));
    TRY(pz_stage_write_dense(c, w, "Bc.mtx", d->ctrl->Bc, "controller input matrix"));
    TRY(pz_stage_write_dense(c, w, "Cc.mtx", d->ctrl->Cc, "controller: u = Cc s + Dc y"));
    TRY(pz_stage_write_dense(c, w, "Dc.mtx", d->ctrl->Dc, "controller feedthrough"));
    TRY(pz_stage_write_dense(c, w, "Bcu.mtx", d->ctrl->Bcu,
                  "how the applied u enters the controller state"));
    TRY(pz_stage_write_dense(c, w, "P.mtx", d->P, "LQ Riccati solution (2.8)"));
    TRY(pz_stage_write_dense(c, w, "M.mtx", d->M,
                  "Kalman a-priori covariance, fixed point of (2.12)"));
    if (d->an != NULL) {
        TRY(dsn_analysis_yaml(c, d->an, &an));
        TRY(truth_node(c, an, "truth", tmode, &tr));
        TRY(write_yaml(c, w, "analysis.yaml", an,
                       "# design: closed-loop analysis (docs/design.md)\n"));
        if (plots) {
            st = write_plots(c, w, d);
            if (st < 0) goto done;
            if (st == PZ_WARNING) rst = PZ_WARNING;
            st = PZ_OK;
        }
    }
    /* manifest data */
    man = pz_stage_manifest(w);
    TRY(pz_ymap_set_real(c, man, "data.T", o.T));
    TRY(pz_ymap_set_reals(c, man, "data.frequencies", freqs, nfreq));
    if (mult != NULL) TRY(pz_ymap_set_reals(c, man, "data.multiplicity",
                                            multd, nmult));
    TRY(pz_ymap_set_str(c, man, "data.internal_model", form));
    TRY(seq_of_strings(c, man, "data.actuators", acts, o.nact));
    TRY(seq_of_strings(c, man, "data.sensors", sens, o.nsens));
    for (i = 0; i < d->ny; i++) {
        char k[64];
        snprintf(k, sizeof(k), "data.inputs.y%d", i + 1);
        TRY(pz_ymap_set_str(c, man, k, outs.label[d->iy[i]]));
    }
    for (i = 0; i < d->nu; i++) {
        char k[64];
        snprintf(k, sizeof(k), "data.outputs.u%d", i + 1);
        TRY(pz_ymap_set_str(c, man, k, ins.label[d->iu[i]]));
    }
    TRY(pz_ymap_set_int(c, man, "data.nx_plant", d->n));
    TRY(pz_ymap_set_int(c, man, "data.nx_ctrl", d->ctrl->Ac->n));
    if (d->held_input) {
        /* D != 0: the estimator's plant state is [x; u[k-1]] */
        double hs[2];
        hs[0] = d->n_model;
        hs[1] = d->n;
        TRY(pz_ymap_set_at(c, man, "data.feedthrough.held_input",
                           pz_ynode_new_plain(c, "true")));
        TRY(pz_ymap_set_int(c, man, "data.feedthrough.nx_model",
                            d->n_model));
        TRY(pz_ymap_set_reals(c, man, "data.feedthrough.held_input_states",
                              hs, 2));
    }
    {
        double p1[2], p2[2];
        p1[0] = 0; p1[1] = d->n;
        p2[0] = d->n; p2[1] = d->ctrl->Ac->n;
        TRY(pz_ymap_set_reals(c, man, "data.partition.estimator", p1, 2));
        TRY(pz_ymap_set_reals(c, man, "data.partition.internal_model", p2, 2));
    }
    tones = pz_ynode_new_seq(c);
    if (tones == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (i = 0; i < d->im->nblocks; i++) {
        const dsn_im_block *b = &d->im->blocks[i];
        double *sv = NULL;
        x = pz_ynode_new_map(c);
        if (x == NULL) { st = PZ_ERR_NOMEM; goto done; }
        TRY(pz_ymap_set_real(c, x, "freq_hz", b->freq_hz));
        TRY(pz_ymap_set_real(c, x, "theta", b->theta));
        TRY(pz_ymap_set_int(c, x, "output", b->output + 1));
        sv = (double *)pz_malloc(c, (size_t)b->nstates, sizeof(double));
        if (sv == NULL) { st = PZ_ERR_NOMEM; goto done; }
        for (q = 0; q < b->nstates; q++) sv[q] = d->n + b->state0 + q;
        st = pz_ymap_set_reals(c, x, "states", sv, b->nstates);
        pz_free(c, sv);
        if (st != PZ_OK) goto done;
        if (d->im->mult[b->tone] > 1)
            TRY(pz_ymap_set_int(c, x, "section", b->section + 1));
        st = pz_yseq_push(c, tones, x);
        x = NULL;
        if (st != PZ_OK) goto done;
    }
    TRY(pz_ymap_set_at(c, man, "data.tones", tones));
    tones = NULL;
    TRY(set_weight(c, man, "data.lq.Q", &o.Q, qtext));
    TRY(set_weight(c, man, "data.lq.R", &o.R, rtext));
    TRY(dare_node(c, man, "data.lq", &d->lq));
    TRY(set_weight(c, man, "data.kalman.Qw", &o.Qw, qwtext));
    TRY(set_weight(c, man, "data.kalman.Rv", &o.Rv, rvtext));
    TRY(pz_ymap_set_str(c, man, "data.kalman.form", "current"));
    TRY(dare_node(c, man, "data.kalman", &d->kf));
    if (d->an != NULL) {
        TRY(pz_ymap_set_real(c, man, "data.closed_loop.spectral_radius",
                             d->an->rho_closed));
        TRY(pz_ymap_set_real(c, man, "data.closed_loop.attenuation_max_ratio",
                             d->an->max_ratio));
    }
    TRY(truth_node(c, man, "data.truth", tmode, &tr));
    st = rst;   /* PZ_OK or PZ_WARNING */
done:
    pz_ynode_free(c, an);
    pz_ynode_free(c, tones);
    pz_ynode_free(c, x);
    dsn_design_free(c, &d);
    pz_stage_in_free(c, &in);
    pz_mat_free(c, &A); pz_mat_free(c, &B); pz_mat_free(c, &E);
    pz_mat_free(c, &C); pz_mat_free(c, &D); pz_mat_free(c, &F);
    chan_free(c, &ins);
    chan_free(c, &outs);
    pz_free(c, acts); pz_free(c, sens); pz_free(c, freqs); pz_free(c, multd);
    pz_free(c, fwhere); pz_free(c, fwp);
    pz_free(c, mult); pz_free(c, qv); pz_free(c, rv); pz_free(c, qwv);
    pz_free(c, rvv);
    return st;
}

const pz_stage_def dsn_stage = {
    "design",
    "discrete LQ controller with internal model and Kalman estimator",
    "Reads OUTDIR/reduce/ and the case's design section; writes\n"
    "OUTDIR/design/: Phi Gamma Eps Cy Phi_a Gamma_a Phi_d Gamma_d L Lest\n"
    "Ac Bc Cc Dc Bcu P M .mtx and analysis.yaml (paper eq. 2.1-2.12).\n"
    "Keys: design.T, actuators, sensors, frequencies, multiplicity,\n"
    "internal_model (rotation|companion), Q, R, Qw, Rv, solver (qz|sda),\n"
    "eig_tolerance, plots, truth_check (error|warn|off).  See\n"
    "docs/design.md.",
    1,
    dsn_sections,
    dsn_upstream,
    dsn_keys,
    (int)(sizeof(dsn_keys) / sizeof(dsn_keys[0])),
    NULL,
    dsn_stage_run,
};
