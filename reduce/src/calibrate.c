/* calibrate.c: `piezoshell calibrate CASE.yaml` -- least-squares fit of
 * case values to target natural frequencies (reduce/calibrate.h).
 *
 * Method.  Residuals r_i(p) = (f_{m_i}(p) - t_i) / t_i, i = 1..n (relative
 * frequency errors), plus, with a band edge F, r_{n+1} = max(0, (F -
 * f_{n+1}) / F).  Parameters in scaled coordinates u in [0, 1]^np
 * (linear: u = (p - min) / (max - min); log: u = log(p/min) / log(max/min)).
 * Levenberg-Marquardt with Marquardt's scaling:
 *   (J'J + lambda (diag(J'J) + eps I)) d = -J' r,  u+ = clip(u + d, 0, 1),
 * accepted when 1/2 |r(u+)|^2 < 1/2 |r(u)|^2 (lambda /= 3), else lambda
 * *= 4 and the step is solved again; J by forward differences of step h_j
 * in u (backward at the upper bound).  The geometry parameters' columns
 * are evaluated last, so that the other columns reuse the base mesh (a
 * two-entry mesh cache keyed by the canonical geometry section).
 * Stops: max |r_i| < tol (converged), max_iter steps, lambda > 1e10 or a
 * scaled step below 1e-10 (no further progress: a least-squares minimum
 * that is not an exact match).
 *
 * Each evaluation: pz_case_load(file, the run's overrides + "key=value" of
 * every parameter), pz_case_check with the run's registry, fe in memory
 * (fe_case_model_read, fe_case_mesh or the cache, fe_assemble), then
 * rd_modes_compute for the lowest max(m_i) (+1 with a band edge) modes.
 * Warnings of these repeated checks are not accumulated (the context's
 * warnings are restored after each evaluation).
 *
 * Failure modes: the input faults of rd_cal_problem_read; errors of fe and
 * reduce at the start point or in a Jacobian column are returned as they
 * are; a trial step whose evaluation fails is rejected (logged at level 2).
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <lapacke.h>

#include "core/case.h"
#include "core/hash.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "fe/mesh.h"
#include "fe/model.h"
#include "fe/stage.h"
#include "reduce/calibrate.h"
#include "reduce/modes.h"

/* ---- keys ------------------------------------------------------------ */

const pz_keydef rd_calibrate_keys[] = {
    {"calibrate", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0,
     "fit case values to measured natural frequencies (piezoshell "
     "calibrate; docs/calibrate.md)"},
    {"calibrate.parameters", PZ_KEY_LIST, "", NULL, 0, 0, 0, 1,
     "the values fitted: a list of {key, min, max, scale, step}"},
    {"calibrate.parameters.[]", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0,
     "one fitted value"},
    {"calibrate.parameters.[].key", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1,
     "dotted case path of a number (materials.gfrp.E, "
     "sections.wall.layers.0.thickness, supports.bolts.spring.2, "
     "geometry.mount_pos)"},
    {"calibrate.parameters.[].min", PZ_KEY_REAL, "", NULL, -HUGE_VAL,
     HUGE_VAL, 0, 1, "lower bound (in the key's unit)"},
    {"calibrate.parameters.[].max", PZ_KEY_REAL, "", NULL, -HUGE_VAL,
     HUGE_VAL, 0, 1, "upper bound (in the key's unit), > min"},
    {"calibrate.parameters.[].scale", PZ_KEY_STRING, "", "linear", 0, 0, 0,
     0, "linear or log (log needs min > 0): the coordinate the fit uses"},
    {"calibrate.parameters.[].step", PZ_KEY_REAL, "", NULL, 0, 0.5, 1, 0,
     "finite-difference step as a fraction of the scaled range (default "
     "1e-3; 0.02 for geometry numbers, whose re-meshing is noisy)"},
    {"calibrate.targets", PZ_KEY_REALS, "Hz", NULL, 0, HUGE_VAL, 1, 1,
     "target natural frequencies"},
    {"calibrate.modes", PZ_KEY_REALS, "", NULL, 1, 1e6, 0, 0,
     "mode numbers (1-based, ascending) matched to the targets; default "
     "1..n"},
    {"calibrate.exclude_below", PZ_KEY_REAL, "Hz", NULL, 0, HUGE_VAL, 1, 0,
     "band edge: no mode but the matched ones below it (a penalty in the "
     "fit; the final count is reported)"},
    {"calibrate.max_iter", PZ_KEY_INT, "", "30", 1, 1000, 0, 0,
     "Levenberg-Marquardt iterations"},
    {"calibrate.tol", PZ_KEY_REAL, "", "1e-6", 0, 0.5, 1, 0,
     "converged when every relative frequency error is below tol"},
};
const int rd_calibrate_nkeys =
    (int)(sizeof(rd_calibrate_keys) / sizeof(rd_calibrate_keys[0]));

#define CAL_ERR(c, ...) PZ_ERROR((c), PZ_ERR_INPUT, __VA_ARGS__)
enum { CAL_WHERE_LEN = 512 };  /* "file:line:col" buffers */

/* ---- the problem ----------------------------------------------------- */

void rd_cal_problem_free(pz_ctx *c, rd_cal_problem **pb)
{
    rd_cal_problem *p;
    int j;
    if (pb == NULL || *pb == NULL) return;
    p = *pb;
    for (j = 0; p->p != NULL && j < p->np; j++) pz_free(c, p->p[j].key);
    pz_free(c, p->p);
    pz_free(c, p->target);
    pz_free(c, p->mode);
    pz_free(c, p);
    *pb = NULL;
}

int rd_cal_problem_read(pz_ctx *c, const pz_case *cs, rd_cal_problem **out)
{
    rd_cal_problem *pb = NULL;
    const pz_ynode *sec = pz_case_node(cs, "calibrate"), *lst, *n;
    double *md = NULL;
    char path[256], w[CAL_WHERE_LEN];
    int st = PZ_OK, j, k, nm = 0;
    long li;
    *out = NULL;
    if (sec == NULL)
        return CAL_ERR(c, "%s: no calibrate section: declare "
                       "calibrate.parameters and calibrate.targets "
                       "(docs/calibrate.md)",
                       cs->path);
    lst = pz_case_node(cs, "calibrate.parameters");
    if (lst == NULL || lst->kind != PZ_Y_SEQ || lst->n == 0)
        return CAL_ERR(c, "%s: calibrate.parameters names no parameter",
                       pz_case_where(cs, "calibrate", w, sizeof w));
    pb = (rd_cal_problem *)pz_calloc(c, 1, sizeof *pb);
    if (pb == NULL) return PZ_ERR_NOMEM;
    pb->p = (rd_cal_param *)pz_calloc(c, (size_t)lst->n, sizeof *pb->p);
    if (pb->p == NULL) { st = PZ_ERR_NOMEM; goto done; }
    pb->np = lst->n;
    for (j = 0; j < pb->np; j++) {
        rd_cal_param *q = &pb->p[j];
        const char *key, *scale;
        snprintf(path, sizeof path, "calibrate.parameters.%d.key", j);
        if ((st = pz_case_string(c, cs, path, &key)) != PZ_OK) goto done;
        q->key = pz_strdup(c, key);
        if (q->key == NULL) { st = PZ_ERR_NOMEM; goto done; }
        n = pz_case_node(cs, key);
        if (strncmp(key, "calibrate", 9) == 0 || n == NULL ||
            n->kind != PZ_Y_SCALAR) {
            st = CAL_ERR(c, "%s: calibrate.parameters.%d.key = %s: unknown "
                         "parameter key: the case has no number there "
                         "(write the value in the case first)",
                         pz_case_where(cs, path, w, sizeof w), j, key);
            goto done;
        }
        if (pz_ynode_real(c, cs->doc, n, key, &q->start) != PZ_OK) {
            pz_ctx_clear(c);
            st = CAL_ERR(c, "%s: calibrate.parameters.%d.key = %s: unknown "
                         "parameter key: '%s' is not a number (%s)",
                         pz_case_where(cs, path, w, sizeof w), j, key,
                         n->str ? n->str : "",
                         pz_ynode_where(cs->doc, n, path, sizeof path));
            goto done;
        }
        for (k = 0; k < j; k++)
            if (strcmp(pb->p[k].key, key) == 0) {
                st = CAL_ERR(c, "%s: calibrate.parameters.%d.key = %s: the "
                             "parameter is already number %d",
                             pz_case_where(cs, path, w, sizeof w), j, key, k);
                goto done;
            }
        q->geometry = strncmp(key, "geometry.", 9) == 0;
        snprintf(path, sizeof path, "calibrate.parameters.%d.min", j);
        if ((st = pz_case_real(c, cs, path, &q->min)) != PZ_OK) goto done;
        snprintf(path, sizeof path, "calibrate.parameters.%d.max", j);
        if ((st = pz_case_real(c, cs, path, &q->max)) != PZ_OK) goto done;
        if (!(q->min < q->max)) {
            st = CAL_ERR(c, "%s: calibrate.parameters.%d (%s): min = %g >= "
                         "max = %g: the bounds must have min < max",
                         pz_case_where(cs, path, w, sizeof w), j, key, q->min,
                         q->max);
            goto done;
        }
        snprintf(path, sizeof path, "calibrate.parameters.%d.scale", j);
        if ((st = pz_case_string(c, cs, path, &scale)) != PZ_OK) goto done;
        if (strcmp(scale, "log") == 0) {
            q->scale = RD_CAL_LOG;
        } else if (strcmp(scale, "linear") == 0) {
            q->scale = RD_CAL_LINEAR;
        } else {
            st = CAL_ERR(c, "%s: calibrate.parameters.%d.scale = %s: must be "
                         "linear or log",
                         pz_case_where(cs, path, w, sizeof w), j, scale);
            goto done;
        }
        if (q->scale == RD_CAL_LOG && !(q->min > 0)) {
            st = CAL_ERR(c, "%s: calibrate.parameters.%d (%s): scale log "
                         "needs min > 0 (min = %g)",
                         pz_case_where(cs, path, w, sizeof w), j, key,
                         q->min);
            goto done;
        }
        if (q->start < q->min || q->start > q->max) {
            st = CAL_ERR(c, "%s: calibrate.parameters.%d (%s): the start "
                         "value %g is outside [min, max] = [%g, %g]",
                         pz_case_where(cs, key, w, sizeof w), j, key,
                         q->start, q->min, q->max);
            goto done;
        }
        snprintf(path, sizeof path, "calibrate.parameters.%d.step", j);
        q->step = q->geometry ? 0.02 : 1e-3;
        if (pz_case_node(cs, path) != NULL &&
            (st = pz_case_real(c, cs, path, &q->step)) != PZ_OK)
            goto done;
    }
    if ((st = pz_case_reals(c, cs, "calibrate.targets", &pb->target,
                            &pb->nt)) != PZ_OK)
        goto done;
    if (pb->nt == 0) {
        st = CAL_ERR(c, "%s: calibrate.targets is empty",
                     pz_case_where(cs, "calibrate.targets", w, sizeof w));
        goto done;
    }
    pb->mode = (int *)pz_calloc(c, (size_t)pb->nt, sizeof(int));
    if (pb->mode == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (k = 0; k < pb->nt; k++) pb->mode[k] = k + 1;
    if (pz_case_node(cs, "calibrate.modes") != NULL) {
        if ((st = pz_case_reals(c, cs, "calibrate.modes", &md, &nm)) != 0)
            goto done;
        pz_case_where(cs, "calibrate.modes", w, sizeof w);
        if (nm != pb->nt) {
            st = CAL_ERR(c, "%s: calibrate.modes has %d entries and "
                         "calibrate.targets %d: count mismatch (one mode "
                         "number per target)", w, nm, pb->nt);
            goto done;
        }
        for (k = 0; k < nm; k++) {
            if (md[k] != floor(md[k]) || (k > 0 && md[k] <= md[k - 1])) {
                st = CAL_ERR(c, "%s: calibrate.modes[%d] = %g: mode numbers "
                             "are integers in ascending order", w, k, md[k]);
                goto done;
            }
            pb->mode[k] = (int)md[k];
        }
    }
    if ((st = pz_case_int(c, cs, "calibrate.max_iter", &li)) != PZ_OK)
        goto done;
    pb->max_iter = (int)li;
    if ((st = pz_case_real(c, cs, "calibrate.tol", &pb->tol)) != PZ_OK)
        goto done;
    if (pz_case_node(cs, "calibrate.exclude_below") != NULL) {
        if ((st = pz_case_real(c, cs, "calibrate.exclude_below",
                               &pb->exclude_below)) != PZ_OK)
            goto done;
        pz_case_where(cs, "calibrate.exclude_below", w, sizeof w);
        for (k = 0; k < pb->nt; k++) {
            if (pb->target[k] >= pb->exclude_below) {
                st = CAL_ERR(c, "%s: calibrate.exclude_below = %g Hz: target "
                             "%d (%g Hz) is not below it: no target in band "
                             "(the band must hold every target)", w,
                             pb->exclude_below, k + 1, pb->target[k]);
                goto done;
            }
            if (pb->mode[k] != k + 1) {
                st = CAL_ERR(c, "%s: calibrate.exclude_below: the band below "
                             "it must hold exactly the matched modes, so "
                             "calibrate.modes must be 1..%d (mode %d is "
                             "matched to target %d)", w, pb->nt, pb->mode[k],
                             k + 1);
                goto done;
            }
        }
    }
done:
    pz_free(c, md);
    if (st != PZ_OK) rd_cal_problem_free(c, &pb);
    *out = pb;
    return st;
}

/* ---- one evaluation -------------------------------------------------- */

typedef struct cal_mesh {
    char *key;               /* canonical geometry section + mesh path      */
    fe_mesh *mesh;
    unsigned long used;      /* LRU stamp                                   */
} cal_mesh;

typedef struct cal_eval {
    pz_ctx *c;
    const pz_case *cs;       /* the run's case (file + overrides)           */
    const char *workdir;
    cal_mesh cache[2];
    unsigned long clock;
    int evaluations, remeshes;
} cal_eval;

static void cal_eval_clear(cal_eval *ev)
{
    int k;
    for (k = 0; k < 2; k++) {
        pz_free(ev->c, ev->cache[k].key);
        fe_mesh_free(ev->c, &ev->cache[k].mesh);
        ev->cache[k].key = NULL;
    }
}

/* v as the shortest of %.15g %.16g %.17g that reads back exactly. */
static const char *cal_num(double v, char *buf, size_t size)
{
    int p;
    for (p = 15; p <= 17; p++) {
        snprintf(buf, size, "%.*g", p, v);
        if (strtod(buf, NULL) == v) break;
    }
    return buf;
}

/* "key=value" with the value written so that it reads back exactly. */
static char *cal_override(pz_ctx *c, const char *key, double v)
{
    char buf[64];
    return pz_asprintf(c, "%s=%s", key, cal_num(v, buf, sizeof buf));
}

/* The case with the values applied; *out checked (pz_case_free it). */
static int cal_case(cal_eval *ev, int np, const char *const *key,
                    const double *val, pz_case **out)
{
    pz_ctx *c = ev->c;
    const pz_case *cs = ev->cs;
    int n = cs->noverrides + np, k, st;
    char **ov = (char **)pz_calloc(c, (size_t)n + 1, sizeof(char *));
    *out = NULL;
    if (ov == NULL) return PZ_ERR_NOMEM;
    for (k = 0; k < cs->noverrides; k++) ov[k] = cs->overrides[k];
    for (k = 0; k < np; k++) {
        ov[cs->noverrides + k] = cal_override(c, key[k], val[k]);
        if (ov[cs->noverrides + k] == NULL) {
            st = PZ_ERR_NOMEM;
            goto done;
        }
    }
    st = pz_case_load(c, cs->path, (const char *const *)ov, n, out);
    if (st == PZ_OK) {
        st = pz_case_check(c, *out, cs->reg);
        if (st > 0) st = PZ_OK;
    }
    if (st != PZ_OK) pz_case_free(c, out);
done:
    for (k = cs->noverrides; k < n; k++) pz_free(c, ov[k]);
    pz_free(c, ov);
    return st;
}

/* The mesh for case s: from the cache, or meshed now. */
static int cal_mesh_get(cal_eval *ev, const pz_case *s,
                        const fe_case_model *cm, const fe_mesh **mesh)
{
    pz_ctx *c = ev->c;
    const pz_ynode *geo = pz_case_node(s, "geometry");
    char *canon = NULL, *key;
    int st = PZ_OK, k, victim;
    *mesh = NULL;
    if (geo != NULL && (st = pz_yaml_canonical(c, geo, &canon, NULL)) != 0)
        return st;
    key = pz_asprintf(c, "%s|%s", cm->mesh_path, canon ? canon : "");
    pz_free(c, canon);
    if (key == NULL) return PZ_ERR_NOMEM;
    for (k = 0; k < 2; k++)
        if (ev->cache[k].key != NULL && strcmp(ev->cache[k].key, key) == 0) {
            ev->cache[k].used = ++ev->clock;
            *mesh = ev->cache[k].mesh;
            pz_free(c, key);
            return PZ_OK;
        }
    victim = ev->cache[0].used <= ev->cache[1].used ? 0 : 1;
    pz_free(c, ev->cache[victim].key);
    ev->cache[victim].key = NULL;
    fe_mesh_free(c, &ev->cache[victim].mesh);
    st = fe_case_mesh(c, s, cm, ev->workdir, &ev->cache[victim].mesh);
    if (st != PZ_OK) {
        pz_free(c, key);
        return st;
    }
    ev->remeshes++;
    ev->cache[victim].key = key;
    ev->cache[victim].used = ++ev->clock;
    *mesh = ev->cache[victim].mesh;
    return PZ_OK;
}

/* The lowest nf frequencies [Hz] with the values applied. */
static int cal_freqs(cal_eval *ev, int np, const char *const *key,
                     const double *val, int nf, double *freq)
{
    pz_ctx *c = ev->c;
    pz_case *s = NULL;
    fe_case_model *cm = NULL;
    const fe_mesh *mesh = NULL;
    fe_system *S = NULL;
    rd_modes *md = NULL;
    rd_modes_opts o;
    double sigma = 0, tol = 1e-6;
    char saved[PZ_WARN_LEN];
    int saved_status = c->status, st, k;
    memcpy(saved, c->warnings, sizeof saved);
    st = cal_case(ev, np, key, val, &s);
    if (!st) st = fe_case_model_read(c, s, &cm);
    if (!st) st = cal_mesh_get(ev, s, cm, &mesh);
    if (!st) st = fe_assemble(c, mesh, &cm->model, &S);
    if (!st) st = pz_case_real(c, s, "reduce.sigma", &sigma);
    if (!st) st = pz_case_real(c, s, "reduce.tol", &tol);
    if (st) goto done;
    rd_modes_opts_init(&o);
    o.select = RD_SELECT_COUNT;
    o.count = nf;
    o.sigma = sigma;
    o.tol = tol;
    o.free = cm->free;
    st = rd_modes_compute(c, S->K, S->M, &o, &md);
    if (st < 0) goto done;
    st = PZ_OK;
    if (md->r < nf) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "the eigen-solve gave %d modes of "
                      "the %d asked", md->r, nf);
        goto done;
    }
    for (k = 0; k < nf; k++) freq[k] = md->freq_hz[k];
    ev->evaluations++;
done:
    if (st >= 0) {                       /* do not pile up repeated warnings */
        memcpy(c->warnings, saved, sizeof saved);
        c->status = saved_status;
    }
    rd_modes_free(c, &md);
    fe_system_free(c, &S);
    fe_case_model_free(c, &cm);
    pz_case_free(c, &s);
    return st;
}

/* Modes below edge_hz for the values (inertia of K - (2 pi F)^2 M). */
static int cal_count(cal_eval *ev, int np, const char *const *key,
                     const double *val, double edge_hz, long *count)
{
    pz_ctx *c = ev->c;
    pz_case *s = NULL;
    fe_case_model *cm = NULL;
    const fe_mesh *mesh = NULL;
    fe_system *S = NULL;
    char saved[PZ_WARN_LEN];
    int saved_status = c->status, st;
    memcpy(saved, c->warnings, sizeof saved);
    st = cal_case(ev, np, key, val, &s);
    if (!st) st = fe_case_model_read(c, s, &cm);
    if (!st) st = cal_mesh_get(ev, s, cm, &mesh);
    if (!st) st = fe_assemble(c, mesh, &cm->model, &S);
    if (!st)
        st = rd_modes_count_below(c, S->K, S->M,
                                  pow(2 * M_PI * edge_hz, 2), count);
    if (st >= 0) {
        memcpy(c->warnings, saved, sizeof saved);
        c->status = saved_status;
    }
    fe_system_free(c, &S);
    fe_case_model_free(c, &cm);
    pz_case_free(c, &s);
    return st;
}

int rd_calibrate_frequencies(pz_ctx *c, const pz_case *cs, int np,
                             const char *const *key, const double *value,
                             int nf, const char *workdir, double *freq)
{
    cal_eval ev;
    int st;
    if (cs == NULL || np < 0 || (np > 0 && (!key || !value)) || nf < 1 ||
        workdir == NULL || freq == NULL)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "bad arguments");
    memset(&ev, 0, sizeof ev);
    ev.c = c;
    ev.cs = cs;
    ev.workdir = workdir;
    st = cal_freqs(&ev, np, key, value, nf, freq);
    cal_eval_clear(&ev);
    return st;
}

/* ---- the fit --------------------------------------------------------- */

static double cal_to_p(const rd_cal_param *q, double u)
{
    if (u < 0) u = 0;
    if (u > 1) u = 1;
    if (q->scale == RD_CAL_LOG) {
        double v = q->min * exp(u * log(q->max / q->min));
        return v < q->min ? q->min : (v > q->max ? q->max : v);
    }
    return q->min + u * (q->max - q->min);
}

static double cal_to_u(const rd_cal_param *q, double p)
{
    if (q->scale == RD_CAL_LOG) return log(p / q->min) / log(q->max / q->min);
    return (p - q->min) / (q->max - q->min);
}

typedef struct cal_fit {
    cal_eval ev;
    const rd_cal_problem *pb;
    const char **key;        /* np parameter keys                          */
    double *pv;              /* np parameter values (work)                 */
    int nf;                  /* modes computed per evaluation              */
    int nr;                  /* residuals: nt (+1 with a band edge)        */
    double *f;               /* nf frequencies (work)                      */
} cal_fit;

/* r(u) (nr), and the matched frequencies (nt) and next mode when wanted. */
static int cal_resid(cal_fit *F, const double *u, double *r, double *fm,
                     double *next)
{
    const rd_cal_problem *pb = F->pb;
    int j, i, st;
    for (j = 0; j < pb->np; j++) F->pv[j] = cal_to_p(&pb->p[j], u[j]);
    st = cal_freqs(&F->ev, pb->np, F->key, F->pv, F->nf, F->f);
    if (st != PZ_OK) return st;
    for (i = 0; i < pb->nt; i++) {
        double fi = F->f[pb->mode[i] - 1];
        r[i] = (fi - pb->target[i]) / pb->target[i];   /* relative error */
        if (fm) fm[i] = fi;
    }
    if (pb->exclude_below > 0) {
        double fn = F->f[pb->nt], e = pb->exclude_below;
        r[pb->nt] = fn < e ? (e - fn) / e : 0.0;       /* band hinge */
    }
    if (next) *next = F->nf > pb->mode[pb->nt - 1] ? F->f[F->nf - 1] : NAN;
    pz_log(F->ev.c, 2, "calibrate: evaluation %d: f1 = %.6g Hz, r1 = %.3e",
           F->ev.evaluations, F->f[0], r[0]);
    return PZ_OK;
}

static double cal_cost(const double *r, int n)
{
    double s = 0;
    int i;
    for (i = 0; i < n; i++) s += r[i] * r[i];
    return 0.5 * s;
}

static double cal_maxabs(const double *r, int n)
{
    double m = 0;
    int i;
    for (i = 0; i < n; i++) m = fabs(r[i]) > m ? fabs(r[i]) : m;
    return m;
}

void rd_cal_result_free(pz_ctx *c, rd_cal_result **res)
{
    rd_cal_result *r;
    if (res == NULL || *res == NULL) return;
    r = *res;
    pz_free(c, r->start);
    pz_free(c, r->value);
    pz_free(c, r->at_bound);
    pz_free(c, r->freq0);
    pz_free(c, r->freq);
    pz_free(c, r->resid);
    pz_free(c, r->spectrum0);
    pz_free(c, r->spectrum);
    pz_free(c, r);
    *res = NULL;
}

static void cal_log_point(pz_ctx *c, const char *what, const cal_fit *F,
                          const double *fm, double cost)
{
    char buf[1024];
    size_t o = 0;
    int j;
    for (j = 0; j < F->pb->np && o < sizeof buf; j++)
        o += (size_t)snprintf(buf + o, sizeof buf - o, "%s%s = %.6g",
                              j ? ", " : "", F->key[j], F->pv[j]);
    for (j = 0; j < F->pb->nt && o < sizeof buf; j++)
        o += (size_t)snprintf(buf + o, sizeof buf - o, "%s%.4f",
                              j ? " " : "; f = [", fm[j]);
    if (o < sizeof buf)
        snprintf(buf + o, sizeof buf - o, "] Hz, cost %.3e", cost);
    pz_log(c, 1, "calibrate: %s: %s", what, buf);
}

int rd_calibrate(pz_ctx *c, const pz_case *cs, const rd_cal_problem *pb,
                 const char *workdir, rd_cal_result **out)
{
    cal_fit F;
    rd_cal_result *R = NULL;
    double *u = NULL, *ut = NULL, *r = NULL, *rt = NULL, *J = NULL;
    double *A = NULL, *g = NULL, *d = NULL, *fm = NULL, *fmt = NULL;
    double lambda = 1e-3, cost, next = NAN, nextt = NAN;
    int np, nr, nt, st = PZ_OK, i, j, k, it, jj, pass;
    *out = NULL;
    if (cs == NULL || pb == NULL || workdir == NULL)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "bad arguments");
    np = pb->np;
    nt = pb->nt;
    memset(&F, 0, sizeof F);
    F.ev.c = c;
    F.ev.cs = cs;
    F.ev.workdir = workdir;
    F.pb = pb;
    F.nr = nr = nt + (pb->exclude_below > 0 ? 1 : 0);
    F.nf = pb->mode[nt - 1] + 1;         /* one more: the next mode */
    F.key = (const char **)pz_calloc(c, (size_t)np, sizeof(char *));
    F.pv = (double *)pz_calloc(c, (size_t)np, sizeof(double));
    F.f = (double *)pz_calloc(c, (size_t)F.nf, sizeof(double));
    u = (double *)pz_calloc(c, (size_t)np, sizeof(double));
    ut = (double *)pz_calloc(c, (size_t)np, sizeof(double));
    r = (double *)pz_calloc(c, (size_t)nr, sizeof(double));
    rt = (double *)pz_calloc(c, (size_t)nr, sizeof(double));
    J = (double *)pz_calloc(c, (size_t)nr * (size_t)np, sizeof(double));
    A = (double *)pz_calloc(c, (size_t)np * (size_t)np, sizeof(double));
    g = (double *)pz_calloc(c, (size_t)np, sizeof(double));
    d = (double *)pz_calloc(c, (size_t)np, sizeof(double));
    fm = (double *)pz_calloc(c, (size_t)nt, sizeof(double));
    fmt = (double *)pz_calloc(c, (size_t)nt, sizeof(double));
    R = (rd_cal_result *)pz_calloc(c, 1, sizeof *R);
    if (!F.key || !F.pv || !F.f || !u || !ut || !r || !rt || !J || !A ||
        !g || !d || !fm || !fmt || !R) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    R->np = np;
    R->nt = nt;
    R->start = (double *)pz_calloc(c, (size_t)np, sizeof(double));
    R->value = (double *)pz_calloc(c, (size_t)np, sizeof(double));
    R->at_bound = (int *)pz_calloc(c, (size_t)np, sizeof(int));
    R->freq0 = (double *)pz_calloc(c, (size_t)nt, sizeof(double));
    R->freq = (double *)pz_calloc(c, (size_t)nt, sizeof(double));
    R->resid = (double *)pz_calloc(c, (size_t)nt, sizeof(double));
    R->nf = F.nf;
    R->spectrum0 = (double *)pz_calloc(c, (size_t)F.nf, sizeof(double));
    R->spectrum = (double *)pz_calloc(c, (size_t)F.nf, sizeof(double));
    if (!R->start || !R->value || !R->at_bound || !R->freq0 || !R->freq ||
        !R->resid || !R->spectrum0 || !R->spectrum) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    R->below0 = R->below = -1;
    for (j = 0; j < np; j++) {
        F.key[j] = pb->p[j].key;
        R->start[j] = pb->p[j].start;
        u[j] = cal_to_u(&pb->p[j], pb->p[j].start);
    }

    /* the start */
    if ((st = cal_resid(&F, u, r, fm, &next)) != PZ_OK) goto done;
    cost = cal_cost(r, nr);
    R->cost0 = cost;
    R->next0 = next;
    memcpy(R->freq0, fm, (size_t)nt * sizeof(double));
    memcpy(R->spectrum0, F.f, (size_t)F.nf * sizeof(double));
    memcpy(R->spectrum, F.f, (size_t)F.nf * sizeof(double));
    cal_log_point(c, "start", &F, fm, cost);
    if (pb->exclude_below > 0) {
        if ((st = cal_count(&F.ev, np, F.key, F.pv, pb->exclude_below,
                            &R->below0)) != PZ_OK)
            goto done;
        if (R->below0 == 0) {
            char w[CAL_WHERE_LEN];
            st = CAL_ERR(c, "%s: calibrate.exclude_below = %g Hz: no mode in "
                         "band at the start values (the lowest mode is %.4g "
                         "Hz): start nearer, or raise the band edge",
                         pz_case_where(cs, "calibrate.exclude_below", w,
                                       sizeof w),
                         pb->exclude_below, F.f[0]);
            goto done;
        }
        if (R->below0 != nt)
            pz_log(c, 1, "calibrate: %ld modes below %g Hz at the start "
                   "(the targets are %d): the band penalty applies",
                   R->below0, pb->exclude_below, nt);
    }

    snprintf(R->reason, sizeof R->reason, "max_iter = %d reached",
             pb->max_iter);
    for (it = 0; it < pb->max_iter; it++) {
        double mx = cal_maxabs(r, nt), dmax;
        int accepted = 0;
        if (mx < pb->tol && (nr == nt || r[nt] == 0.0)) {
            R->converged = 1;
            snprintf(R->reason, sizeof R->reason, "converged: max relative "
                     "error %.3g < tol %.3g", mx, pb->tol);
            break;
        }
        /* Jacobian by forward differences: geometry columns last, so the
         * others reuse the base mesh of the cache */
        for (pass = 0; pass < 2; pass++)
            for (j = 0; j < np; j++) {
                double h = pb->p[j].step;
                if (pb->p[j].geometry != pass) continue;
                memcpy(ut, u, (size_t)np * sizeof(double));
                if (u[j] + h > 1.0) h = -h;            /* at the upper bound */
                ut[j] = u[j] + h;
                if ((st = cal_resid(&F, ut, rt, NULL, NULL)) != PZ_OK)
                    goto done;
                for (i = 0; i < nr; i++)
                    J[i + (size_t)j * nr] = (rt[i] - r[i]) / h;
            }
        /* g = J' r, A = J' J */
        for (j = 0; j < np; j++) {
            g[j] = 0;
            for (i = 0; i < nr; i++) g[j] += J[i + (size_t)j * nr] * r[i];
            for (k = 0; k < np; k++) {
                double s = 0;
                for (i = 0; i < nr; i++)
                    s += J[i + (size_t)j * nr] * J[i + (size_t)k * nr];
                A[j + (size_t)k * np] = s;
            }
        }
        if (cal_maxabs(g, np) < 1e-15) {
            snprintf(R->reason, sizeof R->reason, "gradient zero: a "
                     "least-squares minimum (max relative error %.3g)", mx);
            break;
        }
        while (!accepted) {
            double *M = (double *)pz_malloc(c, (size_t)np * (size_t)np,
                                            sizeof(double));
            lapack_int info;
            if (M == NULL) { st = PZ_ERR_NOMEM; goto done; }
            for (jj = 0; jj < np * np; jj++) M[jj] = A[jj];
            for (j = 0; j < np; j++) {
                M[j + (size_t)j * np] += lambda * (A[j + (size_t)j * np] +
                                                   1e-12);
                d[j] = -g[j];
            }
            info = LAPACKE_dposv(LAPACK_COL_MAJOR, 'L', np, 1, M, np, d, np);
            pz_free(c, M);
            if (info != 0) {
                lambda *= 4;
                if (lambda > 1e10) break;
                continue;
            }
            dmax = 0;
            for (j = 0; j < np; j++) {
                ut[j] = u[j] + d[j];
                ut[j] = ut[j] < 0 ? 0 : (ut[j] > 1 ? 1 : ut[j]);
                dmax = fabs(ut[j] - u[j]) > dmax ? fabs(ut[j] - u[j]) : dmax;
            }
            if (dmax < 1e-10) break;
            st = cal_resid(&F, ut, rt, fmt, &nextt);
            if (st == PZ_ERR_NOMEM) goto done;
            if (st != PZ_OK) {                 /* a failed trial: rejected */
                pz_log(c, 2, "calibrate: trial rejected: %s", c->msg);
                pz_ctx_clear(c);
                st = PZ_OK;
            } else if (cal_cost(rt, nr) < cost) {
                memcpy(u, ut, (size_t)np * sizeof(double));
                memcpy(r, rt, (size_t)nr * sizeof(double));
                memcpy(fm, fmt, (size_t)nt * sizeof(double));
                next = nextt;
                memcpy(R->spectrum, F.f, (size_t)F.nf * sizeof(double));
                cost = cal_cost(r, nr);
                lambda = lambda / 3 < 1e-12 ? 1e-12 : lambda / 3;
                accepted = 1;
                R->iterations++;
                {
                    char what[32];
                    snprintf(what, sizeof what, "iteration %d", it + 1);
                    cal_log_point(c, what, &F, fm, cost);
                }
                break;
            }
            lambda *= 4;
            if (lambda > 1e10) break;
        }
        if (!accepted) {
            snprintf(R->reason, sizeof R->reason, "no further decrease: a "
                     "least-squares minimum (max relative error %.3g)", mx);
            break;
        }
    }
    if (!R->converged && cal_maxabs(r, nt) < pb->tol &&
        (nr == nt || r[nt] == 0.0)) {
        R->converged = 1;
        snprintf(R->reason, sizeof R->reason, "converged: max relative "
                 "error %.3g < tol %.3g", cal_maxabs(r, nt), pb->tol);
    }
    R->cost = cost;
    R->next = next;
    memcpy(R->freq, fm, (size_t)nt * sizeof(double));
    for (i = 0; i < nt; i++) R->resid[i] = r[i];
    for (j = 0; j < np; j++) {
        R->value[j] = cal_to_p(&pb->p[j], u[j]);
        F.pv[j] = R->value[j];
        R->at_bound[j] = u[j] <= 0 ? -1 : (u[j] >= 1 ? 1 : 0);
    }
    if (pb->exclude_below > 0 &&
        (st = cal_count(&F.ev, np, F.key, F.pv, pb->exclude_below,
                        &R->below)) != PZ_OK)
        goto done;
    R->evaluations = F.ev.evaluations;
    R->remeshes = F.ev.remeshes;
    pz_log(c, 1, "calibrate: %s after %d iterations, %d evaluations",
           R->reason, R->iterations, R->evaluations);
    if (pb->exclude_below > 0 && R->below != nt)
        st = PZ_WARN(c, "calibrate: %ld modes below calibrate.exclude_below "
                     "= %g Hz at the fit, not %d: the band requirement is "
                     "not met (fitted.yaml: band_ok: false)", R->below,
                     pb->exclude_below, nt);
    if (!R->converged)
        st = PZ_WARN(c, "calibrate: not converged to tol %g: %s", pb->tol,
                     R->reason);
done:
    cal_eval_clear(&F.ev);
    pz_free(c, F.key);
    pz_free(c, F.pv);
    pz_free(c, F.f);
    pz_free(c, u);
    pz_free(c, ut);
    pz_free(c, r);
    pz_free(c, rt);
    pz_free(c, J);
    pz_free(c, A);
    pz_free(c, g);
    pz_free(c, d);
    pz_free(c, fm);
    pz_free(c, fmt);
    if (st < 0) rd_cal_result_free(c, &R);
    *out = R;
    return st;
}

/* ---- fitted.yaml ----------------------------------------------------- */

static int cal_set_reals(pz_ctx *c, pz_ynode *m, const char *key,
                         const double *v, int n)
{
    return pz_ymap_set_reals(c, m, key, v, n);
}

int rd_cal_result_write(pz_ctx *c, const char *path, const pz_case *cs,
                        const rd_cal_problem *pb, const rd_cal_result *res)
{
    pz_ynode *root = pz_ynode_new_map(c), *run = NULL, *ps = NULL;
    pz_ynode *sets = NULL, *edits = NULL, *ov = NULL;
    char *text = NULL, w[CAL_WHERE_LEN];
    size_t len = 0;
    double *modes = NULL;
    int st = root ? PZ_OK : PZ_ERR_NOMEM, j;
    if (st) return st;
    run = pz_ynode_new_map(c);
    ps = pz_ynode_new_seq(c);
    sets = pz_ynode_new_seq(c);
    edits = pz_ynode_new_seq(c);
    ov = pz_ynode_new_seq(c);
    modes = (double *)pz_calloc(c, (size_t)pb->nt, sizeof(double));
    if (!run || !ps || !sets || !edits || !ov || !modes) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    st = pz_ymap_set_int(c, root, "piezoshell_calibration", 1);
    /* the run that made them */
    if (!st) st = pz_ymap_set_str(c, run, "case", cs->name);
    if (!st) st = pz_ymap_set_str(c, run, "case_file", cs->path);
    for (j = 0; !st && j < cs->noverrides; j++)
        st = pz_yseq_push(c, ov, pz_ynode_new_str(c, cs->overrides[j]));
    if (!st) { st = pz_ymap_set(c, run, "overrides", ov); ov = NULL; }
    if (!st) st = pz_ymap_set_str(c, run, "tool_version", pz_version());
    if (!st) st = pz_ymap_set_str(c, run, "build_id", pz_build_id());
    if (!st) { st = pz_ymap_set(c, root, "run", run); run = NULL; }
    if (!st)
        st = pz_ymap_set_at(c, root, "converged",
                            pz_ynode_new_plain(c, res->converged ? "true"
                                                                 : "false"));
    if (!st) st = pz_ymap_set_str(c, root, "reason", res->reason);
    if (!st) st = pz_ymap_set_int(c, root, "iterations", res->iterations);
    if (!st) st = pz_ymap_set_int(c, root, "evaluations", res->evaluations);
    if (!st) st = pz_ymap_set_int(c, root, "remeshes", res->remeshes);
    for (j = 0; !st && j < pb->np; j++) {
        pz_ynode *m = pz_ynode_new_map(c);
        char *line;
        if (m == NULL) { st = PZ_ERR_NOMEM; break; }
        st = pz_ymap_set_str(c, m, "key", pb->p[j].key);
        if (!st) st = pz_ymap_set_real(c, m, "start", res->start[j]);
        if (!st) st = pz_ymap_set_real(c, m, "value", res->value[j]);
        if (!st) st = pz_ymap_set_real(c, m, "ratio", res->value[j] /
                                                          res->start[j]);
        if (!st) st = pz_ymap_set_real(c, m, "min", pb->p[j].min);
        if (!st) st = pz_ymap_set_real(c, m, "max", pb->p[j].max);
        if (!st) st = pz_ymap_set_str(c, m, "scale", pb->p[j].scale ==
                                      RD_CAL_LOG ? "log" : "linear");
        if (!st)
            st = pz_ymap_set_str(c, m, "at_bound", res->at_bound[j] < 0
                                 ? "min" : res->at_bound[j] > 0 ? "max"
                                                                 : "no");
        if (st) { pz_ynode_free(c, m); break; }
        if ((st = pz_yseq_push(c, ps, m)) != PZ_OK) break;
        line = cal_override(c, pb->p[j].key, res->value[j]);
        if (line == NULL) { st = PZ_ERR_NOMEM; break; }
        st = pz_yseq_push(c, sets, pz_ynode_new_str(c, line));
        pz_free(c, line);
        if (st) break;
        {
            char b0[64], b1[64];
            line = pz_asprintf(c, "%s: %s was %s, write %s",
                               pz_case_where(cs, pb->p[j].key, w, sizeof w),
                               pb->p[j].key,
                               cal_num(res->start[j], b0, sizeof b0),
                               cal_num(res->value[j], b1, sizeof b1));
        }
        if (line == NULL) { st = PZ_ERR_NOMEM; break; }
        st = pz_yseq_push(c, edits, pz_ynode_new_str(c, line));
        pz_free(c, line);
    }
    if (!st) { st = pz_ymap_set(c, root, "parameters", ps); ps = NULL; }
    if (!st) st = cal_set_reals(c, root, "targets_hz", pb->target, pb->nt);
    for (j = 0; j < pb->nt; j++) modes[j] = pb->mode[j];
    if (!st) st = cal_set_reals(c, root, "modes", modes, pb->nt);
    if (!st) st = cal_set_reals(c, root, "start_freq_hz", res->freq0, pb->nt);
    if (!st) st = cal_set_reals(c, root, "freq_hz", res->freq, pb->nt);
    if (!st) st = cal_set_reals(c, root, "residuals", res->resid, pb->nt);
    if (!st) st = cal_set_reals(c, root, "start_spectrum_hz", res->spectrum0,
                                res->nf);
    if (!st) st = cal_set_reals(c, root, "spectrum_hz", res->spectrum,
                                res->nf);
    if (!st && isfinite(res->next0))
        st = pz_ymap_set_real(c, root, "start_next_mode_hz", res->next0);
    if (!st && isfinite(res->next))
        st = pz_ymap_set_real(c, root, "next_mode_hz", res->next);
    if (!st) st = pz_ymap_set_real(c, root, "cost_start", res->cost0);
    if (!st) st = pz_ymap_set_real(c, root, "cost", res->cost);
    if (!st && pb->exclude_below > 0) {
        st = pz_ymap_set_real(c, root, "exclude_below_hz", pb->exclude_below);
        if (!st) st = pz_ymap_set_int(c, root, "modes_below_start", res->below0);
        if (!st) st = pz_ymap_set_int(c, root, "modes_below", res->below);
        if (!st)
            st = pz_ymap_set_at(c, root, "band_ok",
                                pz_ynode_new_plain(c, res->below == pb->nt
                                                          ? "true"
                                                          : "false"));
    }
    if (!st) { st = pz_ymap_set(c, root, "set", sets); sets = NULL; }
    if (!st) { st = pz_ymap_set(c, root, "case_edits", edits); edits = NULL; }
    if (!st) st = pz_yaml_emit(c, root, &text, &len);
    if (!st) st = pz_write_file(c, path, text, len);
done:
    pz_free(c, text);
    pz_free(c, modes);
    pz_ynode_free(c, run);
    pz_ynode_free(c, ps);
    pz_ynode_free(c, sets);
    pz_ynode_free(c, edits);
    pz_ynode_free(c, ov);
    pz_ynode_free(c, root);
    return st;
}

/* ---- the command ----------------------------------------------------- */

static int cal_run(pz_ctx *c, const pz_case *cs, const char *outdir,
                   pz_stage_writer *w)
{
    rd_cal_problem *pb = NULL;
    rd_cal_result *res = NULL;
    char *work = NULL, *fitted = NULL;
    int st, st2, j;
    (void)outdir;
    st = rd_cal_problem_read(c, cs, &pb);
    if (st) goto done;
    work = pz_stage_path(c, w, "work");
    fitted = pz_stage_path(c, w, "fitted.yaml");
    if (!work || !fitted) { st = PZ_ERR_NOMEM; goto done; }
    if ((st = pz_mkdirs(c, work)) != PZ_OK) goto done;
    st = rd_calibrate(c, cs, pb, work, &res);
    if (st < 0) goto done;
    st2 = pz_rmtree(c, work);                /* gmsh's files: not artifacts */
    if (st2 < 0) { st = st2; goto done; }
    for (j = 0; j < pb->np; j++)
        pz_log(c, 1, "calibrate: %s = %.6g (start %.6g, x %.4f)%s",
               pb->p[j].key, res->value[j], res->start[j],
               res->value[j] / res->start[j],
               res->at_bound[j] ? " at a bound" : "");
    for (j = 0; j < pb->nt; j++)
        pz_log(c, 1, "calibrate: mode %d: %.4f Hz (target %.4f, %+.3f%%; "
               "start %.4f)", pb->mode[j], res->freq[j], pb->target[j],
               100 * res->resid[j], res->freq0[j]);
    {
        char buf[512];
        size_t o = 0;
        for (j = 0; j < res->nf && o < sizeof buf; j++)
            o += (size_t)snprintf(buf + o, sizeof buf - o, " %.4f",
                                  res->spectrum[j]);
        pz_log(c, 1, "calibrate: lowest %d modes at the fit:%s Hz", res->nf,
               buf);
    }
    if (pb->exclude_below > 0)
        pz_log(c, 1, "calibrate: %ld modes below %g Hz (next mode %.4f Hz)",
               res->below, pb->exclude_below, res->next);
    for (j = 0; j < pb->np; j++) {
        char *line = cal_override(c, pb->p[j].key, res->value[j]);
        if (line == NULL) { st = PZ_ERR_NOMEM; goto done; }
        pz_log(c, 1, "calibrate: carry it: --set %s", line);
        pz_free(c, line);
    }
    st2 = rd_cal_result_write(c, fitted, cs, pb, res);
    if (st2 < 0) { st = st2; goto done; }
    st2 = pz_ymap_set_int(c, pz_stage_manifest(w), "data.iterations",
                          res->iterations);
    if (!st2)
        st2 = pz_ymap_set_at(c, pz_stage_manifest(w), "data.converged",
                             pz_ynode_new_plain(c, res->converged ? "true"
                                                                  : "false"));
    if (st2 < 0) st = st2;
done:
    pz_free(c, work);
    pz_free(c, fitted);
    rd_cal_result_free(c, &res);
    rd_cal_problem_free(c, &pb);
    return st;
}

static const char *const cal_sections[] = {
    "mesh", "geometry", "materials", "sections", "patches", "channels",
    "supports", "shaker", "measurements", "damping", "reduce", "calibrate",
    NULL};

const pz_stage_def rd_calibrate_command = {
    "calibrate",
    "fit case values to target frequencies (least squares): "
    "OUTDIR/calibrate/fitted.yaml",
    "Fits the numbers named in calibrate.parameters (case values and .geo\n"
    "numbers through the geometry section) to calibrate.targets [Hz] by\n"
    "Levenberg-Marquardt, running fe and the eigen-solve in memory at each\n"
    "evaluation.  Prints the fitted values and the --set lines that carry\n"
    "them; writes OUTDIR/calibrate/fitted.yaml.  See docs/calibrate.md.",
    1,
    cal_sections,
    NULL,
    rd_calibrate_keys,
    (int)(sizeof(rd_calibrate_keys) / sizeof(rd_calibrate_keys[0])),
    fe_record_mesh,
    cal_run,
};
