/* load.c: reading the design and reduce folders for codegen.
 *
 * design/: Ac Bc Cc Dc Bcu Phi Gamma Eps .mtx (THE CONTROLLER FORM of the
 * brief) and manifest.yaml data: T, partition {estimator: [0, n],
 * internal_model: [n, nx]}, tones [{theta, states}], sensors, inputs,
 * outputs.  reduce/: C.mtx and manifest data.outputs {y1: "S2L [V]", ...}
 * to pick the rows of the design's sensors.  Every inconsistency is
 * PZ_ERR_INPUT naming the file and the item.
 */
#include <stdio.h>
#include <string.h>

#include "codegen/cg.h"
#include "core/mm.h"
#include "core/yaml.h"

void cg_inputs_free(pz_ctx *c, cg_inputs **pin)
{
    cg_inputs *in;
    int k;
    if (!pin || !*pin)
        return;
    in = *pin;
    pz_mat_free(c, &in->Ac);
    pz_mat_free(c, &in->Bc);
    pz_mat_free(c, &in->Cc);
    pz_mat_free(c, &in->Dc);
    pz_mat_free(c, &in->Bcu);
    pz_mat_free(c, &in->Phi);
    pz_mat_free(c, &in->Gamma);
    pz_mat_free(c, &in->Eps);
    pz_mat_free(c, &in->C);
    pz_free(c, in->theta);
    pz_free(c, in->freq_hz);
    if (in->ynames)
        for (k = 0; in->ynames[k]; k++)
            pz_free(c, in->ynames[k]);
    if (in->unames)
        for (k = 0; in->unames[k]; k++)
            pz_free(c, in->unames[k]);
    pz_free(c, in->ynames);
    pz_free(c, in->unames);
    PZ_FREE(c, pin);
}

static int read_mat(pz_ctx *c, const char *dir, const char *name, pz_mat **A)
{
    char *path = pz_asprintf(c, "%s/%s.mtx", dir, name);
    int st;
    if (!path)
        return PZ_ERR_NOMEM;
    st = pz_mm_read_dense(c, path, A);
    pz_free(c, path);
    return st;
}

/* The names of a mapping {y1: "S2L [V]", ...} in order, NULL-ended. */
static int names_of(pz_ctx *c, const pz_ynode *map, int n, char ***out)
{
    int k;
    *out = pz_calloc(c, (size_t)n + 1, sizeof(char *));
    if (!*out)
        return PZ_ERR_NOMEM;
    for (k = 0; k < n; k++) {
        const char *s = map && map->kind == PZ_Y_MAP && k < map->n
                        && map->vals[k]->kind == PZ_Y_SCALAR ? map->vals[k]->str : "?";
        if (!((*out)[k] = pz_strdup(c, s)))
            return PZ_ERR_NOMEM;
    }
    return PZ_OK;
}

int cg_inputs_load(pz_ctx *c, const char *ddir, const char *rdir,
                   cg_inputs **out)
{
    cg_inputs *in = pz_calloc(c, 1, sizeof *in);
    pz_ydoc *dm = NULL, *rm = NULL;
    pz_mat *Cr = NULL;
    char *path = NULL;
    const pz_ynode *data, *n0, *tones, *sens, *outs;
    double v;
    int st, k, nx, ntones, nest, j;

    *out = NULL;
    if (!in)
        return PZ_ERR_NOMEM;
    if ((st = read_mat(c, ddir, "Ac", &in->Ac)) || (st = read_mat(c, ddir, "Bc", &in->Bc))
        || (st = read_mat(c, ddir, "Cc", &in->Cc)) || (st = read_mat(c, ddir, "Dc", &in->Dc))
        || (st = read_mat(c, ddir, "Bcu", &in->Bcu))
        || (st = read_mat(c, ddir, "Phi", &in->Phi))
        || (st = read_mat(c, ddir, "Gamma", &in->Gamma))
        || (st = read_mat(c, ddir, "Eps", &in->Eps))
        || (st = read_mat(c, rdir, "C", &Cr)))
        goto done;
    if (!(path = pz_asprintf(c, "%s/manifest.yaml", ddir))) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    if ((st = pz_yaml_load_file(c, path, &dm)))
        goto done;
    data = pz_ymap_get(dm->root, "data");
    if (!data) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: no 'data' mapping", path);
        goto done;
    }
    if (!(n0 = pz_ynode_at(data, "T")) || (st = pz_ynode_real(c, dm, n0, "data.T", &v))) {
        if (!st)
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: data.T is missing", path);
        goto done;
    }
    in->d.T = v;
    nx = in->Ac->m;
    {
        const pz_ynode *pe = pz_ynode_at(data, "partition.estimator");
        long b0 = -1, e0 = -1;
        if (!pe || pe->kind != PZ_Y_SEQ || pe->n != 2
            || pz_ynode_int(c, dm, pe->vals[0], "data.partition.estimator", &b0)
            || pz_ynode_int(c, dm, pe->vals[1], "data.partition.estimator", &e0) || b0 != 0 || e0 < 0
            || e0 > nx) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: data.partition.estimator must "
                          "be [0, n] with n <= nx_ctrl = %d", path, nx);
            goto done;
        }
        nest = (int)e0;
    }
    tones = pz_ynode_at(data, "tones");
    ntones = tones && tones->kind == PZ_Y_SEQ ? tones->n : 0;
    if (nest + 2 * ntones != nx) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: %d estimator states and %d tones "
                      "(data.tones) do not make nx_ctrl = %d: codegen needs "
                      "the rotation-block internal model", path, nest, ntones,
                      nx);
        goto done;
    }
    in->theta = pz_calloc(c, (size_t)ntones + 1, sizeof(double));
    in->freq_hz = pz_calloc(c, (size_t)ntones + 1, sizeof(double));
    if (!in->theta || !in->freq_hz) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (k = 0; k < ntones; k++) {
        const pz_ynode *t = tones->vals[k], *th = pz_ymap_get(t, "theta"),
                       *sts = pz_ymap_get(t, "states"), *fq = pz_ymap_get(t, "freq_hz");
        long s0 = -1;
        if (!th || (st = pz_ynode_real(c, dm, th, "data.tones.theta", &in->theta[k])) || !sts
            || sts->kind != PZ_Y_SEQ || sts->n != 2
            || pz_ynode_int(c, dm, sts->vals[0], "data.tones.states", &s0) || s0 != nest + 2 * k) {
            if (!st)
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: data.tones[%d] needs theta"
                              " and states [%d, %d]", path, k, nest + 2 * k,
                              nest + 2 * k + 1);
            goto done;
        }
        if (fq)
            pz_ynode_real(c, dm, fq, "data.tones.freq_hz", &in->freq_hz[k]);
    }
    /* sensor rows of reduce's C */
    pz_free(c, path);
    if (!(path = pz_asprintf(c, "%s/manifest.yaml", rdir))) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    if ((st = pz_yaml_load_file(c, path, &rm)))
        goto done;
    sens = pz_ynode_at(data, "sensors");
    outs = pz_ynode_at(pz_ymap_get(rm->root, "data"), "outputs");
    if (!sens || sens->kind != PZ_Y_SEQ || !outs || outs->kind != PZ_Y_MAP) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: needs data.outputs, and the design"
                      " manifest data.sensors", path);
        goto done;
    }
    if (pz_ymap_get(pz_ymap_get(dm->root, "files"), "Cy.mtx") != NULL) {
        /* the design's own measurement matrix of its sensors (written by
         * the design stage: [C D] over the plant state augmented with the
         * held input u[k-1] when reduce's D is nonzero, docs/design.md)
         * takes the place of reduce's rows */
        if ((st = read_mat(c, ddir, "Cy", &in->C)))
            goto done;
        if (in->C->m != sens->n || in->C->n != in->Phi->m) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s/Cy.mtx: %dx%d, expected %d "
                          "sensors (data.sensors) by the %d plant states of "
                          "Phi.mtx", ddir, in->C->m, in->C->n, sens->n,
                          in->Phi->m);
            goto done;
        }
    } else {
        if ((st = pz_mat_new(c, sens->n, Cr->n, &in->C)))
            goto done;
        for (k = 0; k < sens->n; k++) {
            const char *nm = sens->vals[k]->str;
            int row = -1;
            for (j = 0; j < outs->n; j++) {
                const char *o = outs->vals[j]->str;
                size_t ln = strlen(nm);
                if (o && !strncmp(o, nm, ln) && (o[ln] == ' ' || o[ln] == '\0'))
                    row = j;
            }
            if (row < 0 || row >= Cr->m) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: sensor '%s' of the design "
                              "is not among data.outputs", path,
                              nm ? nm : "?");
                goto done;
            }
            for (j = 0; j < Cr->n; j++)
                PZ_AT(in->C, k, j) = PZ_AT(Cr, row, j);
        }
    }
    if ((st = names_of(c, pz_ynode_at(data, "inputs"), in->Bc->n, &in->ynames))
        || (st = names_of(c, pz_ynode_at(data, "outputs"), in->Cc->m, &in->unames)))
        goto done;
    in->d.Ac = in->Ac;
    in->d.Bc = in->Bc;
    in->d.Cc = in->Cc;
    in->d.Dc = in->Dc;
    in->d.Bcu = in->Bcu;
    in->d.n_est = nest;
    in->d.ntones = ntones;
    in->d.theta = in->theta;
    in->p.Phi = in->Phi;
    in->p.Gamma = in->Gamma;
    in->p.Eps = in->Eps;
    in->p.C = in->C;
    st = PZ_OK;
done:
    pz_free(c, path);
    pz_ydoc_free(c, &dm);
    pz_ydoc_free(c, &rm);
    pz_mat_free(c, &Cr);
    if (st)
        cg_inputs_free(c, &in);
    *out = in;
    return st;
}
