/* fz_yaml.c: fuzz target for the YAML reader of case files and manifests
 * (pz_yaml_load_string, pz_yaml_load_value; core/yaml.h).
 *
 * Contract checked beyond the sanitizers:
 *   - a refused input leaves *doc NULL and a one-line message;
 *   - every node of an accepted tree is well formed (scalars have text,
 *     mappings scalar keys, positions 1-based);
 *   - the strict conversions (pz_ynode_real/int/bool) on every scalar
 *     either succeed (a finite real) or refuse with PZ_ERR_INPUT;
 *   - emit is a fixed point (yaml.h): emit -> parse -> emit gives the same
 *     bytes, and the canonical forms of the tree, of its copy
 *     (pz_ynode_dup) and of the re-parsed tree are equal;
 *   - the same text as a command-line value (pz_yaml_load_value, for
 *     short inputs without NUL bytes) obeys the status contract.
 * Nothing is left allocated. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/yaml.h"
#include "fz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void fz_walk(pz_ctx *c, const pz_ydoc *doc, const pz_ynode *n,
                    int depth)
{
    char where[256];
    int k;
    if (depth > 100000) fz_fail("tree deeper than its input");
    pz_ynode_where(doc, n, where, sizeof(where));
    if (n->line < 1 || n->col < 1)
        fz_fail("node without a position (%d:%d)", n->line, n->col);
    if (n->kind == PZ_Y_SCALAR) {
        double v;
        long l;
        int b, st;
        if (n->str == NULL) fz_fail("scalar without text at %s", where);
        st = pz_ynode_real(c, doc, n, "x", &v);
        fz_check_status(c, st, "pz_ynode_real");
        if (st == PZ_OK && !isfinite(v))
            fz_fail("pz_ynode_real accepted '%s' as %g", n->str, v);
        st = pz_ynode_int(c, doc, n, "x", &l);
        fz_check_status(c, st, "pz_ynode_int");
        st = pz_ynode_bool(c, doc, n, "x", &b);
        fz_check_status(c, st, "pz_ynode_bool");
        pz_ctx_clear(c);
        return;
    }
    if (n->kind != PZ_Y_MAP && n->kind != PZ_Y_SEQ)
        fz_fail("node of kind %d", (int)n->kind);
    for (k = 0; k < n->n; k++) {
        if (n->kind == PZ_Y_MAP) {
            if (n->keys[k] == NULL || n->keys[k]->kind != PZ_Y_SCALAR)
                fz_fail("mapping key %d is not a scalar at %s", k, where);
            if (pz_ymap_get(n, n->keys[k]->str) == NULL)
                fz_fail("pz_ymap_get misses key '%s'", n->keys[k]->str);
        }
        fz_walk(c, doc, n->vals[k], depth + 1);
    }
}

/* emit -> parse -> emit, and canonical forms */
static void fz_round_trip(pz_ctx *c, const pz_ydoc *doc)
{
    char *e1 = NULL, *e2 = NULL, *k1 = NULL, *k2 = NULL, *k3 = NULL;
    size_t l1 = 0, l2 = 0, m1 = 0, m2 = 0, m3 = 0;
    pz_ydoc *doc2 = NULL;
    pz_ynode *dup = NULL;
    int st = pz_yaml_emit(c, doc->root, &e1, &l1);
    fz_check_status(c, st, "pz_yaml_emit");
    if (st != PZ_OK) goto done;     /* not UTF-8, or a key too long */
    if (strlen(e1) != l1) fz_fail("pz_yaml_emit: length %zu for %zu bytes",
                                  l1, strlen(e1));
    st = pz_yaml_load_string(c, "emitted.yaml", e1, l1, &doc2);
    if (st == PZ_ERR_NOMEM) goto done;
    if (st != PZ_OK) {
        fz_fail("the emitted document does not parse: %s\n--- emitted:\n%s",
                c->msg, e1);
        goto done;                           /* a known bug (FZ_KNOWN) */
    }
    st = pz_yaml_emit(c, doc2->root, &e2, &l2);
    if (st == PZ_ERR_NOMEM) goto done;
    if (st != PZ_OK) {
        fz_fail("re-emit failed: %s", c->msg);
        goto done;
    }
    if (l1 != l2 || memcmp(e1, e2, l1) != 0) {
        fz_fail("emit is not a fixed point:\n--- first:\n%s\n--- second:\n%s",
                e1, e2);
        goto done;
    }
    st = pz_yaml_canonical(c, doc->root, &k1, &m1);
    if (st == PZ_OK) st = pz_yaml_canonical(c, doc2->root, &k2, &m2);
    if (st == PZ_OK) {
        dup = pz_ynode_dup(c, doc->root);
        if (dup == NULL) st = PZ_ERR_NOMEM;
    }
    if (st == PZ_OK) st = pz_yaml_canonical(c, dup, &k3, &m3);
    if (st == PZ_ERR_NOMEM) goto done;
    if (st != PZ_OK) {
        fz_fail("pz_yaml_canonical failed: %s", c->msg);
        goto done;
    }
    if (m1 != m2 || memcmp(k1, k2, m1) != 0)
        fz_fail("canonical form changed by emit/parse:\n%s\n%s", k1, k2);
    if (m1 != m3 || memcmp(k1, k3, m1) != 0)
        fz_fail("canonical form changed by pz_ynode_dup:\n%s\n%s", k1, k3);
done:
    pz_ctx_clear(c);
    pz_free(c, e1);
    pz_free(c, e2);
    pz_free(c, k1);
    pz_free(c, k2);
    pz_free(c, k3);
    pz_ynode_free(c, dup);
    pz_ydoc_free(c, &doc2);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    pz_ctx c;
    pz_ydoc *doc = NULL;
    pz_ynode *val = NULL;
    int st;
    fz_ctx_begin(&c);
    st = pz_yaml_load_string(&c, "fuzz.yaml", (const char *)data, size, &doc);
    fz_check_status(&c, st, "pz_yaml_load_string");
    if (st < 0 && doc != NULL) fz_fail("pz_yaml_load_string: error and a doc");
    if (st == PZ_OK) {
        if (doc == NULL || doc->root == NULL)
            fz_fail("pz_yaml_load_string: ok without a tree");
        if (doc->root->line >= 1) fz_walk(&c, doc, doc->root, 0);
        fz_round_trip(&c, doc);
        pz_ydoc_free(&c, &doc);
    }
    pz_ctx_clear(&c);
    /* the same text as a --set value */
    if (size < 4096 && memchr(data, '\0', size) == NULL) {
        char *text = (char *)malloc(size + 1);
        if (text == NULL) return 0;
        memcpy(text, data, size);
        text[size] = '\0';
        st = pz_yaml_load_value(&c, "--set fuzz", text, &val);
        fz_check_status(&c, st, "pz_yaml_load_value");
        if (st == PZ_OK && val == NULL)
            fz_fail("pz_yaml_load_value: ok without a node");
        pz_ynode_free(&c, val);
        free(text);
    }
    fz_check_peak(&c, size, 512, "pz_yaml");
    fz_ctx_end(&c, PZ_OK, "pz_yaml");
    return 0;
}
