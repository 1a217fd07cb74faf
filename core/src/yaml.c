/* yaml.c: the YAML document tree of core (see core/yaml.h).
 *
 * Reading: libyaml's event parser (yaml_parser_parse), one recursive
 * descent over the events, building pz_ynode trees with the 1-based line
 * and column of each node's first character (libyaml's start_mark, which
 * is 0-based).  Refused with PZ_ERR_INPUT "file:line:col: ...": libyaml's
 * syntax errors (its problem and problem_mark, with a hint for tabs),
 * anchors, aliases, tags, duplicate keys, non-scalar keys, NUL characters
 * in scalars, nesting deeper than PZ_YAML_MAX_DEPTH, a second document.
 *
 * Writing: a growable buffer; block style for pz_yaml_emit, flow style with
 * sorted keys for pz_yaml_canonical.  A scalar is written plain only when it
 * is ASCII, cannot be taken for YAML syntax (indicators, ": ", " #", flow
 * characters, leading or trailing blanks, control characters), and -- when
 * it is a quoted scalar -- does not read as a number, boolean or null;
 * otherwise in double quotes with YAML escapes, so that the parser gives
 * back the same text and the same 'quoted' bit: emit -> parse -> emit is a
 * fixed point.
 *
 * Memory: the tree through pz_malloc; libyaml allocates with malloc, and
 * its parser and event objects are deleted on every path.
 */
#if !defined(_GNU_SOURCE) && !defined(_POSIX_C_SOURCE)
#define _POSIX_C_SOURCE 200809L   /* fileno */
#endif
#include "core/yaml.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <yaml.h>   /* libyaml (ours is "core/yaml.h") */

enum { PZ_YAML_MAX_DEPTH = 200, PZ_YAML_MAX_KEY = 1000 };

/* Errors named after the public entry point (not the static helper). */
#define PZ_ERROR_FN(c, st, fn, ...) \
    pz_error_at((c), (st), (fn), __FILE__, __LINE__, __VA_ARGS__)

/* ---- nodes --------------------------------------------------------- */

static pz_ynode *ynode_alloc(pz_ctx *c, pz_ykind kind)
{
    pz_ynode *n = (pz_ynode *)pz_calloc(c, 1, sizeof(pz_ynode));
    if (n != NULL) n->kind = kind;
    return n;
}

static pz_ynode *ynode_scalar_n(pz_ctx *c, const char *s, size_t len,
                                int quoted)
{
    pz_ynode *n = ynode_alloc(c, PZ_Y_SCALAR);
    if (n == NULL) return NULL;
    n->str = (char *)pz_malloc(c, len + 1, 1);
    if (n->str == NULL) {
        pz_free(c, n);
        return NULL;
    }
    memcpy(n->str, s, len);
    n->str[len] = '\0';
    n->quoted = quoted;
    return n;
}

void pz_ynode_free(pz_ctx *c, pz_ynode *n)
{
    int k;
    if (n == NULL) return;
    for (k = 0; k < n->n; k++) {
        if (n->keys != NULL) pz_ynode_free(c, n->keys[k]);
        if (n->vals != NULL) pz_ynode_free(c, n->vals[k]);
    }
    pz_free(c, n->keys);
    pz_free(c, n->vals);
    pz_free(c, n->str);
    pz_free(c, n);
}

/* Room for one more child (keys only for mappings). */
static int ynode_grow(pz_ctx *c, pz_ynode *n)
{
    int cap;
    pz_ynode **p;
    if (n->n < n->cap) return PZ_OK;
    cap = n->cap < 4 ? 4 : 2 * n->cap;
    if (n->kind == PZ_Y_MAP) {
        p = (pz_ynode **)pz_realloc(c, n->keys, (size_t)cap, sizeof(*p));
        if (p == NULL) return PZ_ERR_NOMEM;
        n->keys = p;
    }
    p = (pz_ynode **)pz_realloc(c, n->vals, (size_t)cap, sizeof(*p));
    if (p == NULL) return PZ_ERR_NOMEM;
    n->vals = p;
    n->cap = cap;
    return PZ_OK;
}

pz_ynode *pz_ynode_new_map(pz_ctx *c) { return ynode_alloc(c, PZ_Y_MAP); }
pz_ynode *pz_ynode_new_seq(pz_ctx *c) { return ynode_alloc(c, PZ_Y_SEQ); }

pz_ynode *pz_ynode_new_str(pz_ctx *c, const char *s)
{
    if (s == NULL) s = "";
    return ynode_scalar_n(c, s, strlen(s), 1);
}

pz_ynode *pz_ynode_new_plain(pz_ctx *c, const char *s)
{
    if (s == NULL) s = "";
    return ynode_scalar_n(c, s, strlen(s), 0);
}

pz_ynode *pz_ynode_new_real(pz_ctx *c, double v)
{
    char buf[40];
    int prec;
    if (!isfinite(v)) {
        PZ_ERROR(c, PZ_ERR_NUMERIC, "cannot write the non-finite value %g",
                 v);
        return NULL;
    }
    /* shortest decimal that reads back exactly: x == strtod(%.Ng of x) */
    for (prec = 15; prec <= 17; prec++) {
        snprintf(buf, sizeof(buf), "%.*g", prec, v);
        if (strtod(buf, NULL) == v) break;
    }
    return ynode_scalar_n(c, buf, strlen(buf), 0);
}

pz_ynode *pz_ynode_new_int(pz_ctx *c, long v)
{
    char buf[32];
    snprintf(buf, sizeof(buf), "%ld", v);
    return ynode_scalar_n(c, buf, strlen(buf), 0);
}

pz_ynode *pz_ynode_dup(pz_ctx *c, const pz_ynode *n)
{
    pz_ynode *d;
    int k;
    if (n == NULL) return NULL;
    if (n->kind == PZ_Y_SCALAR) {
        d = ynode_scalar_n(c, n->str, strlen(n->str), n->quoted);
    } else {
        d = ynode_alloc(c, n->kind);
    }
    if (d == NULL) return NULL;
    d->line = n->line;
    d->col = n->col;
    d->origin = n->origin;
    for (k = 0; k < n->n; k++) {
        pz_ynode *key = NULL, *val;
        if (ynode_grow(c, d) != PZ_OK) goto fail;
        if (n->kind == PZ_Y_MAP) {
            key = pz_ynode_dup(c, n->keys[k]);
            if (key == NULL) goto fail;
        }
        val = pz_ynode_dup(c, n->vals[k]);
        if (val == NULL) {
            pz_ynode_free(c, key);
            goto fail;
        }
        if (n->kind == PZ_Y_MAP) d->keys[d->n] = key;
        d->vals[d->n++] = val;
    }
    return d;
fail:
    pz_ynode_free(c, d);
    return NULL;
}

pz_ynode *pz_ymap_get(const pz_ynode *map, const char *key)
{
    int k;
    if (map == NULL || map->kind != PZ_Y_MAP || key == NULL) return NULL;
    for (k = 0; k < map->n; k++)
        if (strcmp(map->keys[k]->str, key) == 0) return map->vals[k];
    return NULL;
}

/* Child of node named by the n bytes at s: a key of a mapping, or an index
 * (digits) into a sequence. */
static pz_ynode *ynode_child(const pz_ynode *node, const char *s, size_t n)
{
    int k;
    if (node == NULL || n == 0) return NULL;
    if (node->kind == PZ_Y_MAP) {
        for (k = 0; k < node->n; k++) {
            const char *ks = node->keys[k]->str;
            if (strncmp(ks, s, n) == 0 && ks[n] == '\0') return node->vals[k];
        }
    } else if (node->kind == PZ_Y_SEQ) {
        long i = 0;
        size_t j;
        if (n > 9) return NULL;
        for (j = 0; j < n; j++) {
            if (s[j] < '0' || s[j] > '9') return NULL;
            i = 10 * i + (s[j] - '0');
        }
        if (i < node->n) return node->vals[i];
    }
    return NULL;
}

pz_ynode *pz_ynode_at(const pz_ynode *node, const char *dotted)
{
    const char *p = dotted, *q;
    pz_ynode *cur = (pz_ynode *)node;
    if (node == NULL || dotted == NULL || *dotted == '\0') return NULL;
    for (;;) {
        q = strchr(p, '.');
        cur = ynode_child(cur, p, q ? (size_t)(q - p) : strlen(p));
        if (cur == NULL || q == NULL) return cur;
        p = q + 1;
    }
}

const char *pz_ynode_where(const pz_ydoc *doc, const pz_ynode *node,
                           char *buf, size_t size)
{
    const char *file = (doc != NULL && doc->path != NULL) ? doc->path : "?";
    if (size == 0) return buf;
    if (node != NULL && node->origin != NULL)
        snprintf(buf, size, "%s", node->origin);
    else if (node != NULL && node->line > 0)
        snprintf(buf, size, "%s:%d:%d", file, node->line, node->col);
    else
        snprintf(buf, size, "%s", file);
    return buf;
}

int pz_ymap_set(pz_ctx *c, pz_ynode *map, const char *key, pz_ynode *val)
{
    int k, st;
    pz_ynode *kn;
    if (val == NULL && c != NULL && c->status == PZ_ERR_NOMEM)
        return PZ_ERR_NOMEM;   /* the builder of val ran out of memory */
    if (map == NULL || map->kind != PZ_Y_MAP || key == NULL || val == NULL) {
        pz_ynode_free(c, val);
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "not a mapping, or no key/value");
    }
    for (k = 0; k < map->n; k++) {
        if (strcmp(map->keys[k]->str, key) == 0) {
            pz_ynode_free(c, map->vals[k]);
            map->vals[k] = val;
            return PZ_OK;
        }
    }
    st = ynode_grow(c, map);
    kn = st == PZ_OK ? pz_ynode_new_str(c, key) : NULL;
    if (kn == NULL) {
        pz_ynode_free(c, val);
        return PZ_ERR_NOMEM;
    }
    map->keys[map->n] = kn;
    map->vals[map->n++] = val;
    return PZ_OK;
}

int pz_ymap_set_at(pz_ctx *c, pz_ynode *map, const char *dotted,
                   pz_ynode *val)
{
    const char *p = dotted, *q;
    pz_ynode *cur = map;
    char seg[256];
    int st;
    if (dotted == NULL || *dotted == '\0') {
        pz_ynode_free(c, val);
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "empty path");
    }
    while ((q = strchr(p, '.')) != NULL) {
        size_t n = (size_t)(q - p);
        pz_ynode *next;
        if (n == 0 || n >= sizeof(seg)) {
            pz_ynode_free(c, val);
            return PZ_ERROR(c, PZ_ERR_INTERNAL, "bad path '%s'", dotted);
        }
        memcpy(seg, p, n);
        seg[n] = '\0';
        next = pz_ymap_get(cur, seg);
        if (next == NULL) {
            next = pz_ynode_new_map(c);
            if (next == NULL) {
                pz_ynode_free(c, val);
                return PZ_ERR_NOMEM;
            }
            st = pz_ymap_set(c, cur, seg, next);
            if (st != PZ_OK) {
                pz_ynode_free(c, val);
                return st;
            }
        } else if (next->kind != PZ_Y_MAP) {
            pz_ynode_free(c, val);
            return PZ_ERROR(c, PZ_ERR_INPUT,
                            "cannot set '%s': '%.*s' is not a mapping",
                            dotted, (int)(q - dotted), dotted);
        }
        cur = next;
        p = q + 1;
    }
    if (*p == '\0') {
        pz_ynode_free(c, val);
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "bad path '%s'", dotted);
    }
    return pz_ymap_set(c, cur, p, val);
}

static int ymap_set_new(pz_ctx *c, pz_ynode *map, const char *dotted,
                        pz_ynode *val)
{
    if (val == NULL) return c != NULL && c->status < 0 ? c->status
                                                       : PZ_ERR_NOMEM;
    return pz_ymap_set_at(c, map, dotted, val);
}

int pz_ymap_set_str(pz_ctx *c, pz_ynode *map, const char *dotted,
                    const char *s)
{
    return ymap_set_new(c, map, dotted, pz_ynode_new_str(c, s));
}

int pz_ymap_set_real(pz_ctx *c, pz_ynode *map, const char *dotted, double v)
{
    return ymap_set_new(c, map, dotted, pz_ynode_new_real(c, v));
}

int pz_ymap_set_int(pz_ctx *c, pz_ynode *map, const char *dotted, long v)
{
    return ymap_set_new(c, map, dotted, pz_ynode_new_int(c, v));
}

int pz_ymap_set_reals(pz_ctx *c, pz_ynode *map, const char *dotted,
                      const double *v, int n)
{
    pz_ynode *seq = pz_ynode_new_seq(c);
    int k, st;
    if (seq == NULL) return PZ_ERR_NOMEM;
    for (k = 0; k < n; k++) {
        pz_ynode *x = pz_ynode_new_real(c, v[k]);
        if (x == NULL) {
            pz_ynode_free(c, seq);
            return c->status < 0 ? c->status : PZ_ERR_NOMEM;
        }
        st = pz_yseq_push(c, seq, x);
        if (st != PZ_OK) {
            pz_ynode_free(c, seq);
            return st;
        }
    }
    return pz_ymap_set_at(c, map, dotted, seq);
}

int pz_yseq_push(pz_ctx *c, pz_ynode *seq, pz_ynode *val)
{
    int st;
    if (val == NULL && c != NULL && c->status == PZ_ERR_NOMEM)
        return PZ_ERR_NOMEM;   /* the builder of val ran out of memory */
    if (seq == NULL || seq->kind != PZ_Y_SEQ || val == NULL) {
        pz_ynode_free(c, val);
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "not a sequence, or no value");
    }
    st = ynode_grow(c, seq);
    if (st != PZ_OK) {
        pz_ynode_free(c, val);
        return st;
    }
    seq->vals[seq->n++] = val;
    return PZ_OK;
}

/* ---- scalar conversions ---------------------------------------------- */

static const char *kind_name(pz_ykind k)
{
    return k == PZ_Y_MAP ? "a mapping" : k == PZ_Y_SEQ ? "a sequence"
                                                       : "a scalar";
}

/* Refuse what is not a plain, non-empty scalar; 'a' is "a number" etc. */
static int scalar_ok(pz_ctx *c, const char *fn, const pz_ydoc *doc,
                     const pz_ynode *node, const char *what, const char *a)
{
    char w[512];
    if (node == NULL)
        return PZ_ERROR_FN(c, PZ_ERR_INTERNAL, fn, "%s: no node", what);
    pz_ynode_where(doc, node, w, sizeof(w));
    if (node->kind != PZ_Y_SCALAR)
        return PZ_ERROR_FN(c, PZ_ERR_INPUT, fn, "%s: %s must be %s, not %s",
                           w, what, a, kind_name(node->kind));
    if (node->quoted)
        return PZ_ERROR_FN(c, PZ_ERR_INPUT, fn,
                           "%s: %s must be %s, not the quoted string "
                           "\"%.60s\" (remove the quotes)", w, what, a,
                           node->str);
    if (node->str[0] == '\0')
        return PZ_ERROR_FN(c, PZ_ERR_INPUT, fn,
                           "%s: %s has no value (must be %s)", w, what, a);
    return PZ_OK;
}

int pz_ynode_real(pz_ctx *c, const pz_ydoc *doc, const pz_ynode *node,
                  const char *what, double *v)
{
    char w[512], *end;
    const char *s;
    double x;
    int st = scalar_ok(c, "pz_ynode_real", doc, node, what, "a number");
    if (st != PZ_OK) return st;
    s = node->str;
    pz_ynode_where(doc, node, w, sizeof(w));
    if (strspn(s, "0123456789+-.eE") != strlen(s)) goto notnum;
    errno = 0;
    x = strtod(s, &end);
    if (end == s || *end != '\0') goto notnum;
    if (!isfinite(x))
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "%s: %s = %.60s is not a finite number", w, what, s);
    *v = x;
    return PZ_OK;
notnum:
    if (strstr(s, "inf") || strstr(s, "Inf") || strstr(s, "INF") ||
        strstr(s, "nan") || strstr(s, "NaN") || strstr(s, "NAN"))
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "%s: %s = %.60s: only finite numbers are allowed", w,
                        what, s);
    return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s must be a number, not '%.60s'",
                    w, what, s);
}

int pz_ynode_int(pz_ctx *c, const pz_ydoc *doc, const pz_ynode *node,
                 const char *what, long *v)
{
    char w[512], *end;
    const char *s;
    long x;
    int st = scalar_ok(c, "pz_ynode_int", doc, node, what, "an integer");
    if (st != PZ_OK) return st;
    s = node->str;
    pz_ynode_where(doc, node, w, sizeof(w));
    if (strspn(s + (s[0] == '+' || s[0] == '-'), "0123456789") !=
            strlen(s) - (s[0] == '+' || s[0] == '-') ||
        strlen(s) == (size_t)(s[0] == '+' || s[0] == '-'))
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "%s: %s must be an integer, not '%.60s'", w, what, s);
    errno = 0;
    x = strtol(s, &end, 10);
    if (errno == ERANGE || *end != '\0')
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "%s: %s = %.60s is out of the integer range", w, what,
                        s);
    *v = x;
    return PZ_OK;
}

/* 1/0 for the YAML booleans we accept, -1 otherwise. */
static int bool_word(const char *s)
{
    static const char *const t[] = {"true", "True", "TRUE", "yes", "Yes",
                                    "YES", "on", "On", "ON"};
    static const char *const f[] = {"false", "False", "FALSE", "no", "No",
                                    "NO", "off", "Off", "OFF"};
    size_t k;
    for (k = 0; k < sizeof(t) / sizeof(t[0]); k++) {
        if (strcmp(s, t[k]) == 0) return 1;
        if (strcmp(s, f[k]) == 0) return 0;
    }
    return -1;
}

int pz_ynode_bool(pz_ctx *c, const pz_ydoc *doc, const pz_ynode *node,
                  const char *what, int *v)
{
    char w[512];
    int b, st = scalar_ok(c, "pz_ynode_bool", doc, node, what,
                                 "true or false");
    if (st != PZ_OK) return st;
    b = bool_word(node->str);
    if (b < 0)
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "%s: %s must be true or false, not '%.60s'",
                        pz_ynode_where(doc, node, w, sizeof(w)), what,
                        node->str);
    *v = b;
    return PZ_OK;
}

/* ---- parsing ----------------------------------------------------------- */

typedef struct yparse {
    pz_ctx *c;
    const char *name;        /* file name, or the origin of a value       */
    const char *origin;      /* non-NULL: a command-line value            */
    const unsigned char *buf;
    size_t len;
    yaml_parser_t p;
    yaml_event_t ev;
    int have_ev;             /* ev holds an event to delete               */
} yparse;

/* libyaml's marks are 0-based */
static int yp_line(yaml_mark_t m) { return (int)m.line + 1; }
static int yp_col(yaml_mark_t m) { return (int)m.column + 1; }

/* Record a content error at mark m: "file:line:col: msg". */
static int yp_fail(yparse *s, yaml_mark_t m, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static int yp_fail(yparse *s, yaml_mark_t m, const char *fmt, ...)
{
    char what[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof(what), fmt, ap);
    va_end(ap);
    if (s->origin != NULL && m.index >= s->len)
        return PZ_ERROR_FN(s->c, PZ_ERR_INPUT, "pz_yaml_load_value",
                           "%s: %s (at the end of the value)", s->origin,
                           what);
    if (s->origin != NULL)
        return PZ_ERROR_FN(s->c, PZ_ERR_INPUT, "pz_yaml_load_value",
                           "%s: %s (column %d of the value)", s->origin,
                           what, yp_col(m));
    return PZ_ERROR_FN(s->c, PZ_ERR_INPUT, "pz_yaml_load", "%s:%d:%d: %s",
                       s->name,
                    yp_line(m), yp_col(m), what);
}

/* Is the character at mark m a tab?  libyaml's marks count characters,
 * not bytes: walk m.line line feeds, then m.column UTF-8 characters. */
static int yp_is_tab(const yparse *s, yaml_mark_t m)
{
    size_t i = 0, line = 0, col = 0;
    while (i < s->len && line < m.line)
        if (s->buf[i++] == '\n') line++;
    while (i < s->len && col < m.column) {
        i++;
        while (i < s->len && (s->buf[i] & 0xc0) == 0x80) i++;
        col++;
    }
    return i < s->len && s->buf[i] == '\t';
}

/* A libyaml error, with its problem, position and context. */
static int yp_syntax(yparse *s)
{
    yaml_parser_t *p = &s->p;
    const char *prob = p->problem ? p->problem : "syntax error";
    char ctx[256] = "";
    const char *hint = "";
    if (p->error == YAML_MEMORY_ERROR)
        return PZ_ERROR_FN(s->c, PZ_ERR_NOMEM, "pz_yaml_load",
                           "%s: libyaml ran out of memory",
                        s->name);
    if (p->error == YAML_READER_ERROR) {
        /* libyaml's reader (bad UTF-8, control characters) reports a byte
         * offset, not a mark: turn it into a line and column. */
        yaml_mark_t m;
        size_t i, off = p->problem_offset < s->len ? p->problem_offset
                                                   : s->len;
        m.index = off;
        m.line = 0;
        m.column = 0;
        for (i = 0; i < off; i++) {
            if (s->buf[i] == '\n') {
                m.line++;
                m.column = 0;
            } else if (((unsigned char)s->buf[i] & 0xc0) != 0x80) {
                m.column++;
            }
        }
        if (p->problem_value >= 0 && p->problem_value <= 0xff)
            return yp_fail(s, m, "%s (byte 0x%02x)", prob,
                           (unsigned)p->problem_value);
        return yp_fail(s, m, "%s", prob);
    }
    if (yp_is_tab(s, p->problem_mark))
        hint = " (a tab: YAML indents with spaces only)";
    if (p->context != NULL) {
        if (s->origin != NULL)
            snprintf(ctx, sizeof(ctx), ", %s", p->context);
        else
            snprintf(ctx, sizeof(ctx), ", %s at line %d column %d",
                     p->context, yp_line(p->context_mark),
                     yp_col(p->context_mark));
    }
    return yp_fail(s, p->problem_mark, "%s%s%s", prob, hint, ctx);
}

static int yp_next(yparse *s)
{
    if (s->have_ev) {
        yaml_event_delete(&s->ev);
        s->have_ev = 0;
    }
    if (!yaml_parser_parse(&s->p, &s->ev)) return yp_syntax(s);
    s->have_ev = 1;
    return PZ_OK;
}

/* Refuse anchors and tags on the current event. */
static int yp_plain_props(yparse *s, const yaml_char_t *anchor,
                          const yaml_char_t *tag)
{
    if (anchor != NULL)
        return yp_fail(s, s->ev.start_mark,
                       "anchors (&%.40s) are not supported", anchor);
    if (tag != NULL)
        return yp_fail(s, s->ev.start_mark, "tags (%.40s) are not supported",
                       tag);
    return PZ_OK;
}

static void yp_place(yparse *s, pz_ynode *n)
{
    if (s->origin != NULL) {
        n->origin = s->origin;
    } else {
        n->line = yp_line(s->ev.start_mark);
        n->col = yp_col(s->ev.start_mark);
    }
}

static int yp_scalar(yparse *s, pz_ynode **out)
{
    yaml_event_t *e = &s->ev;
    int st = yp_plain_props(s, e->data.scalar.anchor, e->data.scalar.tag);
    pz_ynode *n;
    if (st != PZ_OK) return st;
    if (memchr(e->data.scalar.value, '\0', e->data.scalar.length) != NULL)
        return yp_fail(s, e->start_mark, "a NUL character in a scalar");
    n = ynode_scalar_n(s->c, (const char *)e->data.scalar.value,
                       e->data.scalar.length,
                       e->data.scalar.style != YAML_PLAIN_SCALAR_STYLE);
    if (n == NULL) return PZ_ERR_NOMEM;
    yp_place(s, n);
    *out = n;
    return PZ_OK;
}

/* Parse the node starting at the current event into *out. */
static int yp_node(yparse *s, int depth, pz_ynode **out)
{
    pz_ynode *n = NULL, *key = NULL, *val = NULL;
    int st = PZ_OK, k;
    *out = NULL;
    if (depth > PZ_YAML_MAX_DEPTH)
        return yp_fail(s, s->ev.start_mark, "nesting deeper than %d levels",
                       PZ_YAML_MAX_DEPTH);
    switch (s->ev.type) {
    case YAML_SCALAR_EVENT:
        return yp_scalar(s, out);
    case YAML_ALIAS_EVENT:
        return yp_fail(s, s->ev.start_mark,
                       "aliases (*%.40s) are not supported",
                       s->ev.data.alias.anchor);
    case YAML_SEQUENCE_START_EVENT:
        st = yp_plain_props(s, s->ev.data.sequence_start.anchor,
                            s->ev.data.sequence_start.tag);
        if (st != PZ_OK) return st;
        n = pz_ynode_new_seq(s->c);
        if (n == NULL) return PZ_ERR_NOMEM;
        yp_place(s, n);
        for (;;) {
            if ((st = yp_next(s)) != PZ_OK) goto done;
            if (s->ev.type == YAML_SEQUENCE_END_EVENT) break;
            if ((st = yp_node(s, depth + 1, &val)) != PZ_OK) goto done;
            st = pz_yseq_push(s->c, n, val);
            val = NULL;
            if (st != PZ_OK) goto done;
        }
        break;
    case YAML_MAPPING_START_EVENT:
        st = yp_plain_props(s, s->ev.data.mapping_start.anchor,
                            s->ev.data.mapping_start.tag);
        if (st != PZ_OK) return st;
        n = pz_ynode_new_map(s->c);
        if (n == NULL) return PZ_ERR_NOMEM;
        yp_place(s, n);
        for (;;) {
            if ((st = yp_next(s)) != PZ_OK) goto done;
            if (s->ev.type == YAML_MAPPING_END_EVENT) break;
            if (s->ev.type == YAML_ALIAS_EVENT) {
                st = yp_node(s, depth + 1, &key);   /* the alias error */
                goto done;
            }
            if (s->ev.type != YAML_SCALAR_EVENT) {
                st = yp_fail(s, s->ev.start_mark,
                             "a mapping key must be a scalar, not %s",
                             s->ev.type == YAML_MAPPING_START_EVENT
                                 ? "a mapping" : "a sequence");
                goto done;
            }
            if ((st = yp_scalar(s, &key)) != PZ_OK) goto done;
            for (k = 0; k < n->n; k++) {
                if (strcmp(n->keys[k]->str, key->str) == 0) {
                    st = yp_fail(s, s->ev.start_mark,
                                 "duplicate key '%.80s' (first at line %d "
                                 "column %d)", key->str, n->keys[k]->line,
                                 n->keys[k]->col);
                    goto done;
                }
            }
            if ((st = yp_next(s)) != PZ_OK) goto done;
            if ((st = yp_node(s, depth + 1, &val)) != PZ_OK) goto done;
            if ((st = ynode_grow(s->c, n)) != PZ_OK) goto done;
            n->keys[n->n] = key;
            n->vals[n->n++] = val;
            key = val = NULL;
        }
        break;
    default:
        st = yp_fail(s, s->ev.start_mark, "unexpected YAML event %d",
                     (int)s->ev.type);
        goto done;
    }
done:
    pz_ynode_free(s->c, key);
    pz_ynode_free(s->c, val);
    if (st != PZ_OK) {
        pz_ynode_free(s->c, n);
        n = NULL;
    }
    *out = n;
    return st;
}

/* Parse buf into *root.  empty_map: an empty stream or document gives an
 * empty mapping (files); otherwise an empty plain scalar (values). */
static int yp_run(pz_ctx *c, const char *name, const char *origin,
                  const char *buf, size_t len, int empty_map,
                  pz_ynode **root)
{
    yparse s;
    pz_ynode *n = NULL;
    int st;
    *root = NULL;
    memset(&s, 0, sizeof(s));
    s.c = c;
    s.name = name;
    s.origin = origin;
    s.buf = (const unsigned char *)buf;
    s.len = len;
    if (!yaml_parser_initialize(&s.p))
        return PZ_ERROR(c, PZ_ERR_NOMEM, "%s: cannot start libyaml", name);
    yaml_parser_set_input_string(&s.p, s.buf, len);
    if ((st = yp_next(&s)) != PZ_OK) goto done;            /* STREAM_START */
    if ((st = yp_next(&s)) != PZ_OK) goto done;
    if (s.ev.type == YAML_STREAM_END_EVENT) {               /* nothing     */
        n = empty_map ? pz_ynode_new_map(c) : ynode_scalar_n(c, "", 0, 0);
        if (n == NULL) {
            st = PZ_ERR_NOMEM;
            goto done;
        }
        if (origin != NULL) n->origin = origin;
        goto done;
    }
    if ((st = yp_next(&s)) != PZ_OK) goto done;            /* the root */
    if ((st = yp_node(&s, 0, &n)) != PZ_OK) goto done;
    if ((st = yp_next(&s)) != PZ_OK) goto done;            /* DOCUMENT_END */
    if ((st = yp_next(&s)) != PZ_OK) goto done;
    if (s.ev.type == YAML_DOCUMENT_START_EVENT) {
        st = yp_fail(&s, s.ev.start_mark,
                     "a second document: a file holds one YAML document");
        goto done;
    }
    if (s.ev.type != YAML_STREAM_END_EVENT) {
        st = yp_fail(&s, s.ev.start_mark, "unexpected content");
        goto done;
    }
    if (empty_map && n->kind == PZ_Y_SCALAR && !n->quoted &&
        n->str[0] == '\0') {                                /* "---" alone */
        pz_ynode *m = pz_ynode_new_map(c);
        if (m == NULL) {
            st = PZ_ERR_NOMEM;
            goto done;
        }
        m->line = n->line;
        m->col = n->col;
        pz_ynode_free(c, n);
        n = m;
    }
done:
    if (s.have_ev) yaml_event_delete(&s.ev);
    yaml_parser_delete(&s.p);
    if (st != PZ_OK) {
        pz_ynode_free(c, n);
        n = NULL;
    }
    *root = n;
    return st;
}

int pz_yaml_load_string(pz_ctx *c, const char *name, const char *buf,
                        size_t len, pz_ydoc **doc)
{
    pz_ydoc *d = NULL;
    int st = PZ_OK;
    *doc = NULL;
    if (name == NULL) name = "(string)";
    if (buf == NULL && len > 0)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "no buffer");
    d = (pz_ydoc *)pz_calloc(c, 1, sizeof(pz_ydoc));
    if (d == NULL) return PZ_ERR_NOMEM;
    d->path = pz_strdup(c, name);
    if (d->path == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    st = yp_run(c, d->path, NULL, buf ? buf : "", len, 1, &d->root);
done:
    if (st != PZ_OK) pz_ydoc_free(c, &d);
    *doc = d;
    return st;
}

int pz_yaml_load_value(pz_ctx *c, const char *origin, const char *text,
                       pz_ynode **node)
{
    if (origin == NULL) origin = "(value)";
    if (text == NULL) text = "";
    return yp_run(c, origin, origin, text, strlen(text), 0, node);
}

int pz_yaml_load_file(pz_ctx *c, const char *path, pz_ydoc **doc)
{
    FILE *f = NULL;
    struct stat sb;
    char *buf = NULL;
    size_t len = 0, cap = 0;
    int st = PZ_OK;
    *doc = NULL;
    if (path == NULL) return PZ_ERROR(c, PZ_ERR_INTERNAL, "no path");
    f = fopen(path, "rb");
    if (f == NULL) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: cannot open: %s", path,
                      strerror(errno));
        goto done;
    }
    if (fstat(fileno(f), &sb) == 0 && S_ISDIR(sb.st_mode)) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: cannot open: is a folder", path);
        goto done;
    }
    for (;;) {
        size_t got;
        if (cap - len < 4096) {
            size_t ncap = cap < 16384 ? 16384 : 2 * cap;
            char *nb = (char *)pz_realloc(c, buf, ncap, 1);
            if (nb == NULL) {
                st = PZ_ERR_NOMEM;
                goto done;
            }
            buf = nb;
            cap = ncap;
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) break;
    }
    if (ferror(f)) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: read error: %s", path,
                      strerror(errno));
        goto done;
    }
    st = pz_yaml_load_string(c, path, buf, len, doc);
done:
    if (f != NULL) fclose(f);
    pz_free(c, buf);
    return st;
}

void pz_ydoc_free(pz_ctx *c, pz_ydoc **doc)
{
    if (doc == NULL || *doc == NULL) return;
    pz_ynode_free(c, (*doc)->root);
    pz_free(c, (*doc)->path);
    pz_free(c, *doc);
    *doc = NULL;
}

/* ---- emitting --------------------------------------------------------- */

typedef struct ybuf {
    pz_ctx *c;
    char *s;
    size_t n, cap;
    int st;                  /* first failure                              */
} ybuf;

static void yb_put(ybuf *b, const char *s, size_t n)
{
    if (b->st != PZ_OK) return;
    if (b->n + n + 1 > b->cap) {
        size_t cap = b->cap < 256 ? 256 : b->cap;
        char *p;
        while (cap < b->n + n + 1) cap *= 2;
        p = (char *)pz_realloc(b->c, b->s, cap, 1);
        if (p == NULL) {
            b->st = PZ_ERR_NOMEM;
            return;
        }
        b->s = p;
        b->cap = cap;
    }
    memcpy(b->s + b->n, s, n);
    b->n += n;
    b->s[b->n] = '\0';
}

static void yb_puts(ybuf *b, const char *s) { yb_put(b, s, strlen(s)); }

static void yb_indent(ybuf *b, int k)
{
    static const char sp[] = "                                ";
    while (k > 0) {
        int m = k < 32 ? k : 32;
        yb_put(b, sp, (size_t)m);
        k -= m;
    }
}

/* Text that a YAML 1.1 or 1.2 reader resolves to something other than a
 * string: null, a boolean, a number (generously: anything starting like a
 * number and made of number characters), .inf/.nan, and the 1.1 keys "="
 * and "<<". */
static int reads_as_nonstring(const char *s)
{
    static const char *const words[] = {
        "", "~", "null", "Null", "NULL", "y", "Y", "n", "N", "yes", "Yes",
        "YES", "no", "No", "NO", "true", "True", "TRUE", "false", "False",
        "FALSE", "on", "On", "ON", "off", "Off", "OFF", "=", "<<"};
    const char *p = s;
    size_t k;
    for (k = 0; k < sizeof(words) / sizeof(words[0]); k++)
        if (strcmp(s, words[k]) == 0) return 1;
    if (*p == '+' || *p == '-') p++;
    if (strcmp(p, ".inf") == 0 || strcmp(p, ".Inf") == 0 ||
        strcmp(p, ".INF") == 0)
        return 1;
    if (p == s && (strcmp(p, ".nan") == 0 || strcmp(p, ".NaN") == 0 ||
                   strcmp(p, ".NAN") == 0))
        return 1;
    if (p[0] == '0' && (p[1] == 'x' || p[1] == 'o' || p[1] == 'b') &&
        p[2] != '\0')
        return strspn(p + 2, "0123456789abcdefABCDEF_") == strlen(p + 2);
    if ((p[0] >= '0' && p[0] <= '9') ||
        (p[0] == '.' && p[1] >= '0' && p[1] <= '9'))
        return strspn(p, "0123456789_.:eE+-") == strlen(p);
    return 0;
}

/* The text can be written plain (block or flow context) and read back
 * as the same text. */
static int plain_safe(const char *s)
{
    size_t n = strlen(s), k;
    if (n == 0) return 0;
    if (strchr("?:,[]{}#&*!|>'\"%@` \t", s[0]) != NULL) return 0;
    if (s[0] == '-' && (s[1] == '\0' || s[1] == ' ' || s[1] == '-'))
        return 0;
    if (strncmp(s, "...", 3) == 0) return 0;
    if (s[n - 1] == ' ' || s[n - 1] == '\t') return 0;
    for (k = 0; k < n; k++) {
        unsigned char ch = (unsigned char)s[k];
        if (ch < 0x20 || ch >= 0x7f) return 0;
        if (strchr(":,[]{}", ch) != NULL) return 0;
        if (ch == '#' && s[k - 1] == ' ') return 0;   /* k > 0: s[0] != '#' */
    }
    return 1;
}

/* Decode one UTF-8 sequence at s: its length (0 if invalid) and *cp. */
static int utf8_decode(const unsigned char *s, unsigned long *cp)
{
    unsigned long v;
    int n, k;
    if (s[0] < 0x80) {
        *cp = s[0];
        return 1;
    }
    if ((s[0] & 0xe0) == 0xc0) { n = 2; v = s[0] & 0x1fu; }
    else if ((s[0] & 0xf0) == 0xe0) { n = 3; v = s[0] & 0x0fu; }
    else if ((s[0] & 0xf8) == 0xf0) { n = 4; v = s[0] & 0x07u; }
    else return 0;
    for (k = 1; k < n; k++) {
        if ((s[k] & 0xc0) != 0x80) return 0;
        v = (v << 6) | (s[k] & 0x3fu);
    }
    if ((n == 2 && v < 0x80) || (n == 3 && v < 0x800) ||
        (n == 4 && (v < 0x10000 || v > 0x10ffff)) ||
        (v >= 0xd800 && v <= 0xdfff))
        return 0;
    *cp = v;
    return n;
}

static void yb_quoted(ybuf *b, const char *s)
{
    const unsigned char *p = (const unsigned char *)s;
    char esc[16];
    yb_put(b, "\"", 1);
    while (*p != '\0' && b->st == PZ_OK) {
        unsigned long cp;
        int n = utf8_decode(p, &cp);
        if (n == 0) {
            b->st = PZ_ERROR_FN(b->c, PZ_ERR_INPUT, "pz_yaml_emit",
                                "cannot write '%.60s': not valid UTF-8", s);
            return;
        }
        esc[0] = '\0';
        switch (cp) {
        case '"': strcpy(esc, "\\\""); break;
        case '\\': strcpy(esc, "\\\\"); break;
        case '\n': strcpy(esc, "\\n"); break;
        case '\t': strcpy(esc, "\\t"); break;
        case '\r': strcpy(esc, "\\r"); break;
        case 0x85: strcpy(esc, "\\N"); break;
        case 0x2028: strcpy(esc, "\\L"); break;
        case 0x2029: strcpy(esc, "\\P"); break;
        default:
            if (cp < 0x20 || (cp >= 0x7f && cp <= 0x9f))
                snprintf(esc, sizeof(esc), "\\x%02lX", cp);
            else if (cp == 0xfeff || cp == 0xfffe || cp == 0xffff)
                snprintf(esc, sizeof(esc), "\\u%04lX", cp);
        }
        if (esc[0] != '\0')
            yb_puts(b, esc);
        else
            yb_put(b, (const char *)p, (size_t)n);
        p += n;
    }
    yb_put(b, "\"", 1);
}

/* Length of s as the emitter may write it: the worst case of quoting and
 * escaping (a control byte becomes up to 4 characters, quotes add 2), so
 * that the limit below holds for what a reader sees. */
static size_t yb_emitted_len(const char *s)
{
    size_t n = 2;
    for (; *s != '\0'; s++)
        n += ((unsigned char)*s < 0x20 || *s == '"' || *s == '\\') ? 4 : 1;
    return n;
}

static void yb_scalar(ybuf *b, const pz_ynode *n, int is_key)
{
    if (is_key && yb_emitted_len(n->str) > PZ_YAML_MAX_KEY) {
        if (b->st == PZ_OK)
            b->st = PZ_ERROR_FN(b->c, PZ_ERR_INPUT, "pz_yaml_emit",
                             "cannot write a key of %zu bytes (at most %d "
                             "once quoted and escaped): '%.40s...'",
                             strlen(n->str), PZ_YAML_MAX_KEY, n->str);
        return;
    }
    if (plain_safe(n->str) && !(n->quoted && reads_as_nonstring(n->str)))
        yb_puts(b, n->str);
    else
        yb_quoted(b, n->str);
}

static void yb_block(ybuf *b, const pz_ynode *n, int indent, int inl);

/* After "key:" -- the value on this line or below it. */
static void yb_value(ybuf *b, const pz_ynode *v, int indent)
{
    if (v->kind == PZ_Y_SCALAR) {
        yb_put(b, " ", 1);
        yb_scalar(b, v, 0);
        yb_put(b, "\n", 1);
    } else if (v->n == 0) {
        yb_puts(b, v->kind == PZ_Y_MAP ? " {}\n" : " []\n");
    } else {
        yb_put(b, "\n", 1);
        yb_block(b, v, indent + 2, 0);
    }
}

/* A collection in block style at the given indent; inl: the first line is
 * already indented (after "- "). */
static void yb_block(ybuf *b, const pz_ynode *n, int indent, int inl)
{
    int k;
    for (k = 0; k < n->n && b->st == PZ_OK; k++) {
        const pz_ynode *v = n->vals[k];
        if (k > 0 || !inl) yb_indent(b, indent);
        if (n->kind == PZ_Y_MAP) {
            yb_scalar(b, n->keys[k], 1);
            yb_put(b, ":", 1);
            yb_value(b, v, indent);
        } else {
            yb_put(b, "- ", 2);
            if (v->kind == PZ_Y_SCALAR) {
                yb_scalar(b, v, 0);
                yb_put(b, "\n", 1);
            } else if (v->n == 0) {
                yb_puts(b, v->kind == PZ_Y_MAP ? "{}\n" : "[]\n");
            } else {
                yb_block(b, v, indent + 2, 1);
            }
        }
    }
}

static int yb_finish(ybuf *b, char **out, size_t *len)
{
    if (b->st == PZ_OK && b->s == NULL) yb_put(b, "", 0);
    if (b->st != PZ_OK) {
        pz_free(b->c, b->s);
        return b->st;
    }
    *out = b->s;
    if (len != NULL) *len = b->n;
    return PZ_OK;
}

int pz_yaml_emit(pz_ctx *c, const pz_ynode *node, char **out, size_t *len)
{
    ybuf b;
    *out = NULL;
    if (len != NULL) *len = 0;
    if (node == NULL) return PZ_ERROR(c, PZ_ERR_INTERNAL, "no node");
    memset(&b, 0, sizeof(b));
    b.c = c;
    if (node->kind == PZ_Y_SCALAR) {
        yb_scalar(&b, node, 0);
        yb_put(&b, "\n", 1);
    } else if (node->n == 0) {
        yb_puts(&b, node->kind == PZ_Y_MAP ? "{}\n" : "[]\n");
    } else {
        yb_block(&b, node, 0, 0);
    }
    return yb_finish(&b, out, len);
}

typedef struct ypair {
    const pz_ynode *key, *val;
} ypair;

static int cmp_pairs(const void *a, const void *b)
{
    return strcmp(((const ypair *)a)->key->str, ((const ypair *)b)->key->str);
}

static void yb_flow(ybuf *b, const pz_ynode *n)
{
    int k;
    ypair *ord;
    if (b->st != PZ_OK) return;
    if (n->kind == PZ_Y_SCALAR) {
        yb_scalar(b, n, 0);
        return;
    }
    if (n->kind == PZ_Y_SEQ) {
        yb_put(b, "[", 1);
        for (k = 0; k < n->n; k++) {
            if (k > 0) yb_put(b, ", ", 2);
            yb_flow(b, n->vals[k]);
        }
        yb_put(b, "]", 1);
        return;
    }
    ord = (ypair *)pz_malloc(b->c, (size_t)n->n, sizeof(ypair));
    if (ord == NULL) {
        b->st = PZ_ERR_NOMEM;
        return;
    }
    for (k = 0; k < n->n; k++) {
        ord[k].key = n->keys[k];
        ord[k].val = n->vals[k];
    }
    qsort(ord, (size_t)n->n, sizeof(ypair), cmp_pairs);  /* keys unique */
    yb_put(b, "{", 1);
    for (k = 0; k < n->n; k++) {
        if (k > 0) yb_put(b, ", ", 2);
        yb_scalar(b, ord[k].key, 1);
        yb_put(b, ": ", 2);
        yb_flow(b, ord[k].val);
    }
    yb_put(b, "}", 1);
    pz_free(b->c, ord);
}

int pz_yaml_canonical(pz_ctx *c, const pz_ynode *node, char **out,
                      size_t *len)
{
    ybuf b;
    *out = NULL;
    if (len != NULL) *len = 0;
    if (node == NULL) return PZ_ERROR(c, PZ_ERR_INTERNAL, "no node");
    memset(&b, 0, sizeof(b));
    b.c = c;
    yb_flow(&b, node);
    return yb_finish(&b, out, len);
}
