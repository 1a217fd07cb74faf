/* participation.c: modal participation tables (see
 * reduce/participation.h for the definitions, docs/reduce.md for their
 * use).  Cost: one n x k by n x P product per table.
 */
#include <math.h>
#include <stdio.h>

#include "reduce/participation.h"

int rd_participation_table(pz_ctx *c, const rd_modes *md, int P,
                           const pz_mat *X, const pz_mat *Y, pz_mat **raw,
                           pz_mat **norm, double **score)
{
    int st = PZ_OK, k;
    pz_mat *Pr = NULL, *T = NULL;

    *raw = *norm = NULL;
    *score = NULL;
    if (P < 1 || P > md->r || (X == NULL) == (Y == NULL))
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "participation: P = %d of %d"
                        " modes, or not exactly one of X, Y", P, md->r);
    if ((X && X->m != md->n) || (Y && Y->n != md->n))
        return PZ_ERROR(c, PZ_ERR_INPUT, "participation: the %s has %d %s,"
                        " the modes %d DOFs", X ? "input matrix" : "output"
                        " matrix", X ? X->m : Y->n, X ? "rows" : "columns",
                        md->n);
    k = X ? X->n : Y->m;
    st = pz_mat_sub(c, md->Phi, 0, 0, md->n, P, &Pr);    /* first P modes */
    if (st != PZ_OK) goto done;
    if (X) st = pz_mat_mul(c, 1, 0, X, Pr, &T);          /* X' Phi: k x P */
    else st = pz_mat_mul(c, 0, 0, Y, Pr, &T);            /* Y Phi:  k x P */
    if (st == PZ_OK) st = pz_mat_new(c, k, P, norm);
    if (st != PZ_OK) goto done;
    *score = (double *)pz_calloc(c, (size_t)(k > 0 ? k : 1), sizeof(double));
    if (*score == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (int i = 0; i < P; i++) {
        double mx = 0.0;
        for (int j = 0; j < k; j++) {
            PZ_AT(T, j, i) = fabs(PZ_AT(T, j, i));        /* |phi_i' b_j| */
            if (PZ_AT(T, j, i) > mx) mx = PZ_AT(T, j, i);
        }
        for (int j = 0; j < k; j++) {
            PZ_AT(*norm, j, i) = mx > 0.0 ? PZ_AT(T, j, i) / mx : 0.0;
            (*score)[j] += PZ_AT(*norm, j, i) / P;
        }
    }
    *raw = T;
    T = NULL;
done:
    if (st != PZ_OK) {
        pz_mat_free(c, norm);
        PZ_FREE(c, score);
    }
    pz_mat_free(c, &Pr);
    pz_mat_free(c, &T);
    return st;
}

/* node[name] = {<key>: [norm row], <key>_abs: [raw row], score_<key>: s} */
static int rd_put_row(pz_ctx *c, pz_ynode *items, const char *name,
                      const char *key, const pz_mat *raw, const pz_mat *norm,
                      const double *score, int j)
{
    pz_ynode *m = pz_ymap_get(items, name);
    char buf[64];
    double row[64];
    int st, P = raw->n > 64 ? 64 : raw->n;

    if (m == NULL) {
        m = pz_ynode_new_map(c);
        if (m == NULL) return PZ_ERR_NOMEM;
        st = pz_ymap_set(c, items, name, m);
        if (st != PZ_OK) return st;
    }
    for (int i = 0; i < P; i++) row[i] = PZ_AT(norm, j, i);
    st = pz_ymap_set_reals(c, m, key, row, P);
    for (int i = 0; i < P; i++) row[i] = PZ_AT(raw, j, i);
    snprintf(buf, sizeof buf, "%s_abs", key);
    if (st == PZ_OK) st = pz_ymap_set_reals(c, m, buf, row, P);
    snprintf(buf, sizeof buf, "score_%s", key);
    if (st == PZ_OK) st = pz_ymap_set_real(c, m, buf, score[j]);
    return st;
}

static int rd_put_table(pz_ctx *c, pz_ynode *root, const char *section,
                        const char *key, const rd_modes *md, int P,
                        const pz_mat *X, const pz_mat *Y,
                        const char *const *names)
{
    int st, k;
    pz_mat *raw = NULL, *norm = NULL;
    double *score = NULL;
    pz_ynode *items;

    st = rd_participation_table(c, md, P, X, Y, &raw, &norm, &score);
    if (st != PZ_OK) goto done;
    items = pz_ynode_at(root, section);
    if (items == NULL) {
        pz_ynode *m = pz_ynode_new_map(c);
        st = m ? pz_ymap_set_at(c, root, section, m) : PZ_ERR_NOMEM;
        if (st != PZ_OK) goto done;
        items = pz_ynode_at(root, section);
    }
    k = raw->m;
    for (int j = 0; j < k && st == PZ_OK; j++)
        st = rd_put_row(c, items, names[j], key, raw, norm, score, j);
done:
    pz_mat_free(c, &raw);
    pz_mat_free(c, &norm);
    pz_free(c, score);
    return st;
}

int rd_participation_yaml(pz_ctx *c, const rd_modes *md, int P,
                          const pz_mat *Bu_patch, const pz_mat *Cy_patch,
                          const char *const *patch_names, const pz_mat *Bu,
                          const char *const *act_names, const pz_mat *Cy,
                          const char *const *sens_names, pz_ynode **out)
{
    int st = PZ_OK;
    pz_ynode *root = NULL, *seq = NULL;
    double nums[64];

    *out = NULL;
    if (P > md->r) P = md->r;
    if (P > 64) P = 64;
    if (P < 1) return PZ_ERROR(c, PZ_ERR_INPUT, "participation_modes = %d:"
                               " at least 1", P);
    root = pz_ynode_new_map(c);
    if (root == NULL) return PZ_ERR_NOMEM;
    st = pz_ymap_set_int(c, root, "piezoshell_participation", 1);
    if (st == PZ_OK)
        st = pz_ymap_set_str(c, root, "definition", "drive(j,i) = |phi_i' b_j|"
                             " / max_q |phi_i' b_q|, sense(j,i) = |c_j phi_i| /"
                             " max_q |c_q phi_i| (per mode over the table),"
                             " score = mean over the modes; *_abs unnormalized"
                             " (phi mass-normalized); see docs/reduce.md");
    if (st == PZ_OK) {
        seq = pz_ynode_new_seq(c);
        st = seq ? pz_ymap_set(c, root, "modes", seq) : PZ_ERR_NOMEM;
    }
    for (int i = 0; i < P && st == PZ_OK; i++)
        st = pz_yseq_push(c, seq, pz_ynode_new_int(c, md->number[i]));
    for (int i = 0; i < P; i++) nums[i] = md->freq_hz[i];
    if (st == PZ_OK) st = pz_ymap_set_reals(c, root, "freq_hz", nums, P);
    if (st == PZ_OK && Bu_patch)
        st = rd_put_table(c, root, "patches", "drive", md, P, Bu_patch, NULL,
                          patch_names);
    if (st == PZ_OK && Cy_patch)
        st = rd_put_table(c, root, "patches", "sense", md, P, NULL, Cy_patch,
                          patch_names);
    if (st == PZ_OK && Bu)
        st = rd_put_table(c, root, "actuators", "drive", md, P, Bu, NULL,
                          act_names);
    if (st == PZ_OK && Cy)
        st = rd_put_table(c, root, "sensors", "sense", md, P, NULL, Cy,
                          sens_names);
    if (st != PZ_OK) {
        pz_ynode_free(c, root);
        return st;
    }
    *out = root;
    return PZ_OK;
}

int rd_participation_add_energy(pz_ctx *c, pz_ynode *root,
                                const char *const *patch_names,
                                const pz_mat *energy, const double *area)
{
    int st = PZ_OK, k = energy->m, P = energy->n;
    pz_mat *norm = NULL;
    double *score = NULL;
    pz_ynode *items;

    if (P < 1 || P > 64)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "participation energy: %d modes",
                        P);
    st = pz_mat_new(c, k, P, &norm);
    if (st != PZ_OK) return st;
    score = (double *)pz_calloc(c, (size_t)(k > 0 ? k : 1), sizeof *score);
    if (score == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (int i = 0; i < P; i++) {                 /* per mode over patches */
        double mx = 0.0;
        for (int j = 0; j < k; j++)
            if (PZ_AT(energy, j, i) > mx) mx = PZ_AT(energy, j, i);
        for (int j = 0; j < k; j++) {
            PZ_AT(norm, j, i) = mx > 0.0 ? PZ_AT(energy, j, i) / mx : 0.0;
            score[j] += PZ_AT(norm, j, i) / P;
        }
    }
    items = pz_ynode_at(root, "patches");
    if (items == NULL) {
        pz_ynode *m = pz_ynode_new_map(c);
        st = m ? pz_ymap_set_at(c, root, "patches", m) : PZ_ERR_NOMEM;
        if (st != PZ_OK) goto done;
        items = pz_ynode_at(root, "patches");
    }
    for (int j = 0; j < k && st == PZ_OK; j++) {
        pz_ynode *m;
        st = rd_put_row(c, items, patch_names[j], "energy", energy, norm,
                        score, j);
        m = pz_ymap_get(items, patch_names[j]);
        if (st == PZ_OK && area != NULL)
            st = pz_ymap_set_real(c, m, "area_m2", area[j]);
    }
    if (st == PZ_OK)
        st = pz_ymap_set_str(c, root, "definition_energy", "energy_abs(p,i) ="
                             " phi_i' K_p phi_i / omega_i^2, the fraction of"
                             " mode i's strain energy in patch p's region (its"
                             " elements, all their layers); energy(p,i) ="
                             " energy_abs / max_q energy_abs(q,i), score ="
                             " mean over the modes; see docs/reduce.md");
done:
    pz_mat_free(c, &norm);
    pz_free(c, score);
    return st;
}
