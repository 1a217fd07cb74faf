/* fz_case.c: fuzz target for the case file: load with overrides, check
 * against a key registry, typed getters (pz_case_load, pz_case_check,
 * pz_case_*; core/case.h).
 *
 * The input is the case file.  Its comment lines of the form
 *     #--set section.key=value
 * (up to 8) are also passed as overrides, so one input exercises both, and
 * the file stays valid YAML.  The registry below declares one key of every
 * type, wildcards ('*'), list items ('[]'), ranges open and closed,
 * defaults and required keys, in sections of four stages (codegen declares
 * nothing in 'hardware', sim is not registered: both "not checked" paths).
 *
 * Contract checked beyond the sanitizers: the status contract of
 * fz_common.h for load and check; after a check that passed, every
 * declared key present in the case reads with its getter (PZ_OK: check
 * validated type and range), every declared concrete key absent from it
 * gives its default or "missing required key" (PZ_ERR_INPUT); the
 * section hashes of the input record (pz_record_section) work on every
 * section.  Nothing is left allocated. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/case.h"
#include "core/stage.h"
#include "fz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static const pz_keydef fz_fe_keys[] = {
    {"mesh", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1, "mesh file"},
    {"geometry.*", PZ_KEY_REAL, "m", NULL, 0, 0, 0, 0, "gmsh numbers"},
    {"materials.*.type", PZ_KEY_STRING, "", "isotropic", 0, 0, 0, 0, "kind"},
    {"materials.*.E", PZ_KEY_REAL, "Pa", NULL, 0, 0, 1, 1, "Young"},
    {"materials.*.nu", PZ_KEY_REAL, "", "0.3", -1, 0.5, 0, 0, "Poisson"},
    {"materials.*.rho", PZ_KEY_REAL, "kg/m^3", NULL, 0, HUGE_VAL, 1, 1, "rho"},
    {"sections.*.group", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1, "group"},
    {"sections.*.layers", PZ_KEY_LIST, "", NULL, 0, 0, 0, 1, "layers"},
    {"sections.*.layers.[]", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "layer"},
    {"sections.*.layers.[].material", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1,
     "material"},
    {"sections.*.layers.[].thickness", PZ_KEY_REAL, "m", NULL, 0, 1, 1, 1,
     "thickness"},
    {"sections.*.top", PZ_KEY_ANY, "", NULL, 0, 0, 0, 0, "orientation"},
    {"channels.*.role", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1, "role"},
    {"channels.*.patches", PZ_KEY_STRINGS, "", NULL, 0, 0, 0, 1, "patches"},
    {"supports", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "supports"},
    {"supports.*.fix", PZ_KEY_STRINGS, "", NULL, 0, 0, 0, 0, "fixed dofs"},
    {"shaker.direction", PZ_KEY_REALS, "", "[0, 0, 1]", -1, 1, 0, 0, "dir"},
};
static const pz_keydef fz_reduce_keys[] = {
    {"reduce.modes", PZ_KEY_INT, "", "3", 1, 1000, 0, 0, "modes"},
    {"reduce.damping", PZ_KEY_ANY, "", "0.01", 0, 0, 0, 0, "damping"},
    {"reduce.static_correction", PZ_KEY_BOOL, "", "false", 0, 0, 0, 0, "sc"},
    {"reduce.sigma", PZ_KEY_REAL, "", "0", -HUGE_VAL, 0, 0, 0, "shift"},
};
static const pz_keydef fz_design_keys[] = {
    {"design.T", PZ_KEY_REAL, "s", NULL, 0, 0, 1, 1, "sample time"},
    {"design.R", PZ_KEY_REAL, "V^-2", "1", 0, 0, 1, 0, "input weight"},
    {"design.frequencies", PZ_KEY_REALS, "Hz", "[]", 0, HUGE_VAL, 0, 0, "f"},
    {"design.actuators", PZ_KEY_STRINGS, "", NULL, 0, 0, 0, 0, "channels"},
    {"design.Q", PZ_KEY_ANY, "", "identity", 0, 0, 0, 0, "state weight"},
    {"design.enabled", PZ_KEY_BOOL, "", "true", 0, 0, 0, 0, "on"},
    {"design.method", PZ_KEY_STRING, "", "lq", 0, 0, 0, 0, "method"},
};
static const pz_keydef fz_codegen_keys[] = {
    {"codegen.numeric", PZ_KEY_STRING, "", "fixed", 0, 0, 0, 0, "type"},
    {"codegen.coef_bits", PZ_KEY_INT, "", "32", 8, 32, 0, 0, "bits"},
    {"codegen.prefix", PZ_KEY_STRING, "", "ctrl", 0, 0, 0, 0, "prefix"},
};
#define FZ_N(t) ((int)(sizeof(t) / sizeof((t)[0])))

enum { FZ_MAXSET = 8, FZ_SETLEN = 512, FZ_PATHLEN = 1024 };

/* After a passed check: a declared key that is present must read. */
static void fz_get(pz_ctx *c, const pz_case *cs, const pz_keydef *d,
                   const char *path, int present)
{
    double v = 0, *vs = NULL;
    long l = 0;
    int b = 0, n = 0, st = PZ_OK;
    const char *s = NULL;
    char where[512];
    switch (d->type) {
    case PZ_KEY_REAL: st = pz_case_real(c, cs, path, &v); break;
    case PZ_KEY_INT: st = pz_case_int(c, cs, path, &l); break;
    case PZ_KEY_BOOL: st = pz_case_bool(c, cs, path, &b); break;
    case PZ_KEY_STRING: st = pz_case_string(c, cs, path, &s); break;
    case PZ_KEY_REALS:
        st = pz_case_reals(c, cs, path, &vs, &n);
        pz_free(c, vs);
        break;
    default: (void)pz_case_node(cs, path); break;
    }
    pz_case_where(cs, path, where, sizeof(where));
    fz_check_status(c, st, path);
    if (st == PZ_OK && d->type == PZ_KEY_REAL && !isfinite(v))
        fz_fail("%s: pz_case_real gave %g", path, v);
    if (present && st != PZ_OK && st != PZ_ERR_NOMEM)
        fz_fail("%s passed pz_case_check but its getter says: %s", path,
                c->msg);
    pz_ctx_clear(c);
}

/* Walk the tree, calling the getter of every declared key. */
static void fz_walk(pz_ctx *c, const pz_case *cs, const pz_ynode *n,
                    char *path, size_t len, int depth)
{
    const pz_keydef *d;
    int k;
    if (depth > 64 || n == NULL) return;
    if (len > 0 && (d = pz_registry_find(cs->reg, path)) != NULL)
        fz_get(c, cs, d, path, 1);
    if (n->kind == PZ_Y_SCALAR) return;
    for (k = 0; k < n->n; k++) {
        int w;
        if (n->kind == PZ_Y_MAP) {
            if (strchr(n->keys[k]->str, '.') != NULL) continue;
            w = snprintf(path + len, FZ_PATHLEN - len, "%s%s",
                         len ? "." : "", n->keys[k]->str);
        } else {
            w = snprintf(path + len, FZ_PATHLEN - len, ".%d", k);
        }
        if (w < 0 || (size_t)w >= FZ_PATHLEN - len) continue;
        fz_walk(c, cs, n->vals[k], path, len + (size_t)w, depth + 1);
        path[len] = '\0';
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char sets[FZ_MAXSET][FZ_SETLEN];
    const char *ov[FZ_MAXSET];
    char file[4200], path[FZ_PATHLEN];
    pz_ctx c;
    pz_registry *reg = NULL;
    pz_case *cs = NULL;
    pz_record *rec = NULL;
    const pz_keydef *d;
    const char *stage;
    size_t at = 0;
    int nov = 0, st, k;
    /* overrides from '#--set ' comment lines */
    while (at < size && nov < FZ_MAXSET) {
        const uint8_t *nl = memchr(data + at, '\n', size - at);
        size_t end = nl ? (size_t)(nl - data) : size;
        if (end - at > 7 && end - at < FZ_SETLEN + 7 &&
            memcmp(data + at, "#--set ", 7) == 0 &&
            memchr(data + at, '\0', end - at) == NULL) {
            memcpy(sets[nov], data + at + 7, end - at - 7);
            sets[nov][end - at - 7] = '\0';
            ov[nov] = sets[nov];
            nov++;
        }
        at = end + 1;
    }
    snprintf(file, sizeof(file), "%s/case.yaml", fz_scratch());
    fz_write(file, data, size);
    fz_ctx_begin(&c);
    st = pz_registry_new(&c, &reg);
    if (st == PZ_OK)
        st = pz_registry_add(&c, reg, "fe", fz_fe_keys, FZ_N(fz_fe_keys));
    if (st == PZ_OK)
        st = pz_registry_add(&c, reg, "reduce", fz_reduce_keys,
                             FZ_N(fz_reduce_keys));
    if (st == PZ_OK)
        st = pz_registry_add(&c, reg, "design", fz_design_keys,
                             FZ_N(fz_design_keys));
    if (st == PZ_OK)
        st = pz_registry_add(&c, reg, "codegen", fz_codegen_keys,
                             FZ_N(fz_codegen_keys));
    if (st != PZ_OK) {
        if (st != PZ_ERR_NOMEM) fz_fail("the harness's registry: %s", c.msg);
        goto done;
    }
    st = pz_case_load(&c, file, ov, nov, &cs);
    fz_check_status(&c, st, "pz_case_load");
    if (st < 0) {
        if (cs != NULL) fz_fail("pz_case_load: error and a case");
        goto done;
    }
    st = pz_case_check(&c, cs, reg);
    fz_check_status(&c, st, "pz_case_check");
    if (st < 0) goto done;
    pz_ctx_clear(&c);
    path[0] = '\0';
    fz_walk(&c, cs, cs->doc->root, path, 0, 0);
    /* declared concrete keys, present or not: default or missing */
    for (k = 0; (d = pz_registry_get(reg, k, &stage)) != NULL; k++)
        if (strchr(d->path, '*') == NULL && strstr(d->path, "[]") == NULL)
            fz_get(&c, cs, d, d->path,
                   pz_ynode_at(cs->doc->root, d->path) != NULL);
    {
        char *p = pz_case_resolve(&c, cs, "mesh.msh");
        pz_free(&c, p);
    }
    /* the input record hashes each section's canonical form */
    st = pz_record_new(&c, &rec);
    for (k = 0; st == PZ_OK && cs->doc->root->kind == PZ_Y_MAP &&
                k < cs->doc->root->n; k++)
        st = pz_record_section(&c, rec, cs, cs->doc->root->keys[k]->str);
    if (st == PZ_OK) {
        static const char *const secs[] = {"design", "reduce", "sim", NULL};
        st = pz_record_overrides(&c, rec, cs, secs);
    }
    fz_check_status(&c, st, "pz_record_section");
    pz_record_free(&c, &rec);
done:
    pz_ctx_clear(&c);
    pz_case_free(&c, &cs);
    pz_registry_free(&c, &reg);
    fz_check_peak(&c, size, 512, "pz_case");
    fz_ctx_end(&c, PZ_OK, "pz_case");
    return 0;
}
