/* test_yaml.c: the YAML tree of core (core/yaml.h).
 *
 * Oracles: positions counted by hand in the literal inputs below (1-based
 * line and column of the first character of each node); round trips
 * (parse -> emit -> parse gives the same strings and kinds, emit -> parse ->
 * emit the same bytes); exact double round trip through new_real
 * (strtod(text) == v); every refusal asserted with status, words and the
 * line:col of the offending character.
 */
#include "pz_test.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/yaml.h"

static pz_ydoc *parse_ok(pz_ctx *c, const char *text)
{
    pz_ydoc *d = NULL;
    int st = pz_yaml_load_string(c, "t.yaml", text, strlen(text), &d);
    if (st != PZ_OK) fail_msg("parse failed (%d): %s", st, c->msg);
    assert_non_null(d);
    return d;
}

static void parse_bad(pz_ctx *c, const char *text, int want,
                      const char *words)
{
    pz_ydoc *d = (pz_ydoc *)1;
    int st = pz_yaml_load_string(c, "t.yaml", text, strlen(text), &d);
    assert_status_msg(c, st, want, words);
    assert_null(d);
    pz_ctx_clear(c);
}

/* Trees equal in kinds, strings, quoted bits and order. */
static int tree_equal(const pz_ynode *a, const pz_ynode *b)
{
    int k;
    if (a->kind != b->kind || a->n != b->n) return 0;
    if (a->kind == PZ_Y_SCALAR)
        return strcmp(a->str, b->str) == 0 &&
               (a->quoted != 0) == (b->quoted != 0);
    for (k = 0; k < a->n; k++) {
        if (a->kind == PZ_Y_MAP && strcmp(a->keys[k]->str, b->keys[k]->str))
            return 0;
        if (!tree_equal(a->vals[k], b->vals[k])) return 0;
    }
    return 1;
}

/* Trees equal in kinds, strings and order (quoted bits ignored). */
static int tree_same_text(const pz_ynode *a, const pz_ynode *b)
{
    int k;
    if (a->kind != b->kind || a->n != b->n) return 0;
    if (a->kind == PZ_Y_SCALAR) return strcmp(a->str, b->str) == 0;
    for (k = 0; k < a->n; k++) {
        if (a->kind == PZ_Y_MAP && strcmp(a->keys[k]->str, b->keys[k]->str))
            return 0;
        if (!tree_same_text(a->vals[k], b->vals[k])) return 0;
    }
    return 1;
}

static void test_positions(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *text = "# comment\n"
                       "a: 1\n"
                       "b:\n"
                       "  c: x y\n"
                       "  d: [1, 'two', \"3\"]\n"
                       "e:\n"
                       "  - {f: g}\n"
                       "  - h\n";
    pz_ydoc *d = parse_ok(c, text);
    pz_ynode *n;
    assert_int_equal(d->root->kind, PZ_Y_MAP);
    assert_int_equal(d->root->n, 3);
    n = pz_ymap_get(d->root, "a");
    assert_string_equal(n->str, "1");
    assert_int_equal(n->line, 2);
    assert_int_equal(n->col, 4);
    assert_int_equal(d->root->keys[0]->line, 2);
    assert_int_equal(d->root->keys[0]->col, 1);
    n = pz_ynode_at(d->root, "b.c");
    assert_string_equal(n->str, "x y");
    assert_int_equal(n->line, 4);
    assert_int_equal(n->col, 6);
    n = pz_ynode_at(d->root, "b.d");
    assert_int_equal(n->kind, PZ_Y_SEQ);
    assert_int_equal(n->line, 5);
    assert_int_equal(n->col, 6);
    assert_int_equal(n->n, 3);
    assert_false(n->vals[0]->quoted);
    assert_true(n->vals[1]->quoted);
    assert_string_equal(n->vals[1]->str, "two");
    assert_int_equal(n->vals[1]->col, 10);
    assert_true(n->vals[2]->quoted);
    n = pz_ynode_at(d->root, "e.0.f");
    assert_non_null(n);
    assert_string_equal(n->str, "g");
    assert_int_equal(n->line, 7);
    assert_int_equal(n->col, 9);
    n = pz_ynode_at(d->root, "e.1");
    assert_string_equal(n->str, "h");
    assert_int_equal(n->line, 8);
    assert_null(pz_ynode_at(d->root, "e.2"));
    assert_null(pz_ynode_at(d->root, "b.c.x"));
    assert_null(pz_ynode_at(d->root, "b..c"));
    {
        char w[64];
        assert_string_equal(
            pz_ynode_where(d, pz_ynode_at(d->root, "b.c"), w, sizeof(w)),
            "t.yaml:4:6");
    }
    pz_ydoc_free(c, &d);
    assert_null(d);
}

static void test_empty(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *texts[] = {"", "# only a comment\n", "---\n", "\n\n"};
    size_t k;
    for (k = 0; k < sizeof(texts) / sizeof(texts[0]); k++) {
        pz_ydoc *d = parse_ok(c, texts[k]);
        assert_int_equal(d->root->kind, PZ_Y_MAP);
        assert_int_equal(d->root->n, 0);
        pz_ydoc_free(c, &d);
    }
}

static void test_refusals(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    /* syntax: the flow sequence opened at 1:4 is not closed; libyaml
     * stops at the next line's ':' (2:2) */
    parse_bad(c, "a: [1, 2\nb: 3\n", PZ_ERR_INPUT,
              "t.yaml:2:2: |did not find expected ',' or ']'|line 1 column 4");
    /* a tab in the indentation, at 2:1 */
    parse_bad(c, "a:\n\tb: 1\n", PZ_ERR_INPUT,
              "t.yaml:2:1: |cannot start any token|a tab");
    /* the same after non-ASCII text (marks count characters) */
    parse_bad(c, "\xc3\xbc\xc3\xbc: 1\na:\n\tb: 1\n", PZ_ERR_INPUT,
              "t.yaml:3:1: |a tab");
    /* bad indentation */
    parse_bad(c, "a: 1\nb:\n  c: 2\n   d: 3\n", PZ_ERR_INPUT,
              "t.yaml:4:5: |mapping values are not allowed");
    parse_bad(c, "a: 1\nb: 2\na: 3\n", PZ_ERR_INPUT,
              "t.yaml:3:1: duplicate key 'a'|first at line 1 column 1");
    parse_bad(c, "m: {x: 1, x: 2}\n", PZ_ERR_INPUT,
              "t.yaml:1:11: duplicate key 'x'");
    parse_bad(c, "a: &x 1\nb: *x\n", PZ_ERR_INPUT,
              "t.yaml:1:4: anchors (&x) are not supported");
    parse_bad(c, "a: 1\nb: *x\n", PZ_ERR_INPUT, "t.yaml:2:4: |");
    parse_bad(c, "a: !!str 1\n", PZ_ERR_INPUT,
              "t.yaml:1:4: tags (tag:yaml.org,2002:str) are not supported");
    parse_bad(c, "a: !custom {b: 1}\n", PZ_ERR_INPUT, "t.yaml:1:4: tags");
    parse_bad(c, "? [a, b]\n: 1\n", PZ_ERR_INPUT,
              "t.yaml:1:3: a mapping key must be a scalar, not a sequence");
    parse_bad(c, "{[a]: 1}\n", PZ_ERR_INPUT,
              "t.yaml:1:2: a mapping key must be a scalar");
    parse_bad(c, "a: 1\n---\nb: 2\n", PZ_ERR_INPUT,
              "t.yaml:2:1: a second document");
    parse_bad(c, "a: \"x\\0y\"\n", PZ_ERR_INPUT, "t.yaml:1:4: a NUL");
    parse_bad(c, "a: 'unterminated\n", PZ_ERR_INPUT, "t.yaml:2:1: |quoted");
}

static void test_alias_message(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    /* an alias whose anchor is defined is refused at the anchor first;
     * an alias alone at its own position */
    pz_ydoc *d = NULL;
    int st = pz_yaml_load_string(c, "t.yaml", "- 1\n- *x\n", 9, &d);
    /* libyaml itself accepts an undefined alias in the event stream */
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "t.yaml:2:3: aliases (*x) are not supported");
    assert_null(d);
}

static void test_deep_nesting(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    char buf[1200];
    int k;
    for (k = 0; k < 500; k++) buf[k] = '[';
    for (k = 0; k < 500; k++) buf[500 + k] = ']';
    buf[1000] = '\0';
    parse_bad(c, buf, PZ_ERR_INPUT, "t.yaml:1:202: nesting deeper than 200");
}

static void test_file(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("yaml_file");
    char path[4200];
    pz_ydoc *d = NULL;
    int st;
    snprintf(path, sizeof(path), "%s/m.yaml", dir);
    pz_test_write(path, "x:\n  y: 2\n");
    st = pz_yaml_load_file(c, path, &d);
    assert_int_equal(st, PZ_OK);
    assert_string_equal(d->path, path);
    assert_string_equal(pz_ynode_at(d->root, "x.y")->str, "2");
    pz_ydoc_free(c, &d);
    snprintf(path, sizeof(path), "%s/missing.yaml", dir);
    st = pz_yaml_load_file(c, path, &d);
    assert_status_msg(c, st, PZ_ERR_INPUT, "missing.yaml: cannot open");
    assert_null(d);
    pz_ctx_clear(c);
    st = pz_yaml_load_file(c, dir, &d);
    assert_status_msg(c, st, PZ_ERR_INPUT, "cannot open: is a folder");
    pz_ctx_clear(c);
    snprintf(path, sizeof(path), "%s/bad.yaml", dir);
    pz_test_write(path, "a: 1\n b: 2\n");
    st = pz_yaml_load_file(c, path, &d);
    assert_status_msg(c, st, PZ_ERR_INPUT, "bad.yaml:2:3: ");
}

static void test_conversions(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_ydoc *d = parse_ok(c, "a: 1.5e3\n"
                             "b: '10'\n"
                             "c: 0x10\n"
                             "d: .inf\n"
                             "e: 1e999\n"
                             "f: -42\n"
                             "g: 2.5\n"
                             "h: 99999999999999999999\n"
                             "i: yes\n"
                             "j: maybe\n"
                             "k:\n"
                             "l: [1]\n"
                             "m: 1_000\n"
                             "n: nan\n");
    double v = 0;
    long l = 0;
    int b = -1, st;
    st = pz_ynode_real(c, d, pz_ymap_get(d->root, "a"), "a", &v);
    assert_int_equal(st, PZ_OK);
    assert_close(v, 1500.0, 0, 0);
    st = pz_ynode_real(c, d, pz_ymap_get(d->root, "b"), "b", &v);
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "t.yaml:2:4: b must be a number, not the quoted string");
    pz_ctx_clear(c);
    st = pz_ynode_real(c, d, pz_ymap_get(d->root, "c"), "c", &v);
    assert_status_msg(c, st, PZ_ERR_INPUT, "t.yaml:3:4: c must be a number");
    pz_ctx_clear(c);
    st = pz_ynode_real(c, d, pz_ymap_get(d->root, "d"), "d", &v);
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "t.yaml:4:4: d = .inf: only finite numbers");
    pz_ctx_clear(c);
    st = pz_ynode_real(c, d, pz_ymap_get(d->root, "e"), "e", &v);
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "t.yaml:5:4: e = 1e999 is not a finite number");
    pz_ctx_clear(c);
    st = pz_ynode_real(c, d, pz_ymap_get(d->root, "n"), "n", &v);
    assert_status_msg(c, st, PZ_ERR_INPUT, "t.yaml:14:4: n = nan: only finite");
    pz_ctx_clear(c);
    st = pz_ynode_real(c, d, pz_ymap_get(d->root, "m"), "m", &v);
    assert_status_msg(c, st, PZ_ERR_INPUT, "t.yaml:13:4: m must be a number");
    pz_ctx_clear(c);
    st = pz_ynode_real(c, d, pz_ymap_get(d->root, "l"), "l", &v);
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "t.yaml:12:4: l must be a number, not a sequence");
    pz_ctx_clear(c);
    st = pz_ynode_real(c, d, pz_ymap_get(d->root, "k"), "k", &v);
    assert_status_msg(c, st, PZ_ERR_INPUT, "k has no value");
    pz_ctx_clear(c);
    st = pz_ynode_int(c, d, pz_ymap_get(d->root, "f"), "f", &l);
    assert_int_equal(st, PZ_OK);
    assert_int_equal(l, -42);
    st = pz_ynode_int(c, d, pz_ymap_get(d->root, "g"), "g", &l);
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "t.yaml:7:4: g must be an integer, not '2.5'");
    pz_ctx_clear(c);
    st = pz_ynode_int(c, d, pz_ymap_get(d->root, "h"), "h", &l);
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "t.yaml:8:4: h = 99999999999999999999 is out of the "
                      "integer range");
    pz_ctx_clear(c);
    st = pz_ynode_bool(c, d, pz_ymap_get(d->root, "i"), "i", &b);
    assert_int_equal(st, PZ_OK);
    assert_int_equal(b, 1);
    st = pz_ynode_bool(c, d, pz_ymap_get(d->root, "j"), "j", &b);
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "t.yaml:10:4: j must be true or false, not 'maybe'");
    pz_ctx_clear(c);
    pz_ydoc_free(c, &d);
}

/* new_real writes the shortest exact decimal. */
static void test_real_exact(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const double vals[] = {0.0,     -0.0,     0.1,         1.0 / 3.0,
                           1e-300,  5e-324,   DBL_MAX,     -DBL_MIN,
                           9.573,   1.0e-3,   123456789.0, 2.0 / 3.0 * 1e17,
                           3.141592653589793, -1e22};
    size_t k;
    for (k = 0; k < sizeof(vals) / sizeof(vals[0]); k++) {
        pz_ynode *n = pz_ynode_new_real(c, vals[k]);
        double back = 0;
        assert_non_null(n);
        assert_false(n->quoted);
        assert_int_equal(pz_ynode_real(c, NULL, n, "v", &back), PZ_OK);
        assert_true(back == vals[k]);
        assert_true(signbit(back) == signbit(vals[k]));
        pz_ynode_free(c, n);
    }
    {
        pz_ynode *n = pz_ynode_new_real(c, 0.1);
        assert_string_equal(n->str, "0.1");
        pz_ynode_free(c, n);
        n = pz_ynode_new_real(c, 1.0 / 3.0);
        assert_string_equal(n->str, "0.3333333333333333");
        pz_ynode_free(c, n);
    }
    assert_null(pz_ynode_new_real(c, NAN));
    assert_int_equal(c->status, PZ_ERR_NUMERIC);
    pz_ctx_clear(c);
    assert_null(pz_ynode_new_real(c, INFINITY));
    pz_ctx_clear(c);
}

/* A built tree with awkward strings; emit, re-parse, compare, re-emit. */
static pz_ynode *awkward_tree(pz_ctx *c)
{
    static const char *const strs[] = {
        "", "10", "-5", "1e3", "yes", "no", "null", "~", "true", ".inf",
        "0x1F", "12:30", "a: b", "a:b", "- x", "-x", "#c", "a #c", "a#c",
        " lead", "trail ", "in side", "tab\there", "line\nbreak", "q\"uote",
        "back\\slash", "'single'", "[x]", "{y}", "a,b", "A2R [V]", "*star",
        "&amp", "!bang", "%pc", "@at", "`bt", "|pipe", ">gt", "?q", "---",
        "...", "u\xc3\xbc", "\x01\x7f", "\xe2\x80\xa8sep", "\xc2\x85nel",
        "\xef\xbb\xbf" "bom", "0123456789abcdef", "0123456701234567", "=",
        "<<", ":", "-"};
    pz_ynode *root = pz_ynode_new_map(c), *seq, *m;
    size_t k;
    char key[32];
    assert_non_null(root);
    for (k = 0; k < sizeof(strs) / sizeof(strs[0]); k++) {
        snprintf(key, sizeof(key), "s%02zu", k);
        assert_int_equal(pz_ymap_set_str(c, root, key, strs[k]), PZ_OK);
    }
    /* awkward strings as keys, too */
    m = pz_ynode_new_map(c);
    for (k = 1; k < sizeof(strs) / sizeof(strs[0]); k++)
        assert_int_equal(pz_ymap_set(c, m, strs[k], pz_ynode_new_int(c,
                                     (long)k)), PZ_OK);
    assert_int_equal(pz_ymap_set(c, root, "keys", m), PZ_OK);
    assert_int_equal(pz_ymap_set_real(c, root, "num.real", 0.1), PZ_OK);
    assert_int_equal(pz_ymap_set_real(c, root, "num.neg", -2.5e-7), PZ_OK);
    assert_int_equal(pz_ymap_set_int(c, root, "num.int", -7), PZ_OK);
    {
        const double v[3] = {9.573, 23.333, 31.439};
        assert_int_equal(pz_ymap_set_reals(c, root, "data.freq_hz", v, 3),
                         PZ_OK);
        assert_int_equal(pz_ymap_set_reals(c, root, "data.none", v, 0),
                         PZ_OK);
    }
    assert_int_equal(pz_ymap_set_at(c, root, "data.empty", pz_ynode_new_map(c)),
                     PZ_OK);
    seq = pz_ynode_new_seq(c);
    m = pz_ynode_new_map(c);
    assert_int_equal(pz_ymap_set_str(c, m, "a", "x"), PZ_OK);
    assert_int_equal(pz_ymap_set_str(c, m, "b", "y"), PZ_OK);
    assert_int_equal(pz_yseq_push(c, seq, m), PZ_OK);
    m = pz_ynode_new_seq(c);
    assert_int_equal(pz_yseq_push(c, m, pz_ynode_new_str(c, "p")), PZ_OK);
    assert_int_equal(pz_yseq_push(c, m, pz_ynode_new_seq(c)), PZ_OK);
    assert_int_equal(pz_yseq_push(c, seq, m), PZ_OK);
    assert_int_equal(pz_yseq_push(c, seq, pz_ynode_new_map(c)), PZ_OK);
    assert_int_equal(pz_yseq_push(c, seq, pz_ynode_new_str(c, "10")), PZ_OK);
    assert_int_equal(pz_ymap_set(c, root, "list", seq), PZ_OK);
    return root;
}

static void test_emit_roundtrip(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_ynode *t = awkward_tree(c);
    char *e1 = NULL, *e2 = NULL;
    size_t n1 = 0, n2 = 0;
    pz_ydoc *d = NULL;
    int st = pz_yaml_emit(c, t, &e1, &n1);
    assert_int_equal(st, PZ_OK);
    assert_int_equal(strlen(e1), n1);
    st = pz_yaml_load_string(c, "emitted", e1, n1, &d);
    if (st != PZ_OK) fail_msg("%s\n%s", c->msg, e1);
    /* same strings; quoted bits agree wherever they matter (a built
     * string that does not read as a number may come back plain) */
    {
        int k;
        assert_int_equal(d->root->n, t->n);
        for (k = 0; k < t->n; k++) {
            const pz_ynode *a = t->vals[k], *b = d->root->vals[k];
            assert_string_equal(t->keys[k]->str, d->root->keys[k]->str);
            if (a->kind == PZ_Y_SCALAR) {
                assert_string_equal(a->str, b->str);
            }
        }
        assert_string_equal(pz_ynode_at(d->root, "s01")->str, "10");
        assert_true(pz_ynode_at(d->root, "s01")->quoted);   /* string */
        assert_false(pz_ynode_at(d->root, "num.int")->quoted);
        assert_string_equal(pz_ynode_at(d->root, "keys.a: b")->str, "12");
        assert_string_equal(pz_ynode_at(d->root, "list.0.b")->str, "y");
        assert_int_equal(pz_ynode_at(d->root, "list.1.1")->kind, PZ_Y_SEQ);
        assert_int_equal(pz_ynode_at(d->root, "data.empty")->kind, PZ_Y_MAP);
        assert_int_equal(pz_ynode_at(d->root, "data.none")->kind, PZ_Y_SEQ);
    }
    st = pz_yaml_emit(c, d->root, &e2, &n2);
    assert_int_equal(st, PZ_OK);
    assert_string_equal(e1, e2);          /* emit -> parse -> emit fixed */
    pz_free(c, e2);
    /* and parse(emit(parse(emit(t)))) == parse(emit(t)) exactly */
    {
        pz_ydoc *d2 = NULL;
        st = pz_yaml_load_string(c, "again", e1, n1, &d2);
        assert_int_equal(st, PZ_OK);
        assert_true(tree_equal(d->root, d2->root));
        pz_ydoc_free(c, &d2);
    }
    pz_free(c, e1);
    pz_ydoc_free(c, &d);
    pz_ynode_free(c, t);
}

static void test_emit_layout(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_ydoc *d = parse_ok(c, "# head\n"
                             "b: {x: 1, y: [1, 2]}   # trailing\n"
                             "a:\n"
                             "- p\n"
                             "- q: 'r'\n"
                             "  s: \"10\"\n"
                             "c: []\n");
    char *e = NULL;
    assert_int_equal(pz_yaml_emit(c, d->root, &e, NULL), PZ_OK);
    assert_string_equal(e, "b:\n"
                           "  x: 1\n"
                           "  y:\n"
                           "    - 1\n"
                           "    - 2\n"
                           "a:\n"
                           "  - p\n"
                           "  - q: r\n"
                           "    s: \"10\"\n"
                           "c: []\n");
    pz_free(c, e);
    pz_ydoc_free(c, &d);
    d = parse_ok(c, "");
    assert_int_equal(pz_yaml_emit(c, d->root, &e, NULL), PZ_OK);
    assert_string_equal(e, "{}\n");
    pz_free(c, e);
    pz_ydoc_free(c, &d);
}

/* A plain .inf is written plain (a YAML float for other readers); the
 * same text as a string is quoted. */
static void test_plain_words(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_ynode *m = pz_ynode_new_map(c);
    char *e = NULL;
    assert_int_equal(pz_ymap_set(c, m, "a", pz_ynode_new_plain(c, ".inf")),
                     PZ_OK);
    assert_int_equal(pz_ymap_set_str(c, m, "b", ".inf"), PZ_OK);
    assert_int_equal(pz_ymap_set(c, m, "c", pz_ynode_new_plain(c, "x: y")),
                     PZ_OK);
    assert_int_equal(pz_yaml_emit(c, m, &e, NULL), PZ_OK);
    assert_string_equal(e, "a: .inf\nb: \".inf\"\nc: \"x: y\"\n");
    pz_free(c, e);
    pz_ynode_free(c, m);
}

static void test_emit_refusals(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_ynode *m = pz_ynode_new_map(c);
    char *e = (char *)1, big[1100];
    assert_int_equal(pz_ymap_set_str(c, m, "bad", "x\xff"), PZ_OK);
    assert_status_msg(c, pz_yaml_emit(c, m, &e, NULL), PZ_ERR_INPUT,
                      "not valid UTF-8");
    assert_null(e);
    pz_ctx_clear(c);
    pz_ynode_free(c, m);
    m = pz_ynode_new_map(c);
    memset(big, 'k', 1050);
    big[1050] = '\0';
    assert_int_equal(pz_ymap_set_str(c, m, big, "v"), PZ_OK);
    assert_status_msg(c, pz_yaml_emit(c, m, &e, NULL), PZ_ERR_INPUT,
                      "a key of 1050 bytes");
    pz_ctx_clear(c);
    pz_ynode_free(c, m);
}

static void test_canonical(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_ydoc *a = parse_ok(c, "# design\n"
                             "R: 10\n"
                             "T: 1.0e-3\n"
                             "name: 'plate'\n"
                             "frequencies: [9.573, 23.333]\n"
                             "Q: {diag: [1, 2]}\n");
    pz_ydoc *b = parse_ok(c, "Q:\n"
                             "  diag:\n"
                             "    - 1\n"
                             "    - 2\n"
                             "frequencies:\n"
                             "- 9.573     # first tone\n"
                             "- 23.333\n"
                             "T: 1.0e-3\n"
                             "name: \"plate\"\n"
                             "R: 10\n");
    pz_ydoc *q = parse_ok(c, "R: \"10\"\nT: 1.0e-3\nname: plate\n"
                             "frequencies: [9.573, 23.333]\n"
                             "Q: {diag: [1, 2]}\n");
    char *ca = NULL, *cb = NULL, *cq = NULL;
    assert_int_equal(pz_yaml_canonical(c, a->root, &ca, NULL), PZ_OK);
    assert_int_equal(pz_yaml_canonical(c, b->root, &cb, NULL), PZ_OK);
    assert_int_equal(pz_yaml_canonical(c, q->root, &cq, NULL), PZ_OK);
    assert_string_equal(ca, "{Q: {diag: [1, 2]}, R: 10, T: 1.0e-3, "
                            "frequencies: [9.573, 23.333], name: plate}");
    assert_string_equal(ca, cb);
    /* quotes around text that reads as a number are kept: they differ */
    assert_string_equal(cq, "{Q: {diag: [1, 2]}, R: \"10\", T: 1.0e-3, "
                            "frequencies: [9.573, 23.333], name: plate}");
    pz_free(c, ca);
    pz_free(c, cb);
    pz_free(c, cq);
    pz_ydoc_free(c, &a);
    pz_ydoc_free(c, &b);
    pz_ydoc_free(c, &q);
}

static void test_builders(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_ynode *m = pz_ynode_new_map(c), *d;
    int st;
    assert_int_equal(pz_ymap_set_str(c, m, "a", "1"), PZ_OK);
    assert_int_equal(pz_ymap_set_str(c, m, "b", "2"), PZ_OK);
    assert_int_equal(pz_ymap_set_int(c, m, "a", 5), PZ_OK);   /* replace */
    assert_int_equal(m->n, 2);
    assert_string_equal(m->keys[0]->str, "a");                 /* kept */
    assert_string_equal(m->vals[0]->str, "5");
    assert_int_equal(pz_ymap_set_str(c, m, "x.y.z", "deep"), PZ_OK);
    assert_string_equal(pz_ynode_at(m, "x.y.z")->str, "deep");
    st = pz_ymap_set_str(c, m, "b.c", "no");
    assert_status_msg(c, st, PZ_ERR_INPUT, "'b' is not a mapping");
    pz_ctx_clear(c);
    d = pz_ynode_dup(c, m);
    assert_true(tree_equal(m, d));
    pz_ynode_free(c, d);
    pz_ynode_free(c, m);
}

static void test_load_value(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_ynode *n = NULL;
    const char *o = "--set design.frequencies=[1, 2]";
    int st = pz_yaml_load_value(c, o, "[1, 2]", &n);
    assert_int_equal(st, PZ_OK);
    assert_int_equal(n->kind, PZ_Y_SEQ);
    assert_int_equal(n->n, 2);
    assert_ptr_equal(n->vals[1]->origin, o);
    assert_int_equal(n->vals[1]->line, 0);
    pz_ynode_free(c, n);
    st = pz_yaml_load_value(c, "--set x=", "", &n);
    assert_int_equal(st, PZ_OK);
    assert_int_equal(n->kind, PZ_Y_SCALAR);
    assert_string_equal(n->str, "");
    pz_ynode_free(c, n);
    st = pz_yaml_load_value(c, "--set x=[1,", "[1,", &n);
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "--set x=[1,: |(at the end of the value)");
    assert_null(n);
    pz_ctx_clear(c);
}

/* Deterministic mutations of a sample: each input either parses -- and
 * then emit -> parse -> emit is a fixed point with the same strings -- or
 * is refused with PZ_ERR_INPUT and a "t.yaml:line:col: " message; never a
 * crash, a leak (the fixture checks) or another status. */
static void test_mutations(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const char sample[] =
        "name: plate   # c\n"
        "a: {b: [1, 'two', \"th\\tree\"], c: d}\n"
        "e:\n"
        "  - f: 1.5e3\n"
        "    g: [x, y]\n"
        "  - - h\n"
        "    - \"i: j\"\n"
        "k: |\n"
        "  block\n"
        "  text\n"
        "l: >-\n"
        "  folded\n"
        "m: 'it''s'\n";
    static const char alphabet[] = ":-[]{},#&*!|>'\"%@ \t\n?abc01.\\";
    unsigned long seed = 12345;
    char buf[sizeof(sample) + 8];
    int iter, accepted = 0;
    for (iter = 0; iter < 3000; iter++) {
        size_t n = sizeof(sample) - 1, k;
        int edits, e, st;
        pz_ydoc *d = NULL;
        memcpy(buf, sample, n + 1);
        seed = seed * 6364136223846793005ul + 1442695040888963407ul;
        edits = 1 + (int)((seed >> 33) % 3);
        for (e = 0; e < edits; e++) {
            seed = seed * 6364136223846793005ul + 1442695040888963407ul;
            k = (size_t)((seed >> 33) % n);
            buf[k] = alphabet[(seed >> 17) % (sizeof(alphabet) - 1)];
        }
        st = pz_yaml_load_string(c, "t.yaml", buf, n, &d);
        if (st == PZ_OK) {
            char *e1 = NULL, *e2 = NULL, *k1 = NULL, *k2 = NULL;
            pz_ydoc *d2 = NULL;
            accepted++;
            assert_int_equal(pz_yaml_emit(c, d->root, &e1, NULL), PZ_OK);
            st = pz_yaml_load_string(c, "e.yaml", e1, strlen(e1), &d2);
            if (st != PZ_OK) fail_msg("%s\ninput:\n%s\nemitted:\n%s", c->msg,
                                      buf, e1);
            /* same texts in the same order, and the same meaning of the
             * quotes (the canonical forms agree) */
            if (!tree_same_text(d->root, d2->root))
                fail_msg("input:\n%s\nemitted:\n%s", buf, e1);
            assert_int_equal(pz_yaml_canonical(c, d->root, &k1, NULL), PZ_OK);
            assert_int_equal(pz_yaml_canonical(c, d2->root, &k2, NULL), PZ_OK);
            assert_string_equal(k1, k2);
            pz_free(c, k1);
            pz_free(c, k2);
            assert_int_equal(pz_yaml_emit(c, d2->root, &e2, NULL), PZ_OK);
            assert_string_equal(e1, e2);
            pz_free(c, e1);
            pz_free(c, e2);
            pz_ydoc_free(c, &d);
            pz_ydoc_free(c, &d2);
        } else {
            int line = 0, col = 0;
            const char *m = strstr(c->msg, "t.yaml:");
            assert_int_equal(st, PZ_ERR_INPUT);
            assert_null(d);
            if (m == NULL || sscanf(m, "t.yaml:%d:%d: ", &line, &col) != 2 ||
                line < 1 || col < 1)
                fail_msg("no position in: %s", c->msg);
            pz_ctx_clear(c);
        }
    }
    assert_true(accepted > 100);      /* the test exercises both sides */
}

/* ---- allocation failure loops ---------------------------------------- */

static const char *alloc_text =
    "name: x\n"
    "a: {b: [1, 2, {c: d}], e: 'f'}\n"
    "g:\n"
    "  - h: 1\n"
    "    i: [j, k, l, m, n, o, p]\n"
    "q: \"10\"\n";

static int run_parse_emit(pz_ctx *c, void *data)
{
    pz_ydoc *d = NULL;
    pz_ynode *dup = NULL;
    char *e = NULL, *k = NULL;
    int st;
    (void)data;
    st = pz_yaml_load_string(c, "a.yaml", alloc_text, strlen(alloc_text), &d);
    if (st != PZ_OK) goto done;
    if ((st = pz_yaml_emit(c, d->root, &e, NULL)) != PZ_OK) goto done;
    if ((st = pz_yaml_canonical(c, d->root, &k, NULL)) != PZ_OK) goto done;
    dup = pz_ynode_dup(c, d->root);
    if (dup == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    st = pz_ymap_set_real(c, dup, "new.path.x", 0.5);
done:
    pz_ynode_free(c, dup);
    pz_free(c, e);
    pz_free(c, k);
    pz_ydoc_free(c, &d);
    return st;
}

static void test_alloc_loop(void **state)
{
    long n;
    (void)state;
    n = pz_test_alloc_loop(run_parse_emit, NULL);
    assert_true(n > 20);
}

static int run_build(pz_ctx *c, void *data)
{
    pz_ynode *t;
    char *e = NULL;
    int st;
    (void)data;
    t = pz_ynode_new_map(c);
    if (t == NULL) return PZ_ERR_NOMEM;
    st = pz_ymap_set_str(c, t, "a.b.c", "x");
    if (st == PZ_OK) st = pz_ymap_set_real(c, t, "a.r", 1.5);
    if (st == PZ_OK) st = pz_ymap_set_int(c, t, "i", 3);
    if (st == PZ_OK) {
        const double v[4] = {1, 2, 3, 4};
        st = pz_ymap_set_reals(c, t, "v", v, 4);
    }
    if (st == PZ_OK) st = pz_yaml_emit(c, t, &e, NULL);
    pz_free(c, e);
    pz_ynode_free(c, t);
    return st;
}

static void test_alloc_loop_build(void **state)
{
    (void)state;
    assert_true(pz_test_alloc_loop(run_build, NULL) > 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_positions, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_empty, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_refusals, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_alias_message, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_deep_nesting, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_file, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_conversions, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_real_exact, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_emit_roundtrip,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_emit_layout, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_plain_words, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_emit_refusals, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_canonical, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_builders, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_load_value, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mutations, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test(test_alloc_loop),
        cmocka_unit_test(test_alloc_loop_build),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
