/* case.c: the case file, its overrides, the key registry and the typed
 * getters (see core/case.h).
 *
 * The registry is a list of stage tables of pz_keydef.  A definition's path
 * is a pattern of dotted components: a name, '*' (one user-chosen mapping
 * key) or '[]' (one sequence item).  A concrete path (from the walker, or a
 * getter's dotted string) matches a pattern component by component; the
 * best match is the one with the most literal components, then the first
 * registered.  A concrete path that is a proper prefix of some pattern is an
 * implicit intermediate (a mapping, or a sequence when the next pattern
 * component is '[]').
 *
 * pz_case_check walks each top-level section whose owner stage is
 * registered: every key must be a definition or an intermediate, else
 * "unknown key" with the closest known key at that level (Levenshtein
 * distance); values are checked against their definition (type, range);
 * required keys of every mapping walked must be present.  The first error
 * stops the walk.
 *
 * Failure modes: PZ_ERR_INPUT naming file:line:col (or the --set origin)
 * for every user error; PZ_ERR_INTERNAL for a malformed table or a getter
 * used on an undeclared key; PZ_ERR_NOMEM.
 */
#include "core/case.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { PZ_CASE_MAXSEG = 64, PZ_WHERE_LEN = 512, PZ_PATH_LEN = 1024 };

/* Errors named after the public entry point (not the static helper). */
#define PZ_ERROR_FN(c, st, fn, ...) \
    pz_error_at((c), (st), (fn), __FILE__, __LINE__, __VA_ARGS__)
#define CHECK_FN "pz_case_check"
#define LOAD_FN "pz_case_load"

/* ---- sections ---------------------------------------------------------- */

static const struct {
    const char *section, *owner;
} pz_sections[] = {
    {"mesh", "fe"},          {"geometry", "fe"},   {"materials", "fe"},
    {"sections", "fe"},      {"patches", "fe"},    {"channels", "fe"},
    {"supports", "fe"},      {"shaker", "fe"},     {"measurements", "fe"},
    {"damping", "fe"},       {"static", "fe"},     {"reduce", "reduce"},
    {"calibrate", "reduce"}, {"design", "design"}, {"codegen", "codegen"},
    {"hardware", "codegen"}, {"sim", "sim"},       {"deploy", "sim"},
    {"name", ""},            {"description", ""},
};
enum { PZ_NSECTIONS = (int)(sizeof(pz_sections) / sizeof(pz_sections[0])) };

const char *pz_section_owner(const char *section)
{
    int k;
    if (section == NULL) return NULL;
    for (k = 0; k < PZ_NSECTIONS; k++)
        if (strcmp(section, pz_sections[k].section) == 0)
            return pz_sections[k].owner;
    return NULL;
}

int pz_edit_distance(const char *a, const char *b)
{
    enum { MAXL = 255 };
    int row[MAXL + 1], i, j;
    size_t la = strlen(a), lb = strlen(b);
    if (la > MAXL || lb > MAXL) return (int)(la > lb ? la : lb);
    for (j = 0; j <= (int)lb; j++) row[j] = j;            /* d(0, j) = j */
    for (i = 1; i <= (int)la; i++) {
        int diag = row[0];                                /* d(i-1, j-1) */
        row[0] = i;
        for (j = 1; j <= (int)lb; j++) {
            int up = row[j];                              /* d(i-1, j)   */
            int best = diag + (a[i - 1] != b[j - 1]);     /* substitute  */
            if (up + 1 < best) best = up + 1;             /* delete      */
            if (row[j - 1] + 1 < best) best = row[j - 1] + 1; /* insert  */
            diag = up;
            row[j] = best;
        }
    }
    return row[lb];
}

/* ---- concrete paths and patterns --------------------------------------- */

enum { SEG_KEY = 0, SEG_INDEX = 1, SEG_ANY = 2 };

typedef struct cpath {
    int n;
    const char *s[PZ_CASE_MAXSEG];   /* segment text (not NUL-terminated)  */
    size_t len[PZ_CASE_MAXSEG];
    int kind[PZ_CASE_MAXSEG];        /* SEG_KEY, SEG_INDEX (walker) or
                                        SEG_ANY (from a dotted string)     */
    char idx[PZ_CASE_MAXSEG][16];    /* storage for index segments         */
} cpath;

/* Split dotted into p (segments point into dotted).  0 on success. */
static int cpath_parse(cpath *p, const char *dotted)
{
    const char *q;
    p->n = 0;
    if (dotted == NULL || *dotted == '\0') return -1;
    for (;;) {
        if (p->n == PZ_CASE_MAXSEG) return -1;
        q = strchr(dotted, '.');
        p->s[p->n] = dotted;
        p->len[p->n] = q ? (size_t)(q - dotted) : strlen(dotted);
        p->kind[p->n] = SEG_ANY;
        if (p->len[p->n] == 0) return -1;
        p->n++;
        if (q == NULL) return 0;
        dotted = q + 1;
    }
}

static int all_digits(const char *s, size_t n)
{
    size_t k;
    if (n == 0) return 0;
    for (k = 0; k < n; k++)
        if (s[k] < '0' || s[k] > '9') return 0;
    return 1;
}

/* Does pattern component (c, cn) match segment k of p? */
static int comp_match(const char *c, size_t cn, const cpath *p, int k)
{
    if (cn == 1 && c[0] == '*') return p->kind[k] != SEG_INDEX;
    if (cn == 2 && c[0] == '[' && c[1] == ']')
        return p->kind[k] == SEG_INDEX ||
               (p->kind[k] == SEG_ANY && all_digits(p->s[k], p->len[k]));
    return p->kind[k] != SEG_INDEX && cn == p->len[k] &&
           memcmp(c, p->s[k], cn) == 0;
}

/* Match the first p->n components of pattern pat against p.  Returns 1 when
 * pat has at least p->n components and they match; *npat gets the number
 * of components of pat, *lits the literal matches, and (next, nextlen) the
 * component after the first p->n (if any). */
static int pat_match(const char *pat, const cpath *p, int *npat, int *lits,
                     const char **next, size_t *nextlen)
{
    const char *c = pat, *q;
    int k = 0, ok = 1;
    *npat = 0;
    *lits = 0;
    *next = NULL;
    *nextlen = 0;
    for (;;) {
        size_t cn;
        q = strchr(c, '.');
        cn = q ? (size_t)(q - c) : strlen(c);
        if (k < p->n) {
            if (!comp_match(c, cn, p, k)) ok = 0;
            else if (!((cn == 1 && c[0] == '*') ||
                       (cn == 2 && c[0] == '[')))
                (*lits)++;
        } else if (k == p->n) {
            *next = c;
            *nextlen = cn;
        }
        k++;
        if (q == NULL) break;
        c = q + 1;
    }
    *npat = k;
    return ok && k >= p->n;
}

static const char *last_comp(const char *pat)
{
    const char *q = strrchr(pat, '.');
    return q ? q + 1 : pat;
}

static int is_wild(const char *c, size_t n)
{
    return (n == 1 && c[0] == '*') || (n == 2 && c[0] == '[' && c[1] == ']');
}

/* "a.b[2].c" for messages. */
static const char *cpath_str(const cpath *p, char *buf, size_t size)
{
    size_t k = 0;
    int i;
    buf[0] = '\0';
    for (i = 0; i < p->n && k + 1 < size; i++) {
        int w;
        if (p->kind[i] == SEG_INDEX)
            w = snprintf(buf + k, size - k, "[%.*s]", (int)p->len[i], p->s[i]);
        else
            w = snprintf(buf + k, size - k, "%s%.*s", i > 0 ? "." : "",
                         (int)p->len[i], p->s[i]);
        if (w < 0) break;
        k += (size_t)w;
        if (k >= size) k = size - 1;
    }
    return buf;
}

/* ---- the registry ------------------------------------------------------- */

typedef struct reg_tab {
    const char *stage;
    const pz_keydef *defs;
    int ndefs;
} reg_tab;

struct pz_registry {
    int n, cap;
    reg_tab *tabs;
};

int pz_registry_new(pz_ctx *c, pz_registry **r)
{
    *r = (pz_registry *)pz_calloc(c, 1, sizeof(pz_registry));
    return *r == NULL ? PZ_ERR_NOMEM : PZ_OK;
}

void pz_registry_free(pz_ctx *c, pz_registry **r)
{
    if (r == NULL || *r == NULL) return;
    pz_free(c, (*r)->tabs);
    pz_free(c, *r);
    *r = NULL;
}

int pz_registry_has_stage(const pz_registry *r, const char *stage)
{
    int k;
    if (r == NULL || stage == NULL) return 0;
    for (k = 0; k < r->n; k++)
        if (strcmp(r->tabs[k].stage, stage) == 0) return 1;
    return 0;
}

const pz_keydef *pz_registry_get(const pz_registry *r, int k,
                                 const char **stage)
{
    int t;
    if (r == NULL || k < 0) return NULL;
    for (t = 0; t < r->n; t++) {
        if (k < r->tabs[t].ndefs) {
            if (stage != NULL) *stage = r->tabs[t].stage;
            return &r->tabs[t].defs[k];
        }
        k -= r->tabs[t].ndefs;
    }
    return NULL;
}

/* Best definition for the concrete path p: same number of components,
 * most literal matches, first registered. */
static const pz_keydef *reg_find(const pz_registry *r, const cpath *p)
{
    const pz_keydef *best = NULL, *d;
    int k = 0, bestlits = -1, npat, lits;
    const char *nx;
    size_t nxl;
    while ((d = pz_registry_get(r, k++, NULL)) != NULL) {
        if (pat_match(d->path, p, &npat, &lits, &nx, &nxl) && npat == p->n &&
            lits > bestlits) {
            best = d;
            bestlits = lits;
        }
    }
    return best;
}

/* Is p a proper prefix of a pattern?  Returns 0, or the kind the node at p
 * must have: PZ_Y_MAP + 1 or PZ_Y_SEQ + 1. */
static int reg_prefix(const pz_registry *r, const cpath *p)
{
    const pz_keydef *d;
    int k = 0, npat, lits;
    const char *nx;
    size_t nxl;
    while ((d = pz_registry_get(r, k++, NULL)) != NULL) {
        if (pat_match(d->path, p, &npat, &lits, &nx, &nxl) && npat > p->n)
            return (nxl == 2 && nx[0] == '[') ? PZ_Y_SEQ + 1 : PZ_Y_MAP + 1;
    }
    return 0;
}

const pz_keydef *pz_registry_find(const pz_registry *r, const char *path)
{
    cpath p;
    if (r == NULL || cpath_parse(&p, path) != 0) return NULL;
    return reg_find(r, &p);
}

/* ---- values against definitions ---------------------------------- */

static int range_has_lo(const pz_keydef *d)
{
    if (d->min == 0 && d->max == 0) return d->min_open;
    return d->min > -HUGE_VAL;
}

static int range_has_hi(const pz_keydef *d)
{
    if (d->min == 0 && d->max == 0) return 0;
    return d->max < HUGE_VAL;
}

/* "must be > 0", "must be in [0, 1]" */
static const char *range_text(const pz_keydef *d, char *buf, size_t size)
{
    int lo = range_has_lo(d), hi = range_has_hi(d);
    if (lo && hi)
        snprintf(buf, size, "must be in %c%.10g, %.10g]",
                 d->min_open ? '(' : '[', d->min, d->max);
    else if (lo)
        snprintf(buf, size, "must be %s %.10g", d->min_open ? ">" : ">=",
                 d->min);
    else if (hi)
        snprintf(buf, size, "must be <= %.10g", d->max);
    else
        snprintf(buf, size, "any value");
    return buf;
}

static int range_check(pz_ctx *c, const char *fn, const pz_ydoc *doc,
                       const pz_ynode *n,
                       const pz_keydef *d, const char *what, double v)
{
    char w[PZ_WHERE_LEN], rt[128];
    int bad = 0;
    if (range_has_lo(d) && (d->min_open ? !(v > d->min) : !(v >= d->min)))
        bad = 1;
    if (range_has_hi(d) && !(v <= d->max)) bad = 1;
    if (!bad) return PZ_OK;
    return PZ_ERROR_FN(c, PZ_ERR_INPUT, fn,
                       "%s: %s = %.60s is out of range: %s",
                    pz_ynode_where(doc, n, w, sizeof(w)), what,
                    n->kind == PZ_Y_SCALAR ? n->str : "?",
                    range_text(d, rt, sizeof(rt)));
}

static const char *kind_name(pz_ykind k)
{
    return k == PZ_Y_MAP ? "a mapping" : k == PZ_Y_SEQ ? "a sequence"
                                                       : "a scalar";
}

static int want_kind(pz_ctx *c, const char *fn, const pz_ydoc *doc,
                     const pz_ynode *n,
                     const char *what, pz_ykind k, const char *a)
{
    char w[PZ_WHERE_LEN];
    if (n->kind == k) return PZ_OK;
    return PZ_ERROR_FN(c, PZ_ERR_INPUT, fn, "%s: %s must be %s, not %s",
                    pz_ynode_where(doc, n, w, sizeof(w)), what, a,
                    kind_name(n->kind));
}

static int check_string(pz_ctx *c, const char *fn, const pz_ydoc *doc,
                        const pz_ynode *n,
                        const char *what)
{
    char w[PZ_WHERE_LEN];
    int st = want_kind(c, fn, doc, n, what, PZ_Y_SCALAR, "a string");
    if (st != PZ_OK) return st;
    if (!n->quoted && n->str[0] == '\0')
        return PZ_ERROR_FN(c, PZ_ERR_INPUT, fn,
                           "%s: %s has no value (must be a "
                        "string)", pz_ynode_where(doc, n, w, sizeof(w)), what);
    return PZ_OK;
}

/* Check node n (at path 'what') against definition d. */
static int check_value(pz_ctx *c, const char *fn, const pz_ydoc *doc,
                       const pz_keydef *d,
                       const char *what, const pz_ynode *n)
{
    char item[PZ_PATH_LEN + 16];
    double v;
    long l;
    int b, k, st = PZ_OK;
    switch (d->type) {
    case PZ_KEY_REAL:
        if ((st = pz_ynode_real(c, doc, n, what, &v)) != PZ_OK) return st;
        return range_check(c, fn, doc, n, d, what, v);
    case PZ_KEY_INT:
        if ((st = pz_ynode_int(c, doc, n, what, &l)) != PZ_OK) return st;
        return range_check(c, fn, doc, n, d, what, (double)l);
    case PZ_KEY_BOOL:
        return pz_ynode_bool(c, doc, n, what, &b);
    case PZ_KEY_STRING:
        return check_string(c, fn, doc, n, what);
    case PZ_KEY_REALS:
    case PZ_KEY_STRINGS:
        st = want_kind(c, fn, doc, n, what, PZ_Y_SEQ,
                       d->type == PZ_KEY_REALS ? "a sequence of numbers"
                                               : "a sequence of strings");
        for (k = 0; st == PZ_OK && k < n->n; k++) {
            snprintf(item, sizeof(item), "%s[%d]", what, k);
            if (d->type == PZ_KEY_STRINGS) {
                st = check_string(c, fn, doc, n->vals[k], item);
            } else {
                st = pz_ynode_real(c, doc, n->vals[k], item, &v);
                if (st == PZ_OK)
                    st = range_check(c, fn, doc, n->vals[k], d, item, v);
            }
        }
        return st;
    case PZ_KEY_MAP:
        return want_kind(c, fn, doc, n, what, PZ_Y_MAP, "a mapping");
    case PZ_KEY_LIST:
        return want_kind(c, fn, doc, n, what, PZ_Y_SEQ, "a sequence");
    case PZ_KEY_ANY:
        return PZ_OK;
    }
    return PZ_ERROR_FN(c, PZ_ERR_INTERNAL, fn, "%s: bad key type %d", what,
                    (int)d->type);
}

/* Validate one definition of a stage table (PZ_ERR_INTERNAL). */
static int def_validate(pz_ctx *c, const char *stage, const pz_keydef *d)
{
    cpath p;
    char sec[128];
    const char *lc;
    if (d->path == NULL || cpath_parse(&p, d->path) != 0)
        return PZ_ERROR(c, PZ_ERR_INTERNAL,
                        "stage '%s': malformed key path '%s'", stage,
                        d->path ? d->path : "(null)");
    snprintf(sec, sizeof(sec), "%.*s", (int)p.len[0], p.s[0]);
    if (is_wild(p.s[0], p.len[0]) || pz_section_owner(sec) == NULL)
        return PZ_ERROR(c, PZ_ERR_INTERNAL,
                        "stage '%s': key '%s' is in no known section", stage,
                        d->path);
    if ((int)d->type < (int)PZ_KEY_REAL || (int)d->type > (int)PZ_KEY_LIST)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "stage '%s': key '%s': bad type",
                        stage, d->path);
    if (!(d->min == 0 && d->max == 0) && !(d->min <= d->max))
        return PZ_ERROR(c, PZ_ERR_INTERNAL,
                        "stage '%s': key '%s': min > max", stage, d->path);
    lc = last_comp(d->path);
    if (d->required && is_wild(lc, strlen(lc)))
        return PZ_ERROR(c, PZ_ERR_INTERNAL,
                        "stage '%s': key '%s': a wildcard cannot be required",
                        stage, d->path);
    if (d->dflt != NULL && d->type != PZ_KEY_STRING) {
        /* parse and check the default in a scratch context, so that a
         * bad table is reported as the internal error it is */
        pz_ctx t;
        pz_ynode *n = NULL;
        int st;
        pz_ctx_init(&t);
        st = pz_yaml_load_value(&t, "default", d->dflt, &n);
        if (st == PZ_OK) st = check_value(&t, "default", NULL, d, d->path, n);
        pz_ynode_free(&t, n);
        if (st == PZ_ERR_NOMEM) return PZ_ERROR(c, PZ_ERR_NOMEM, "%s", t.msg);
        if (st != PZ_OK)
            return PZ_ERROR(c, PZ_ERR_INTERNAL,
                            "stage '%s': key '%s': bad default '%s': %s",
                            stage, d->path, d->dflt, t.msg);
    }
    return PZ_OK;
}

int pz_registry_add(pz_ctx *c, pz_registry *r, const char *stage,
                    const pz_keydef *defs, int ndefs)
{
    int k, st;
    if (r == NULL || stage == NULL || (defs == NULL && ndefs > 0) ||
        ndefs < 0)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "bad arguments");
    if (pz_registry_has_stage(r, stage))
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "stage '%s' registered twice",
                        stage);
    for (k = 0; k < ndefs; k++) {
        const pz_keydef *prev;
        if ((st = def_validate(c, stage, &defs[k])) != PZ_OK) return st;
        /* Two stages may read the same key (hardware.* is read by codegen
         * and sim); they must then declare it identically, so that the
         * default and range a user sees do not depend on the stage. */
        prev = pz_registry_find(r, defs[k].path);
        if (prev != NULL && strcmp(prev->path, defs[k].path) == 0 &&
            (prev->type != defs[k].type || prev->min != defs[k].min ||
             prev->max != defs[k].max || prev->min_open != defs[k].min_open ||
             prev->required != defs[k].required ||
             strcmp(prev->unit ? prev->unit : "",
                    defs[k].unit ? defs[k].unit : "") != 0 ||
             strcmp(prev->dflt ? prev->dflt : "",
                    defs[k].dflt ? defs[k].dflt : "") != 0))
            return PZ_ERROR(c, PZ_ERR_INTERNAL,
                            "key %s is declared by stage '%s' unlike an "
                            "earlier stage's declaration (type, unit, "
                            "default, range must agree)", defs[k].path,
                            stage);
    }
    if (r->n == r->cap) {
        int cap = r->cap < 8 ? 8 : 2 * r->cap;
        reg_tab *t = (reg_tab *)pz_realloc(c, r->tabs, (size_t)cap,
                                           sizeof(reg_tab));
        if (t == NULL) return PZ_ERR_NOMEM;
        r->tabs = t;
        r->cap = cap;
    }
    r->tabs[r->n].stage = stage;
    r->tabs[r->n].defs = defs;
    r->tabs[r->n].ndefs = ndefs;
    r->n++;
    return PZ_OK;
}

/* ---- loading and overrides ---------------------------------------------- */

void pz_case_free(pz_ctx *c, pz_case **cs)
{
    pz_case *s;
    int k;
    if (cs == NULL || *cs == NULL) return;
    s = *cs;
    pz_ydoc_free(c, &s->doc);
    for (k = 0; k < s->noverrides; k++) {
        if (s->overrides != NULL) pz_free(c, s->overrides[k]);
        if (s->origins != NULL) pz_free(c, s->origins[k]);
    }
    pz_free(c, s->overrides);
    pz_free(c, s->origins);
    pz_free(c, s->path);
    pz_free(c, s->dir);
    pz_free(c, s->name);
    pz_free(c, s);
    *cs = NULL;
}

/* dir and name of cs->path */
static int case_names(pz_ctx *c, pz_case *cs)
{
    const char *p = cs->path, *slash = strrchr(p, '/'), *base, *dot;
    base = slash ? slash + 1 : p;
    if (slash == NULL)
        cs->dir = pz_strdup(c, ".");
    else if (slash == p)
        cs->dir = pz_strdup(c, "/");
    else
        cs->dir = pz_asprintf(c, "%.*s", (int)(slash - p), p);
    dot = strrchr(base, '.');
    if (dot == NULL || dot == base) dot = base + strlen(base);
    cs->name = pz_asprintf(c, "%.*s", (int)(dot - base), base);
    return (cs->dir == NULL || cs->name == NULL) ? PZ_ERR_NOMEM : PZ_OK;
}

/* Apply override k of cs. */
static int case_override(pz_ctx *c, pz_case *cs, int k)
{
    const char *ov = cs->overrides[k], *origin = cs->origins[k];
    const char *eq = strchr(ov, '=');
    char *key = NULL, *p, *dot, w[PZ_WHERE_LEN];
    pz_ynode *val = NULL, *cur = cs->doc->root, *next;
    int st = PZ_OK, i;
    if (eq == NULL)
        return PZ_ERROR_FN(c, PZ_ERR_INPUT, LOAD_FN,
                        "%s: no '=' (write --set section.key=value)", origin);
    if (eq == ov)
        return PZ_ERROR_FN(c, PZ_ERR_INPUT, LOAD_FN,
                        "%s: empty key (write --set section.key=value)",
                        origin);
    key = pz_asprintf(c, "%.*s", (int)(eq - ov), ov);
    if (key == NULL) return PZ_ERR_NOMEM;
    if (key[0] == '.' || key[strlen(key) - 1] == '.' ||
        strstr(key, "..") != NULL) {
        st = PZ_ERROR_FN(c, PZ_ERR_INPUT, LOAD_FN,
                         "%s: empty component in key '%s'",
                      origin, key);
        goto done;
    }
    if ((st = pz_yaml_load_value(c, origin, eq + 1, &val)) != PZ_OK)
        goto done;
    /* walk the parent path, creating mappings (split at the last dot) */
    p = key;
    while ((dot = strchr(p, '.')) != NULL) {
        *dot = '\0';
        next = pz_ynode_at(cur, p);
        if (next == NULL && cur->kind == PZ_Y_MAP) {
            next = pz_ynode_new_map(c);
            if (next == NULL) {
                st = PZ_ERR_NOMEM;
                goto done;
            }
            next->origin = origin;
            if ((st = pz_ymap_set(c, cur, p, next)) != PZ_OK) goto done;
            cur->keys[cur->n - 1]->origin = origin;
        } else if (next == NULL) {
            if (p > key) p[-1] = '\0';      /* key: the parent path */
            st = PZ_ERROR_FN(c, PZ_ERR_INPUT, LOAD_FN,
                             "%s: '%s' has no item %s (%s)",
                          origin, key, p,
                          pz_ynode_where(cs->doc, cur, w, sizeof(w)));
            goto done;
        } else if (next->kind == PZ_Y_SCALAR) {
            st = PZ_ERROR_FN(c, PZ_ERR_INPUT, LOAD_FN,
                          "%s: '%s' is not a mapping (%s)", origin, key,
                          pz_ynode_where(cs->doc, next, w, sizeof(w)));
            goto done;
        }
        *dot = '.';
        cur = next;
        p = dot + 1;
    }
    if (cur->kind == PZ_Y_MAP) {
        int had = pz_ymap_get(cur, p) != NULL;
        st = pz_ymap_set(c, cur, p, val);
        val = NULL;
        if (st == PZ_OK && !had) cur->keys[cur->n - 1]->origin = origin;
        goto done;
    }
    /* a sequence item: replace it */
    next = pz_ynode_at(cur, p);
    for (i = 0; next != NULL && i < cur->n; i++) {
        if (cur->vals[i] == next) {
            pz_ynode_free(c, next);
            cur->vals[i] = val;
            val = NULL;
            goto done;
        }
    }
    p[-1] = '\0';
    st = PZ_ERROR_FN(c, PZ_ERR_INPUT, LOAD_FN,
                     "%s: '%s' is a sequence with no item %s "
                  "(%s)", origin, key, p,
                  pz_ynode_where(cs->doc, cur, w, sizeof(w)));
done:
    pz_ynode_free(c, val);
    pz_free(c, key);
    return st;
}

int pz_case_load(pz_ctx *c, const char *path, const char *const *overrides,
                 int noverrides, pz_case **cs)
{
    pz_case *s = NULL;
    char w[PZ_WHERE_LEN];
    int st = PZ_OK, k;
    *cs = NULL;
    if (path == NULL || noverrides < 0 || (noverrides > 0 && !overrides))
        return PZ_ERROR_FN(c, PZ_ERR_INTERNAL, LOAD_FN, "bad arguments");
    s = (pz_case *)pz_calloc(c, 1, sizeof(pz_case));
    if (s == NULL) return PZ_ERR_NOMEM;
    s->path = pz_strdup(c, path);
    if (s->path == NULL || (st = case_names(c, s)) != PZ_OK) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    if ((st = pz_yaml_load_file(c, path, &s->doc)) != PZ_OK) goto done;
    if (s->doc->root->kind != PZ_Y_MAP) {
        st = PZ_ERROR_FN(c, PZ_ERR_INPUT, LOAD_FN,
                      "%s: a case file is a mapping of sections, not %s",
                      pz_ynode_where(s->doc, s->doc->root, w, sizeof(w)),
                      kind_name(s->doc->root->kind));
        goto done;
    }
    if (noverrides > 0) {
        s->overrides = (char **)pz_calloc(c, (size_t)noverrides,
                                          sizeof(char *));
        s->origins = (char **)pz_calloc(c, (size_t)noverrides,
                                        sizeof(char *));
        if (s->overrides == NULL || s->origins == NULL) {
            st = PZ_ERR_NOMEM;
            goto done;
        }
        s->noverrides = noverrides;
        for (k = 0; k < noverrides; k++) {
            const char *ov = overrides[k] ? overrides[k] : "";
            s->overrides[k] = pz_strdup(c, ov);
            s->origins[k] = pz_asprintf(c, "--set %s", ov);
            if (s->overrides[k] == NULL || s->origins[k] == NULL) {
                st = PZ_ERR_NOMEM;
                goto done;
            }
        }
        for (k = 0; k < noverrides; k++)
            if ((st = case_override(c, s, k)) != PZ_OK) goto done;
    }
done:
    if (st != PZ_OK) pz_case_free(c, &s);
    *cs = s;
    return st;
}

/* ---- checking ------------------------------------------------------ */

typedef struct walker {
    pz_ctx *c;
    const pz_case *cs;
    const pz_registry *r;
    cpath p;
} walker;

static int walk_node(walker *w, const pz_ynode *n, const pz_ynode *at);

static int push_key(walker *w, const char *s)
{
    if (w->p.n == PZ_CASE_MAXSEG) return -1;
    w->p.s[w->p.n] = s;
    w->p.len[w->p.n] = strlen(s);
    w->p.kind[w->p.n] = SEG_KEY;
    w->p.n++;
    return 0;
}

static int push_index(walker *w, int i)
{
    if (w->p.n == PZ_CASE_MAXSEG) return -1;
    snprintf(w->p.idx[w->p.n], sizeof(w->p.idx[0]), "%d", i);
    w->p.s[w->p.n] = w->p.idx[w->p.n];
    w->p.len[w->p.n] = strlen(w->p.idx[w->p.n]);
    w->p.kind[w->p.n] = SEG_INDEX;
    w->p.n++;
    return 0;
}

/* The unknown key at the end of w->p (node key): the closest literal key
 * allowed at this level, or the list of them. */
static int unknown_key(walker *w, const pz_ynode *key)
{
    char where[PZ_WHERE_LEN], path[PZ_PATH_LEN], hint[512] = "";
    const char *best = NULL, *known[16];
    size_t bestlen = 0, klen[16], hk = 0;
    int bestd = 1 << 30, nknown = 0, k = 0, npat, lits, i;
    const pz_keydef *d;
    const char *nx;
    size_t nxl;
    cpath parent = w->p;
    parent.n--;
    while ((d = pz_registry_get(w->r, k++, NULL)) != NULL) {
        char cand[256];
        int dist;
        if (!pat_match(d->path, &parent, &npat, &lits, &nx, &nxl) ||
            nx == NULL || is_wild(nx, nxl) || nxl >= sizeof(cand))
            continue;
        for (i = 0; i < nknown; i++)
            if (klen[i] == nxl && memcmp(known[i], nx, nxl) == 0) break;
        if (i < nknown) continue;
        if (nknown < 16) {
            known[nknown] = nx;
            klen[nknown++] = nxl;
        }
        snprintf(cand, sizeof(cand), "%.*s", (int)nxl, nx);
        dist = pz_edit_distance(key->str, cand);
        if (dist < bestd) {
            bestd = dist;
            best = nx;
            bestlen = nxl;
        }
    }
    if (best != NULL &&
        bestd <= (int)((strlen(key->str) > bestlen ? strlen(key->str)
                                                   : bestlen) + 1) / 2) {
        snprintf(hint, sizeof(hint), "; did you mean '%.*s'?", (int)bestlen,
                 best);
    } else if (nknown > 0) {
        hk = (size_t)snprintf(hint, sizeof(hint), "; known keys here:");
        for (i = 0; i < nknown && hk < sizeof(hint); i++) {
            int m = snprintf(hint + hk, sizeof(hint) - hk, "%s %.*s",
                             i > 0 ? "," : "", (int)klen[i], known[i]);
            if (m < 0) break;
            hk += (size_t)m;
        }
    }
    return PZ_ERROR_FN(w->c, PZ_ERR_INPUT, CHECK_FN,
                    "%s: unknown key '%s' in section '%.*s'%s",
                    pz_ynode_where(w->cs->doc, key, where, sizeof(where)),
                    cpath_str(&w->p, path, sizeof(path)), (int)w->p.len[0],
                    w->p.s[0], hint);
}

/* Required keys of the mapping m at w->p (at: the node that names it). */
static int walk_required(walker *w, const pz_ynode *m, const pz_ynode *at)
{
    const pz_keydef *d;
    int k = 0, npat, lits;
    const char *nx;
    size_t nxl;
    while ((d = pz_registry_get(w->r, k++, NULL)) != NULL) {
        char name[256], where[PZ_WHERE_LEN], path[PZ_PATH_LEN];
        if (!d->required ||
            !pat_match(d->path, &w->p, &npat, &lits, &nx, &nxl) ||
            npat != w->p.n + 1 || nxl >= sizeof(name))
            continue;
        snprintf(name, sizeof(name), "%.*s", (int)nxl, nx);
        if (pz_ymap_get(m, name) == NULL)
            return PZ_ERROR_FN(w->c, PZ_ERR_INPUT, CHECK_FN,
                            "%s: missing required key '%s.%s'",
                            pz_ynode_where(w->cs->doc, at, where,
                                           sizeof(where)),
                            cpath_str(&w->p, path, sizeof(path)), name);
    }
    return PZ_OK;
}

static int walk_map(walker *w, const pz_ynode *m, const pz_ynode *at)
{
    char where[PZ_WHERE_LEN];
    int k, st;
    for (k = 0; k < m->n; k++) {
        const pz_ynode *key = m->keys[k];
        if (strchr(key->str, '.') != NULL)
            return PZ_ERROR_FN(w->c, PZ_ERR_INPUT, CHECK_FN,
                            "%s: key '%.80s' contains '.', which separates "
                            "the components of key paths",
                            pz_ynode_where(w->cs->doc, key, where,
                                           sizeof(where)), key->str);
        if (push_key(w, key->str) != 0)
            return PZ_ERROR_FN(w->c, PZ_ERR_INPUT, CHECK_FN,
                               "%s: nesting too deep",
                            pz_ynode_where(w->cs->doc, key, where,
                                           sizeof(where)));
        if (reg_find(w->r, &w->p) != NULL || reg_prefix(w->r, &w->p))
            st = walk_node(w, m->vals[k], key);
        else
            st = unknown_key(w, key);
        w->p.n--;
        if (st != PZ_OK) return st;
    }
    return walk_required(w, m, at);
}

static int walk_seq(walker *w, const pz_ynode *s)
{
    char where[PZ_WHERE_LEN];
    int k, st = PZ_OK;
    for (k = 0; k < s->n && st == PZ_OK; k++) {
        if (push_index(w, k) != 0)
            return PZ_ERROR_FN(w->c, PZ_ERR_INPUT, CHECK_FN,
                               "%s: nesting too deep",
                            pz_ynode_where(w->cs->doc, s, where,
                                           sizeof(where)));
        if (reg_find(w->r, &w->p) != NULL || reg_prefix(w->r, &w->p))
            st = walk_node(w, s->vals[k], s->vals[k]);
        w->p.n--;
    }
    return st;
}

/* Node n at path w->p (a definition or an intermediate); at: its key. */
static int walk_node(walker *w, const pz_ynode *n, const pz_ynode *at)
{
    char path[PZ_PATH_LEN];
    const pz_keydef *d = reg_find(w->r, &w->p);
    int st, kind;
    cpath_str(&w->p, path, sizeof(path));
    if (d != NULL) {
        st = check_value(w->c, CHECK_FN, w->cs->doc, d, path, n);
        if (st != PZ_OK) return st;
        if (d->type == PZ_KEY_MAP) return walk_map(w, n, at);
        if (d->type == PZ_KEY_LIST) return walk_seq(w, n);
        return PZ_OK;
    }
    kind = reg_prefix(w->r, &w->p) - 1;
    if (kind == PZ_Y_SEQ) {
        st = want_kind(w->c, CHECK_FN, w->cs->doc, n, path, PZ_Y_SEQ,
                       "a sequence");
        return st != PZ_OK ? st : walk_seq(w, n);
    }
    st = want_kind(w->c, CHECK_FN, w->cs->doc, n, path, PZ_Y_MAP, "a mapping");
    return st != PZ_OK ? st : walk_map(w, n, at);
}

/* Does some registered definition live in section sec? */
static int section_declared(const pz_registry *r, const char *sec)
{
    cpath p;
    p.n = 1;
    p.s[0] = sec;
    p.len[0] = strlen(sec);
    p.kind[0] = SEG_KEY;
    return reg_find(r, &p) != NULL || reg_prefix(r, &p);
}

int pz_case_check(pz_ctx *c, pz_case *cs, const pz_registry *reg)
{
    walker w;
    char where[PZ_WHERE_LEN];
    const pz_ynode *root;
    const pz_keydef *d;
    int k, st = PZ_OK;
    if (cs == NULL || cs->doc == NULL || reg == NULL)
        return PZ_ERROR_FN(c, PZ_ERR_INTERNAL, CHECK_FN, "bad arguments");
    cs->reg = reg;
    root = cs->doc->root;
    memset(&w, 0, sizeof(w));
    w.c = c;
    w.cs = cs;
    w.r = reg;
    for (k = 0; k < root->n; k++) {
        const pz_ynode *key = root->keys[k], *val = root->vals[k];
        const char *sec = key->str, *owner = pz_section_owner(sec);
        pz_ynode_where(cs->doc, key, where, sizeof(where));
        if (owner == NULL) {
            const char *best = NULL;
            int i, bd = 1 << 30;
            for (i = 0; i < PZ_NSECTIONS; i++) {
                int dd = pz_edit_distance(sec, pz_sections[i].section);
                if (dd < bd) {
                    bd = dd;
                    best = pz_sections[i].section;
                }
            }
            return PZ_ERROR_FN(c, PZ_ERR_INPUT, CHECK_FN,
                            "%s: unknown section '%.80s'; did you mean "
                            "'%s'?", where, sec, best);
        }
        if (owner[0] != '\0' && !pz_registry_has_stage(reg, owner)) {
            PZ_WARN(c, "section '%s' (line %d) not checked: the %s stage is "
                    "not built", sec, key->line, owner);
            continue;
        }
        if (!section_declared(reg, sec)) {
            if (owner[0] == '\0') {             /* name, description */
                st = want_kind(c, CHECK_FN, cs->doc, val, sec, PZ_Y_SCALAR,
                               "a scalar");
                if (st != PZ_OK) return st;
            } else {
                PZ_WARN(c, "section '%s' (line %d) not checked: the %s "
                        "stage declares no keys in it", sec, key->line,
                        owner);
            }
            continue;
        }
        w.p.n = 0;
        push_key(&w, sec);
        if ((st = walk_node(&w, val, key)) != PZ_OK) return st;
    }
    /* required sections */
    for (k = 0; (d = pz_registry_get(reg, k, NULL)) != NULL; k++) {
        const char *owner;
        if (!d->required || strchr(d->path, '.') != NULL) continue;
        owner = pz_section_owner(d->path);
        if (owner != NULL && owner[0] != '\0' &&
            !pz_registry_has_stage(reg, owner))
            continue;
        if (pz_ymap_get(root, d->path) == NULL)
            return PZ_ERROR_FN(c, PZ_ERR_INPUT, CHECK_FN,
                            "%s: missing required section '%s'",
                            cs->doc->path, d->path);
    }
    return PZ_OK;
}

/* ---- getters ------------------------------------------------------------ */

/* The definition for path (of a type in mask) and its node (NULL: absent,
 * then the default must be used; d->dflt != NULL guaranteed). */
static int get_prep(pz_ctx *c, const pz_case *cs, const char *path,
                    unsigned mask, const char *fn, const pz_keydef **d,
                    const pz_ynode **n)
{
    char w[PZ_WHERE_LEN];
    *d = NULL;
    *n = NULL;
    if (cs == NULL || path == NULL)
        return PZ_ERROR_FN(c, PZ_ERR_INTERNAL, fn, "bad arguments");
    if (cs->reg == NULL)
        return PZ_ERROR_FN(c, PZ_ERR_INTERNAL, fn,
                        "'%s': call pz_case_check first", path);
    *d = pz_registry_find(cs->reg, path);
    if (*d == NULL)
        return PZ_ERROR_FN(c, PZ_ERR_INTERNAL, fn,
                        "'%s' is not a declared key (add it to the "
                        "stage's key table)", path);
    if (!(mask & (1u << (*d)->type)))
        return PZ_ERROR_FN(c, PZ_ERR_INTERNAL, fn,
                        "'%s' is declared with another type (%d)",
                        path, (int)(*d)->type);
    *n = pz_ynode_at(cs->doc->root, path);
    if (*n == NULL && (*d)->dflt == NULL)
        return PZ_ERROR_FN(c, PZ_ERR_INPUT, fn, "%s: missing %skey '%s'%s",
                        pz_case_where(cs, path, w, sizeof(w)),
                        (*d)->required ? "required " : "", path,
                        (*d)->required ? "" : " (it has no default)");
    return PZ_OK;
}

/* A scalar node on the stack holding a default text. */
static pz_ynode dflt_node(const pz_keydef *d)
{
    pz_ynode t;
    memset(&t, 0, sizeof(t));
    t.kind = PZ_Y_SCALAR;
    t.str = (char *)(uintptr_t)d->dflt;
    t.origin = "default";
    return t;
}

int pz_case_real(pz_ctx *c, const pz_case *cs, const char *path, double *v)
{
    const pz_keydef *d;
    const pz_ynode *n;
    pz_ynode t;
    int st = get_prep(c, cs, path,
                      (1u << PZ_KEY_REAL) | (1u << PZ_KEY_INT),
                      "pz_case_real", &d, &n);
    if (st != PZ_OK) return st;
    if (n == NULL) {
        t = dflt_node(d);
        n = &t;
    }
    if ((st = pz_ynode_real(c, cs->doc, n, path, v)) != PZ_OK) return st;
    return range_check(c, "pz_case_real", cs->doc, n, d, path, *v);
}

int pz_case_int(pz_ctx *c, const pz_case *cs, const char *path, long *v)
{
    const pz_keydef *d;
    const pz_ynode *n;
    pz_ynode t;
    int st = get_prep(c, cs, path, 1u << PZ_KEY_INT, "pz_case_int", &d, &n);
    if (st != PZ_OK) return st;
    if (n == NULL) {
        t = dflt_node(d);
        n = &t;
    }
    if ((st = pz_ynode_int(c, cs->doc, n, path, v)) != PZ_OK) return st;
    return range_check(c, "pz_case_int", cs->doc, n, d, path, (double)*v);
}

int pz_case_bool(pz_ctx *c, const pz_case *cs, const char *path, int *v)
{
    const pz_keydef *d;
    const pz_ynode *n;
    pz_ynode t;
    int st = get_prep(c, cs, path, 1u << PZ_KEY_BOOL, "pz_case_bool", &d,
                      &n);
    if (st != PZ_OK) return st;
    if (n == NULL) {
        t = dflt_node(d);
        n = &t;
    }
    return pz_ynode_bool(c, cs->doc, n, path, v);
}

int pz_case_string(pz_ctx *c, const pz_case *cs, const char *path,
                   const char **v)
{
    const pz_keydef *d;
    const pz_ynode *n;
    int st = get_prep(c, cs, path, 1u << PZ_KEY_STRING, "pz_case_string",
                      &d, &n);
    if (st != PZ_OK) return st;
    if (n == NULL) {
        *v = d->dflt;
        return PZ_OK;
    }
    st = check_string(c, "pz_case_string", cs->doc, n, path);
    if (st != PZ_OK) return st;
    *v = n->str;
    return PZ_OK;
}

int pz_case_reals(pz_ctx *c, const pz_case *cs, const char *path, double **v,
                  int *n)
{
    const pz_keydef *d;
    const pz_ynode *node;
    pz_ynode *tmp = NULL;
    double *x = NULL;
    int st, k;
    *v = NULL;
    *n = 0;
    st = get_prep(c, cs, path, 1u << PZ_KEY_REALS, "pz_case_reals", &d,
                  &node);
    if (st != PZ_OK) return st;
    if (node == NULL) {
        if ((st = pz_yaml_load_value(c, "default", d->dflt, &tmp)) != PZ_OK)
            return st;
        node = tmp;
    }
    st = check_value(c, "pz_case_reals", cs->doc, d, path, node);
    if (st != PZ_OK) goto done;
    x = (double *)pz_malloc(c, (size_t)node->n, sizeof(double));
    if (x == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (k = 0; k < node->n; k++) {
        st = pz_ynode_real(c, cs->doc, node->vals[k], path, &x[k]);
        if (st != PZ_OK) goto done;
    }
    *v = x;
    *n = node->n;
    x = NULL;
done:
    pz_free(c, x);
    pz_ynode_free(c, tmp);
    return st;
}

const pz_ynode *pz_case_node(const pz_case *cs, const char *path)
{
    if (cs == NULL || cs->doc == NULL) return NULL;
    return pz_ynode_at(cs->doc->root, path);
}

const char *pz_case_where(const pz_case *cs, const char *path, char *buf,
                          size_t size)
{
    char p[PZ_PATH_LEN];
    const pz_ynode *n = NULL;
    if (size == 0) return buf;
    if (cs == NULL || cs->doc == NULL) {
        snprintf(buf, size, "?");
        return buf;
    }
    snprintf(p, sizeof(p), "%s", path ? path : "");
    while (p[0] != '\0') {
        char *dot;
        n = pz_ynode_at(cs->doc->root, p);
        if (n != NULL) break;
        dot = strrchr(p, '.');
        if (dot == NULL) break;
        *dot = '\0';
    }
    return pz_ynode_where(cs->doc, n, buf, size);
}

char *pz_case_resolve(pz_ctx *c, const pz_case *cs, const char *relpath)
{
    size_t n;
    if (cs == NULL || relpath == NULL) {
        PZ_ERROR(c, PZ_ERR_INTERNAL, "bad arguments");
        return NULL;
    }
    if (relpath[0] == '/' || strcmp(cs->dir, ".") == 0)
        return pz_strdup(c, relpath);
    n = strlen(cs->dir);
    return pz_asprintf(c, "%s%s%s", cs->dir,
                       (n > 0 && cs->dir[n - 1] == '/') ? "" : "/", relpath);
}
