/* mesh.c: Gmsh MSH reader (ASCII 4.1 and 2.2) and in-memory mesh builder.
 *
 * Method: the file is read whole, split into lines in place, and parsed
 * section by section ($MeshFormat, $PhysicalNames, $Entities, $Nodes,
 * $Elements; any other section is skipped to its $End marker, as Gmsh
 * itself does).  Node tags are resolved to indices through a sorted copy of
 * the tags after all nodes are read (sections may come in any order as long
 * as $Nodes precedes nothing that needs it: resolution happens at the end).
 * Group membership: MSH 4.1 elements inherit the physical tags of their
 * entity ($Entities); MSH 2.2 elements carry the physical tag as their first
 * tag.  Gmsh 2.2 writes an element once per physical group it belongs to
 * (same tag, same nodes): such repeats are merged into one element that
 * belongs to both groups; a repeated tag with other nodes is an error.
 *
 * Reference: Gmsh reference manual, section "MSH file format" (versions 4.1
 * and 2.2).
 * Failure modes: every fault of the file is PZ_ERR_INPUT "name:line: ...".
 */
#include "fe/mesh.h"
#include "core/mem.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int fe_elem_nnodes(int type)
{
    switch (type) {
    case FE_LINE2: return 2;
    case FE_TRI3: return 3;
    case FE_QUAD4: return 4;
    case FE_POINT: return 1;
    default: return 0;
    }
}

int fe_elem_dim(int type)
{
    switch (type) {
    case FE_LINE2: return 1;
    case FE_TRI3: return 2;
    case FE_QUAD4: return 2;
    case FE_POINT: return 0;
    default: return -1;
    }
}

/* ---- growable arrays ------------------------------------------------- */

static int grow(pz_ctx *c, void **p, size_t *cap, size_t need, size_t size)
{
    size_t nc;
    void *q;
    if (need <= *cap) return PZ_OK;
    nc = *cap ? *cap : 64;
    while (nc < need) nc *= 2;
    q = pz_realloc(c, *p, nc, size);
    if (q == NULL) return PZ_ERR_NOMEM;
    *p = q;
    *cap = nc;
    return PZ_OK;
}

/* ---- the parser state ------------------------------------------------ */

typedef struct physname {
    int dim, tag;
    char *name;
} physname;

typedef struct entphys {   /* 4.1: physical tags of one entity */
    int dim, tag;
    int n;
    int *phys;
} entphys;

typedef struct member {    /* element e belongs to physical (dim, tag) */
    int e, dim, tag;
} member;

typedef struct parser {
    pz_ctx *c;
    const char *name;
    char *buf, *p, *end;
    int line;              /* line number of the last line returned */
    int version;           /* 41 or 22 */
    /* nodes */
    size_t nn, capn;
    int64_t *ntag;
    double *xyz;
    size_t capx;
    int *nline;
    size_t capnl;
    /* elements */
    size_t ne, cape;
    int *etype;
    int64_t *etag;
    int *eline;
    size_t cape2, cape3;
    size_t nen, capen;
    int64_t *enode_tag;    /* node tags, packed */
    int *eent;             /* elementary entity of each element */
    size_t cape4;
    int *eptr;
    size_t capep;
    /* groups */
    size_t nphys, capp;
    physname *phys;
    size_t nent, capent;
    entphys *ent;
    size_t nmem, capm;
    member *mem;
    int seen_format, seen_nodes, seen_elements;
    int binary;            /* MSH 4.1 binary (native little-endian) */
} parser;

/* Errors of the parser are reported as from fe_mesh_read. */
#define MERR(cc, ...) \
    pz_error_at((cc), PZ_ERR_INPUT, "fe_mesh_read", __FILE__, __LINE__, \
                __VA_ARGS__)

static char *next_line(parser *ps)
{
    char *s, *q;
    if (ps->p >= ps->end) return NULL;
    s = ps->p;
    q = memchr(s, '\n', (size_t)(ps->end - s));
    if (q == NULL) q = ps->end;
    *q = '\0';
    ps->p = q < ps->end ? q + 1 : ps->end;
    if (q > s && q[-1] == '\r') q[-1] = '\0';
    ps->line++;
    return s;
}

static int perr(parser *ps, const char *fmt, const char *item)
{
    return MERR(ps->c, "%s:%d: %s%s", ps->name, ps->line,
                    fmt, item ? item : "");
}

static void skip_ws(const char **s)
{
    while (**s == ' ' || **s == '\t') (*s)++;
}

/* Parse an integer token; 0 on success. */
static int tok_i64(const char **s, int64_t *v)
{
    char *e;
    long long x;
    skip_ws(s);
    if (**s == '\0') return -1;
    errno = 0;
    x = strtoll(*s, &e, 10);
    if (e == *s || errno != 0 || (*e != '\0' && *e != ' ' && *e != '\t'))
        return -1;
    *s = e;
    *v = (int64_t)x;
    return 0;
}

static int tok_int(const char **s, int *v)
{
    int64_t x;
    if (tok_i64(s, &x) != 0 || x < -2147483647LL || x > 2147483647LL)
        return -1;
    *v = (int)x;
    return 0;
}

/* A real token; returns 1 for a number that is not finite, -1 for no
 * number, 0 ok. */
static int tok_real(const char **s, double *v)
{
    char *e;
    skip_ws(s);
    if (**s == '\0') return -1;
    *v = strtod(*s, &e);
    if (e == *s || (*e != '\0' && *e != ' ' && *e != '\t')) return -1;
    *s = e;
    return isfinite(*v) ? 0 : 1;
}

static int at_end(const char *s)
{
    skip_ws(&s);
    return *s == '\0';
}

/* Expect the line "$EndX". */
static int expect_end(parser *ps, const char *sect)
{
    char want[64];
    char *l = next_line(ps);
    snprintf(want, sizeof(want), "$End%s", sect);
    if (l == NULL)
        return perr(ps, "truncated file: missing ", want);
    if (strcmp(l, want) != 0)
        return MERR(ps->c,
                        "%s:%d: expected %s, found '%.40s' (count in the "
                        "section header does not match its entries)",
                        ps->name, ps->line, want, l);
    return PZ_OK;
}

static char *need_line(parser *ps, const char *sect)
{
    char *l = next_line(ps);
    if (l == NULL) {
        MERR(ps->c, "%s:%d: truncated file inside $%s",
                 ps->name, ps->line, sect);
        return NULL;
    }
    if (l[0] == '$') {
        MERR(ps->c,
                 "%s:%d: section $%s ends early at '%.40s' (fewer entries "
                 "than its header announces)", ps->name, ps->line, sect, l);
        return NULL;
    }
    return l;
}

/* ---- sections -------------------------------------------------------- */

static int parse_format(parser *ps)
{
    const char *s;
    double ver;
    int ftype, dsize;
    char *l = need_line(ps, "MeshFormat");
    if (l == NULL) return ps->c->status;
    s = l;
    if (tok_real(&s, &ver) != 0 || tok_int(&s, &ftype) != 0 ||
        tok_int(&s, &dsize) != 0 || !at_end(s))
        return perr(ps, "bad $MeshFormat line: ", l);
    if (fabs(ver - 4.1) < 1e-9) ps->version = 41;
    else if (fabs(ver - 2.2) < 1e-9) ps->version = 22;
    else
        return MERR(ps->c,
                        "%s:%d: MSH version %g is not supported (use 4.1 or "
                        "2.2: gmsh -format msh41 or msh22)", ps->name,
                        ps->line, ver);
    if (ftype != 0) {
        int one;
        if (ps->version != 41 || dsize != 8)
            return MERR(ps->c, "%s:%d: binary MSH is read in version 4.1 "
                        "with 8-byte sizes only (write ASCII: gmsh "
                        "-format msh41)", ps->name, ps->line);
        if (ps->end - ps->p < 4)
            return MERR(ps->c, "%s:%d: truncated binary $MeshFormat",
                        ps->name, ps->line);
        memcpy(&one, ps->p, sizeof(one));
        if (one != 1)
            return MERR(ps->c, "%s:%d: binary MSH of another byte order "
                        "(the endianness word is %d, not 1)", ps->name,
                        ps->line, one);
        ps->p += 4;
        if (ps->p < ps->end && *ps->p == '\n') ps->p++;
        ps->binary = 1;
    }
    ps->seen_format = 1;
    return expect_end(ps, "MeshFormat");
}

static int parse_physnames(parser *ps)
{
    int n, k, st;
    const char *s;
    char *l = need_line(ps, "PhysicalNames");
    if (l == NULL) return ps->c->status;
    s = l;
    if (tok_int(&s, &n) != 0 || n < 0 || !at_end(s))
        return perr(ps, "bad count in $PhysicalNames: ", l);
    for (k = 0; k < n; k++) {
        int dim, tag;
        const char *q, *r;
        physname *pn;
        size_t len;
        l = need_line(ps, "PhysicalNames");
        if (l == NULL) return ps->c->status;
        s = l;
        if (tok_int(&s, &dim) != 0 || tok_int(&s, &tag) != 0 || dim < 0 ||
            dim > 3)
            return perr(ps, "bad physical name line: ", l);
        skip_ws(&s);
        if (*s != '"' || (r = strchr(s + 1, '"')) == NULL || !at_end(r + 1))
            return perr(ps, "physical name not in double quotes: ", l);
        q = s + 1;
        len = (size_t)(r - q);
        if (len == 0) return perr(ps, "empty physical name", NULL);
        st = grow(ps->c, (void **)&ps->phys, &ps->capp, ps->nphys + 1,
                  sizeof(physname));
        if (st) return st;
        pn = &ps->phys[ps->nphys];
        pn->name = (char *)pz_malloc(ps->c, len + 1, 1);
        if (pn->name == NULL) return PZ_ERR_NOMEM;
        memcpy(pn->name, q, len);
        pn->name[len] = '\0';
        pn->dim = dim;
        pn->tag = tag;
        ps->nphys++;
        {
            size_t j;
            for (j = 0; j + 1 < ps->nphys; j++) {
                if (ps->phys[j].dim == dim && ps->phys[j].tag == tag)
                    return perr(ps, "duplicate physical tag: ", l);
                if (strcmp(ps->phys[j].name, pn->name) == 0 &&
                    ps->phys[j].dim == dim)
                    return perr(ps, "duplicate physical name: ", pn->name);
            }
        }
    }
    return expect_end(ps, "PhysicalNames");
}

static int parse_entities(parser *ps)
{
    int cnt[4], d, k, st;
    const char *s;
    char *l = need_line(ps, "Entities");
    if (l == NULL) return ps->c->status;
    s = l;
    for (d = 0; d < 4; d++)
        if (tok_int(&s, &cnt[d]) != 0 || cnt[d] < 0)
            return perr(ps, "bad counts in $Entities: ", l);
    if (!at_end(s)) return perr(ps, "bad counts in $Entities: ", l);
    for (d = 0; d < 4; d++) {
        for (k = 0; k < cnt[d]; k++) {
            int tag, np, j;
            double x;
            entphys *ep;
            l = need_line(ps, "Entities");
            if (l == NULL) return ps->c->status;
            s = l;
            if (tok_int(&s, &tag) != 0)
                return perr(ps, "bad entity line: ", l);
            for (j = 0; j < (d == 0 ? 3 : 6); j++)
                if (tok_real(&s, &x) < 0)
                    return perr(ps, "bad entity bounding box: ", l);
            if (tok_int(&s, &np) != 0 || np < 0 ||
                (size_t)np > strlen(s) / 2)
                return perr(ps, "bad physical tag count in entity: ", l);
            st = grow(ps->c, (void **)&ps->ent, &ps->capent, ps->nent + 1,
                      sizeof(entphys));
            if (st) return st;
            ep = &ps->ent[ps->nent];
            ep->dim = d;
            ep->tag = tag;
            ep->n = 0;
            ep->phys = (int *)pz_malloc(ps->c, (size_t)np + 1, sizeof(int));
            if (ep->phys == NULL) return PZ_ERR_NOMEM;
            ps->nent++;
            for (j = 0; j < np; j++) {
                int pt;
                if (tok_int(&s, &pt) != 0)
                    return perr(ps, "missing physical tag in entity: ", l);
                ep->phys[ep->n++] = pt < 0 ? -pt : pt;
            }
            /* the bounding entities that follow are not needed */
        }
    }
    return expect_end(ps, "Entities");
}

static int add_node(parser *ps, int64_t tag, const double x[3])
{
    int st;
    st = grow(ps->c, (void **)&ps->ntag, &ps->capn, ps->nn + 1,
              sizeof(int64_t));
    if (!st) st = grow(ps->c, (void **)&ps->xyz, &ps->capx, 3 * (ps->nn + 1),
                       sizeof(double));
    if (!st) st = grow(ps->c, (void **)&ps->nline, &ps->capnl, ps->nn + 1,
                       sizeof(int));
    if (st) return st;
    ps->ntag[ps->nn] = tag;
    memcpy(ps->xyz + 3 * ps->nn, x, 3 * sizeof(double));
    ps->nline[ps->nn] = ps->line;
    ps->nn++;
    return PZ_OK;
}

static int read_xyz(parser *ps, const char *s, double x[3], const char *l,
                    int extra)
{
    int j, r;
    for (j = 0; j < 3; j++) {
        r = tok_real(&s, &x[j]);
        if (r < 0) return perr(ps, "bad node coordinates: ", l);
        if (r > 0)
            return perr(ps, "node coordinate is NaN or infinite: ", l);
    }
    for (j = 0; j < extra; j++) {
        double u;
        if (tok_real(&s, &u) < 0)
            return perr(ps, "bad parametric coordinates: ", l);
    }
    if (!at_end(s)) return perr(ps, "trailing text after coordinates: ", l);
    return PZ_OK;
}

static int parse_nodes(parser *ps)
{
    const char *s;
    char *l;
    int st;
    if (ps->seen_nodes) return perr(ps, "second $Nodes section", NULL);
    ps->seen_nodes = 1;
    l = need_line(ps, "Nodes");
    if (l == NULL) return ps->c->status;
    s = l;
    if (ps->version == 22) {
        int64_t n, k;
        if (tok_i64(&s, &n) != 0 || n < 0 || !at_end(s))
            return perr(ps, "bad node count: ", l);
        for (k = 0; k < n; k++) {
            int64_t tag;
            double x[3];
            l = need_line(ps, "Nodes");
            if (l == NULL) return ps->c->status;
            s = l;
            if (tok_i64(&s, &tag) != 0 || tag <= 0)
                return perr(ps, "bad node tag: ", l);
            st = read_xyz(ps, s, x, l, 0);
            if (!st) st = add_node(ps, tag, x);
            if (st) return st;
        }
    } else {
        int64_t nb, ntot, mn, mx, b, k, done = 0;
        if (tok_i64(&s, &nb) != 0 || tok_i64(&s, &ntot) != 0 ||
            tok_i64(&s, &mn) != 0 || tok_i64(&s, &mx) != 0 || nb < 0 ||
            ntot < 0 || !at_end(s))
            return perr(ps, "bad $Nodes header: ", l);
        for (b = 0; b < nb; b++) {
            int edim, etag, par;
            int64_t nin;
            int64_t first = (int64_t)ps->nn;
            l = need_line(ps, "Nodes");
            if (l == NULL) return ps->c->status;
            s = l;
            if (tok_int(&s, &edim) != 0 || tok_int(&s, &etag) != 0 ||
                tok_int(&s, &par) != 0 || tok_i64(&s, &nin) != 0 ||
                nin < 0 || edim < 0 || edim > 3 || !at_end(s))
                return perr(ps, "bad node block header: ", l);
            for (k = 0; k < nin; k++) {
                int64_t tag;
                double zero[3] = {0, 0, 0};
                l = need_line(ps, "Nodes");
                if (l == NULL) return ps->c->status;
                s = l;
                if (tok_i64(&s, &tag) != 0 || tag <= 0 || !at_end(s))
                    return perr(ps, "bad node tag: ", l);
                st = add_node(ps, tag, zero);
                if (st) return st;
            }
            for (k = 0; k < nin; k++) {
                double x[3];
                l = need_line(ps, "Nodes");
                if (l == NULL) return ps->c->status;
                st = read_xyz(ps, l, x, l, par ? edim : 0);
                if (st) return st;
                memcpy(ps->xyz + 3 * (first + k), x, sizeof(x));
                ps->nline[first + k] = ps->line;
            }
            done += nin;
        }
        if (done != ntot)
            return MERR(ps->c,
                            "%s:%d: $Nodes header announces %lld nodes, the "
                            "blocks hold %lld", ps->name, ps->line,
                            (long long)ntot, (long long)done);
    }
    return expect_end(ps, "Nodes");
}

static int add_member(parser *ps, int e, int dim, int tag)
{
    int st = grow(ps->c, (void **)&ps->mem, &ps->capm, ps->nmem + 1,
                  sizeof(member));
    if (st) return st;
    ps->mem[ps->nmem].e = e;
    ps->mem[ps->nmem].dim = dim;
    ps->mem[ps->nmem].tag = tag;
    ps->nmem++;
    return PZ_OK;
}

/* Append an element with node tags nt (fe_elem_nnodes(type) of them), or,
 * when nt is NULL, with the tags that follow in s. */
static int add_elem_tags(parser *ps, int type, int64_t tag, int ent,
                         const char *s, const int64_t *ntg)
{
    int nv = fe_elem_nnodes(type), j, st;
    char item[96];
    if (nv == 0) {
        snprintf(item, sizeof(item), "%d (element %lld; supported: 1 line, "
                 "2 triangle, 3 quadrangle, 15 point)", type, (long long)tag);
        return perr(ps, "unsupported element type ", item);
    }
    st = grow(ps->c, (void **)&ps->etype, &ps->cape, ps->ne + 1, sizeof(int));
    if (!st) st = grow(ps->c, (void **)&ps->etag, &ps->cape2, ps->ne + 1,
                       sizeof(int64_t));
    if (!st) st = grow(ps->c, (void **)&ps->eline, &ps->cape3, ps->ne + 1,
                       sizeof(int));
    if (!st) st = grow(ps->c, (void **)&ps->eptr, &ps->capep, ps->ne + 2,
                       sizeof(int));
    if (!st) st = grow(ps->c, (void **)&ps->eent, &ps->cape4, ps->ne + 1,
                       sizeof(int));
    if (!st) st = grow(ps->c, (void **)&ps->enode_tag, &ps->capen,
                       ps->nen + (size_t)nv, sizeof(int64_t));
    if (st) return st;
    for (j = 0; j < nv; j++) {
        int64_t nt;
        if (ntg != NULL) nt = ntg[j];
        else if (tok_i64(&s, &nt) != 0) nt = 0;
        if (nt <= 0) {
            snprintf(item, sizeof(item), "%lld", (long long)tag);
            return perr(ps, "missing or bad node tag in element ", item);
        }
        ps->enode_tag[ps->nen + (size_t)j] = nt;
    }
    if (ntg == NULL && !at_end(s)) {
        snprintf(item, sizeof(item), "%lld (more nodes than its type has)",
                 (long long)tag);
        return perr(ps, "trailing text in element ", item);
    }
    if (ps->ne == 0) ps->eptr[0] = 0;
    ps->etype[ps->ne] = type;
    ps->etag[ps->ne] = tag;
    ps->eline[ps->ne] = ps->line;
    ps->eent[ps->ne] = ent;
    ps->nen += (size_t)nv;
    ps->eptr[ps->ne + 1] = (int)ps->nen;
    ps->ne++;
    return PZ_OK;
}

static int add_elem(parser *ps, int type, int64_t tag, int ent,
                    const char *s)
{
    return add_elem_tags(ps, type, tag, ent, s, NULL);
}

/* ---- MSH 4.1 binary -------------------------------------------------- */

/* Read n bytes at the cursor; "name: byte OFFSET (binary $sect): ..." on
 * truncation. */
static int bin_read(parser *ps, void *dst, size_t n, const char *sect)
{
    if ((size_t)(ps->end - ps->p) < n)
        return MERR(ps->c, "%s: byte %ld (binary $%s): truncated file",
                    ps->name, (long)(ps->p - ps->buf), sect);
    memcpy(dst, ps->p, n);
    ps->p += n;
    return PZ_OK;
}

static int bin_size(parser *ps, size_t *v, const char *sect)
{
    uint64_t x = 0;
    int st = bin_read(ps, &x, 8, sect);
    if (st) return st;
    if (x > (uint64_t)1 << 40)
        return MERR(ps->c, "%s: byte %ld (binary $%s): count %llu is not "
                    "plausible", ps->name, (long)(ps->p - ps->buf - 8), sect,
                    (unsigned long long)x);
    *v = (size_t)x;
    return PZ_OK;
}

/* A count of items of at least item bytes each, which must fit in the
 * bytes left (a forged count cannot make the reader allocate). */
static int bin_count(parser *ps, size_t *v, size_t item, const char *sect)
{
    int st = bin_size(ps, v, sect);
    if (st) return st;
    if (*v > (size_t)(ps->end - ps->p) / item)
        return MERR(ps->c, "%s: byte %ld (binary $%s): count %zu exceeds "
                    "what is left of the file (truncated or corrupt)",
                    ps->name, (long)(ps->p - ps->buf - 8), sect, *v);
    return PZ_OK;
}

static int bin_int(parser *ps, int *v, const char *sect)
{
    int32_t x = 0;
    int st = bin_read(ps, &x, 4, sect);
    *v = x;
    return st;
}

/* After the binary data: an optional newline, then "$End<sect>". */
static int bin_end(parser *ps, const char *sect)
{
    if (ps->p < ps->end && *ps->p == '\n') ps->p++;
    return expect_end(ps, sect);
}

static int parse_entities_bin(parser *ps)
{
    size_t cnt[4], k, j, nb;
    int d, st;
    for (d = 0; d < 4; d++)
        if ((st = bin_count(ps, &cnt[d], 36, "Entities")) != 0) return st;
    for (d = 0; d < 4; d++)
        for (k = 0; k < cnt[d]; k++) {
            int tag;
            double box[6];
            size_t np;
            entphys *ep;
            if ((st = bin_int(ps, &tag, "Entities")) != 0) return st;
            if ((st = bin_read(ps, box, (d == 0 ? 3 : 6) * sizeof(double),
                               "Entities")) != 0) return st;
            if ((st = bin_count(ps, &np, 4, "Entities")) != 0) return st;
            st = grow(ps->c, (void **)&ps->ent, &ps->capent, ps->nent + 1,
                      sizeof(entphys));
            if (st) return st;
            ep = &ps->ent[ps->nent];
            ep->dim = d;
            ep->tag = tag;
            ep->n = 0;
            ep->phys = (int *)pz_malloc(ps->c, np + 1, sizeof(int));
            if (ep->phys == NULL) return PZ_ERR_NOMEM;
            ps->nent++;
            for (j = 0; j < np; j++) {
                int pt;
                if ((st = bin_int(ps, &pt, "Entities")) != 0) return st;
                ep->phys[ep->n++] = pt < 0 ? -pt : pt;
            }
            if (d > 0) {                      /* bounding entities */
                if ((st = bin_count(ps, &nb, 4, "Entities")) != 0) return st;
                for (j = 0; j < nb; j++) {
                    int bt;
                    if ((st = bin_int(ps, &bt, "Entities")) != 0) return st;
                }
            }
        }
    return bin_end(ps, "Entities");
}

static int parse_nodes_bin(parser *ps)
{
    size_t nb, ntot, mn, mx, b, k, done = 0;
    int st;
    if (ps->seen_nodes) return perr(ps, "second $Nodes section", NULL);
    ps->seen_nodes = 1;
    if ((st = bin_count(ps, &nb, 20, "Nodes")) != 0 ||
        (st = bin_size(ps, &ntot, "Nodes")) != 0 ||
        (st = bin_size(ps, &mn, "Nodes")) != 0 ||
        (st = bin_size(ps, &mx, "Nodes")) != 0)
        return st;
    for (b = 0; b < nb; b++) {
        int edim, etag, par;
        size_t nin, first = ps->nn;
        if ((st = bin_int(ps, &edim, "Nodes")) != 0 ||
            (st = bin_int(ps, &etag, "Nodes")) != 0 ||
            (st = bin_int(ps, &par, "Nodes")) != 0 ||
            (st = bin_count(ps, &nin, 32, "Nodes")) != 0)
            return st;
        if (edim < 0 || edim > 3)
            return MERR(ps->c, "%s: byte %ld (binary $Nodes): bad entity "
                        "dimension %d", ps->name, (long)(ps->p - ps->buf),
                        edim);
        for (k = 0; k < nin; k++) {
            uint64_t tag = 0;
            double zero[3] = {0, 0, 0};
            if ((st = bin_read(ps, &tag, 8, "Nodes")) != 0) return st;
            if (tag == 0 || tag > (uint64_t)INT64_MAX)
                return MERR(ps->c, "%s: byte %ld (binary $Nodes): bad node "
                            "tag %llu", ps->name, (long)(ps->p - ps->buf - 8),
                            (unsigned long long)tag);
            if ((st = add_node(ps, (int64_t)tag, zero)) != 0) return st;
            ps->nline[ps->nn - 1] = 0;
        }
        for (k = 0; k < nin; k++) {
            double x[6];
            int nx = 3 + (par ? edim : 0), q;
            if ((st = bin_read(ps, x, (size_t)nx * sizeof(double), "Nodes")))
                return st;
            for (q = 0; q < 3; q++)
                if (!isfinite(x[q]))
                    return MERR(ps->c, "%s: byte %ld (binary $Nodes): node "
                                "%lld: coordinate is NaN or infinite",
                                ps->name, (long)(ps->p - ps->buf),
                                (long long)ps->ntag[first + k]);
            memcpy(ps->xyz + 3 * (first + k), x, 3 * sizeof(double));
        }
        done += nin;
    }
    if (done != ntot)
        return MERR(ps->c, "%s: binary $Nodes header announces %zu nodes, "
                    "the blocks hold %zu", ps->name, ntot, done);
    return bin_end(ps, "Nodes");
}

static const entphys *find_entity(const parser *ps, int dim, int tag);

static int parse_elements_bin(parser *ps)
{
    size_t nb, ntot, mn, mx, b, k, done = 0;
    int st;
    if (ps->seen_elements) return perr(ps, "second $Elements section", NULL);
    ps->seen_elements = 1;
    if ((st = bin_count(ps, &nb, 20, "Elements")) != 0 ||
        (st = bin_size(ps, &ntot, "Elements")) != 0 ||
        (st = bin_size(ps, &mn, "Elements")) != 0 ||
        (st = bin_size(ps, &mx, "Elements")) != 0)
        return st;
    for (b = 0; b < nb; b++) {
        int edim, etag, type, nv, j;
        size_t nin;
        const entphys *ep;
        if ((st = bin_int(ps, &edim, "Elements")) != 0 ||
            (st = bin_int(ps, &etag, "Elements")) != 0 ||
            (st = bin_int(ps, &type, "Elements")) != 0 ||
            (st = bin_count(ps, &nin, 16, "Elements")) != 0)
            return st;
        nv = fe_elem_nnodes(type);
        if (nv == 0 || fe_elem_dim(type) != edim)
            return MERR(ps->c, "%s: byte %ld (binary $Elements): "
                        "unsupported element type %d in the block of "
                        "entity (%d, %d) (supported: 1 line, 2 triangle, 3 "
                        "quadrangle, 15 point)", ps->name,
                        (long)(ps->p - ps->buf), type, edim, etag);
        ep = find_entity(ps, edim, etag);
        for (k = 0; k < nin; k++) {
            uint64_t raw[5];
            int64_t tags[4];
            if ((st = bin_read(ps, raw, (size_t)(nv + 1) * 8, "Elements")))
                return st;
            for (j = 0; j < nv; j++)
                tags[j] = raw[j + 1] > (uint64_t)INT64_MAX
                              ? 0 : (int64_t)raw[j + 1];
            if (raw[0] == 0 || raw[0] > (uint64_t)INT64_MAX)
                return MERR(ps->c, "%s: byte %ld (binary $Elements): bad "
                            "element tag", ps->name,
                            (long)(ps->p - ps->buf));
            st = add_elem_tags(ps, type, (int64_t)raw[0], etag, "", tags);
            if (st) return st;
            ps->eline[ps->ne - 1] = 0;
            for (j = 0; ep != NULL && j < ep->n; j++) {
                st = add_member(ps, (int)ps->ne - 1, edim, ep->phys[j]);
                if (st) return st;
            }
        }
        done += nin;
    }
    if (done != ntot)
        return MERR(ps->c, "%s: binary $Elements header announces %zu "
                    "elements, the blocks hold %zu", ps->name, ntot, done);
    return bin_end(ps, "Elements");
}

static const entphys *find_entity(const parser *ps, int dim, int tag)
{
    size_t k;
    for (k = 0; k < ps->nent; k++)
        if (ps->ent[k].dim == dim && ps->ent[k].tag == tag)
            return &ps->ent[k];
    return NULL;
}

static int parse_elements(parser *ps)
{
    const char *s;
    char *l;
    int st;
    if (ps->seen_elements) return perr(ps, "second $Elements section", NULL);
    ps->seen_elements = 1;
    l = need_line(ps, "Elements");
    if (l == NULL) return ps->c->status;
    s = l;
    if (ps->version == 22) {
        int64_t n, k;
        if (tok_i64(&s, &n) != 0 || n < 0 || !at_end(s))
            return perr(ps, "bad element count: ", l);
        for (k = 0; k < n; k++) {
            int64_t tag;
            int type, ntags, j, phys = 0, elem = 0;
            l = need_line(ps, "Elements");
            if (l == NULL) return ps->c->status;
            s = l;
            if (tok_i64(&s, &tag) != 0 || tag <= 0 || tok_int(&s, &type) != 0
                || tok_int(&s, &ntags) != 0 || ntags < 0)
                return perr(ps, "bad element line: ", l);
            for (j = 0; j < ntags; j++) {
                int t;
                if (tok_int(&s, &t) != 0)
                    return perr(ps, "bad element tags: ", l);
                if (j == 0) phys = t;
                if (j == 1) elem = t;
            }
            st = add_elem(ps, type, tag, elem, s);
            if (st) return st;
            if (phys > 0) {
                st = add_member(ps, (int)ps->ne - 1, fe_elem_dim(type), phys);
                if (st) return st;
            }
        }
    } else {
        int64_t nb, ntot, mn, mx, b, k, done = 0;
        if (tok_i64(&s, &nb) != 0 || tok_i64(&s, &ntot) != 0 ||
            tok_i64(&s, &mn) != 0 || tok_i64(&s, &mx) != 0 || nb < 0 ||
            ntot < 0 || !at_end(s))
            return perr(ps, "bad $Elements header: ", l);
        for (b = 0; b < nb; b++) {
            int edim, etag, type;
            int64_t nin;
            const entphys *ep;
            l = need_line(ps, "Elements");
            if (l == NULL) return ps->c->status;
            s = l;
            if (tok_int(&s, &edim) != 0 || tok_int(&s, &etag) != 0 ||
                tok_int(&s, &type) != 0 || tok_i64(&s, &nin) != 0 ||
                nin < 0 || !at_end(s))
                return perr(ps, "bad element block header: ", l);
            if (fe_elem_nnodes(type) == 0) {
                char item[160];
                snprintf(item, sizeof(item), "%d in the block of entity (%d, "
                         "%d) (supported: 1 line, 2 triangle, 3 quadrangle, "
                         "15 point)", type, edim, etag);
                return perr(ps, "unsupported element type ", item);
            }
            if (fe_elem_dim(type) != edim)
                return perr(ps, "element type does not match the block's "
                            "entity dimension: ", l);
            ep = find_entity(ps, edim, etag);
            for (k = 0; k < nin; k++) {
                int64_t tag;
                int j;
                l = need_line(ps, "Elements");
                if (l == NULL) return ps->c->status;
                s = l;
                if (tok_i64(&s, &tag) != 0 || tag <= 0)
                    return perr(ps, "bad element tag: ", l);
                st = add_elem(ps, type, tag, etag, s);
                if (st) return st;
                if (ep != NULL)
                    for (j = 0; j < ep->n; j++) {
                        st = add_member(ps, (int)ps->ne - 1, edim,
                                        ep->phys[j]);
                        if (st) return st;
                    }
            }
            done += nin;
        }
        if (done != ntot)
            return MERR(ps->c,
                            "%s:%d: $Elements header announces %lld "
                            "elements, the blocks hold %lld", ps->name,
                            ps->line, (long long)ntot, (long long)done);
    }
    return expect_end(ps, "Elements");
}

static int skip_section(parser *ps, const char *head)
{
    char want[256];
    char *l;
    int start = ps->line;
    snprintf(want, sizeof(want), "$End%s", head + 1);
    while ((l = next_line(ps)) != NULL)
        if (strcmp(l, want) == 0) return PZ_OK;
    return MERR(ps->c,
                    "%s:%d: truncated file: section %s (line %d) has no %s",
                    ps->name, ps->line, head, start, want);
}

/* ---- building the mesh ----------------------------------------------- */

typedef struct tagidx {
    int64_t tag;
    int idx;
} tagidx;

static int cmp_tagidx(const void *a, const void *b)
{
    const tagidx *x = (const tagidx *)a, *y = (const tagidx *)b;
    if (x->tag != y->tag) return x->tag < y->tag ? -1 : 1;
    return x->idx < y->idx ? -1 : (x->idx > y->idx);
}

static int cmp_int(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return x < y ? -1 : (x > y);
}

/* Build the tag lookup of mesh nodes; duplicates reported with lines. */
static int build_lookup(pz_ctx *c, fe_mesh *m, const int *lines)
{
    tagidx *t = NULL;
    int k, st = PZ_OK;
    t = (tagidx *)pz_malloc(c, (size_t)m->nnode + 1, sizeof(tagidx));
    m->sorted_tag = (int64_t *)pz_malloc(c, (size_t)m->nnode + 1,
                                         sizeof(int64_t));
    m->sorted_idx = (int *)pz_malloc(c, (size_t)m->nnode + 1, sizeof(int));
    if (t == NULL || m->sorted_tag == NULL || m->sorted_idx == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (k = 0; k < m->nnode; k++) {
        t[k].tag = m->ntag[k];
        t[k].idx = k;
    }
    qsort(t, (size_t)m->nnode, sizeof(tagidx), cmp_tagidx);
    for (k = 0; k < m->nnode; k++) {
        if (k > 0 && t[k].tag == t[k - 1].tag) {
            st = MERR(c,
                          "%s:%d: duplicate node tag %lld (first at line %d)",
                          m->path, lines ? lines[t[k].idx] : 0,
                          (long long)t[k].tag,
                          lines ? lines[t[k - 1].idx] : 0);
            goto done;
        }
        m->sorted_tag[k] = t[k].tag;
        m->sorted_idx[k] = t[k].idx;
    }
done:
    pz_free(c, t);
    return st;
}

int fe_mesh_node_index(const fe_mesh *m, int64_t tag)
{
    int lo = 0, hi = m->nnode - 1;
    while (lo <= hi) {
        int mid = lo + (hi - lo) / 2;
        if (m->sorted_tag[mid] == tag) return m->sorted_idx[mid];
        if (m->sorted_tag[mid] < tag) lo = mid + 1;
        else hi = mid - 1;
    }
    return -1;
}

/* Fill group g's node list from its elements. */
static int group_nodes(pz_ctx *c, const fe_mesh *m, fe_group *g)
{
    int k, j, n = 0, cnt = 0;
    for (k = 0; k < g->nelem; k++)
        cnt += m->eptr[g->elem[k] + 1] - m->eptr[g->elem[k]];
    g->node = (int *)pz_malloc(c, (size_t)cnt + 1, sizeof(int));
    if (g->node == NULL) return PZ_ERR_NOMEM;
    for (k = 0; k < g->nelem; k++)
        for (j = m->eptr[g->elem[k]]; j < m->eptr[g->elem[k] + 1]; j++)
            g->node[n++] = m->enode[j];
    qsort(g->node, (size_t)n, sizeof(int), cmp_int);
    cnt = 0;
    for (k = 0; k < n; k++)
        if (k == 0 || g->node[k] != g->node[cnt - 1]) g->node[cnt++] = g->node[k];
    g->nnode = cnt;
    return PZ_OK;
}

static int cmp_member(const void *a, const void *b)
{
    const member *x = (const member *)a, *y = (const member *)b;
    if (x->dim != y->dim) return x->dim < y->dim ? -1 : 1;
    if (x->tag != y->tag) return x->tag < y->tag ? -1 : 1;
    return x->e < y->e ? -1 : (x->e > y->e);
}

/* Order of elements by (entity, type, node tags); 0 when equal. */
static int cmp_elem_key(const void *pa, const void *pb, void *data)
{
    const parser *ps = (const parser *)data;
    int a = *(const int *)pa, b = *(const int *)pb, j;
    if (ps->eent[a] != ps->eent[b]) return ps->eent[a] < ps->eent[b] ? -1 : 1;
    if (ps->etype[a] != ps->etype[b])
        return ps->etype[a] < ps->etype[b] ? -1 : 1;
    for (j = 0; j < ps->eptr[a + 1] - ps->eptr[a]; j++) {
        int64_t x = ps->enode_tag[ps->eptr[a] + j];
        int64_t y = ps->enode_tag[ps->eptr[b] + j];
        if (x != y) return x < y ? -1 : 1;
    }
    return 0;
}

/* The same, then by index (a total order for qsort_r). */
static int cmp_elem_nodes(const void *pa, const void *pb, void *data)
{
    int r = cmp_elem_key(pa, pb, data);
    int a = *(const int *)pa, b = *(const int *)pb;
    if (r != 0) return r;
    return a < b ? -1 : (a > b);
}

static int finish(parser *ps, fe_mesh **out)
{
    pz_ctx *c = ps->c;
    fe_mesh *m = NULL;
    tagidx *et = NULL;
    int *remap = NULL;
    size_t k;
    int st = PZ_OK, e, ne;
    if (!ps->seen_format) {
        st = MERR(ps->c, "%s:1: not a Gmsh mesh: no "
                      "$MeshFormat section", ps->name);
        goto done;
    }
    if (!ps->seen_nodes || !ps->seen_elements) {
        st = MERR(ps->c, "%s:%d: truncated mesh: no %s section",
                      ps->name, ps->line,
                      !ps->seen_nodes ? "$Nodes" : "$Elements");
        goto done;
    }
    m = (fe_mesh *)pz_calloc(c, 1, sizeof(fe_mesh));
    if (m == NULL) { st = PZ_ERR_NOMEM; goto done; }
    m->path = pz_strdup(c, ps->name);
    if (m->path == NULL) { st = PZ_ERR_NOMEM; goto done; }
    m->nnode = (int)ps->nn;
    m->ntag = ps->ntag; ps->ntag = NULL;
    m->xyz = ps->xyz; ps->xyz = NULL;
    if (m->ntag == NULL) {
        m->ntag = (int64_t *)pz_malloc(c, 1, sizeof(int64_t));
        m->xyz = (double *)pz_malloc(c, 3, sizeof(double));
        if (m->ntag == NULL || m->xyz == NULL) { st = PZ_ERR_NOMEM; goto done; }
    }
    st = build_lookup(c, m, ps->nline);
    if (st) goto done;

    /* element tags: merge Gmsh 2.2 repeats, refuse other duplicates */
    et = (tagidx *)pz_malloc(c, ps->ne + 1, sizeof(tagidx));
    remap = (int *)pz_malloc(c, ps->ne + 1, sizeof(int));
    if (et == NULL || remap == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (k = 0; k < ps->ne; k++) {
        et[k].tag = ps->etag[k];
        et[k].idx = (int)k;
        remap[k] = (int)k;
    }
    qsort(et, ps->ne, sizeof(tagidx), cmp_tagidx);
    for (k = 1; k < ps->ne; k++) {
        int a = et[k - 1].idx, b = et[k].idx, same, j;
        if (et[k].tag != et[k - 1].tag) continue;
        a = remap[a];
        same = ps->version == 22 && ps->etype[a] == ps->etype[b];
        for (j = 0; same && j < ps->eptr[a + 1] - ps->eptr[a]; j++)
            same = ps->enode_tag[ps->eptr[a] + j] ==
                   ps->enode_tag[ps->eptr[b] + j];
        if (!same) {
            st = MERR(ps->c,
                          "%s:%d: duplicate element tag %lld (first at line "
                          "%d)", ps->name, ps->eline[b],
                          (long long)et[k].tag, ps->eline[a]);
            goto done;
        }
        remap[b] = a;     /* same element listed for another group */
    }
    if (ps->version == 22) {
        /* Gmsh 2.2 writes an element once per physical group, with a new
         * tag each time: merge elements of one entity with equal nodes */
        int *ord = (int *)pz_malloc(c, ps->ne + 1, sizeof(int));
        if (ord == NULL) { st = PZ_ERR_NOMEM; goto done; }
        for (k = 0; k < ps->ne; k++) ord[k] = (int)k;
        qsort_r(ord, ps->ne, sizeof(int), cmp_elem_nodes, ps);
        for (k = 1; k < ps->ne; k++) {
            int a = ord[k - 1], b = ord[k];
            if (cmp_elem_key(&a, &b, ps) != 0 || remap[b] != b) continue;
            remap[b] = remap[a];
        }
        pz_free(c, ord);
    }
    /* compact: kept elements get new indices */
    ne = 0;
    for (k = 0; k < ps->ne; k++) {
        if (remap[k] == (int)k) remap[k] = -(ne++) - 2;
    }
    for (k = 0; k < ps->ne; k++) {
        int r = remap[k];
        if (r >= 0) remap[k] = remap[r];
    }
    for (k = 0; k < ps->ne; k++) remap[k] = -remap[k] - 2;
    m->nelem = ne;
    m->etype = (int *)pz_malloc(c, (size_t)ne + 1, sizeof(int));
    m->etag = (int64_t *)pz_malloc(c, (size_t)ne + 1, sizeof(int64_t));
    m->eline = (int *)pz_malloc(c, (size_t)ne + 1, sizeof(int));
    m->eptr = (int *)pz_malloc(c, (size_t)ne + 2, sizeof(int));
    m->enode = (int *)pz_malloc(c, ps->nen + 1, sizeof(int));
    if (!m->etype || !m->etag || !m->eline || !m->eptr || !m->enode) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    m->eptr[0] = 0;
    e = 0;
    for (k = 0; k < ps->ne; k++) {
        int j, p;
        if (remap[k] != e) continue;    /* a merged repeat */
        m->etype[e] = ps->etype[k];
        m->etag[e] = ps->etag[k];
        m->eline[e] = ps->eline[k];
        p = m->eptr[e];
        for (j = ps->eptr[k]; j < ps->eptr[k + 1]; j++) {
            int idx = fe_mesh_node_index(m, ps->enode_tag[j]);
            if (idx < 0) {
                st = MERR(ps->c,
                              "%s:%d: element %lld references node %lld, "
                              "which does not exist", ps->name, ps->eline[k],
                              (long long)ps->etag[k],
                              (long long)ps->enode_tag[j]);
                goto done;
            }
            m->enode[p++] = idx;
        }
        for (j = m->eptr[e]; j < p; j++) {
            int i2;
            for (i2 = m->eptr[e]; i2 < j; i2++)
                if (m->enode[i2] == m->enode[j]) {
                    st = MERR(ps->c,
                                  "%s:%d: element %lld uses node %lld twice",
                                  ps->name, ps->eline[k],
                                  (long long)ps->etag[k],
                                  (long long)m->ntag[m->enode[j]]);
                    goto done;
                }
        }
        m->eptr[e + 1] = p;
        e++;
    }

    /* groups: sort memberships by (dim, tag, element) */
    for (k = 0; k < ps->nmem; k++) ps->mem[k].e = remap[ps->mem[k].e];
    if (ps->nmem > 1)   /* qsort(NULL, 0, ...) is undefined behaviour */
        qsort(ps->mem, ps->nmem, sizeof(member), cmp_member);
    {
        size_t a = 0, ng = 0;
        while (a < ps->nmem) {
            size_t b = a;
            while (b < ps->nmem && ps->mem[b].dim == ps->mem[a].dim &&
                   ps->mem[b].tag == ps->mem[a].tag) b++;
            ng++;
            a = b;
        }
        m->group = (fe_group *)pz_calloc(c, ng + ps->nphys + 1,
                                         sizeof(fe_group));
        if (m->group == NULL) { st = PZ_ERR_NOMEM; goto done; }
        a = 0;
        while (a < ps->nmem) {
            size_t b = a, j;
            fe_group *g = &m->group[m->ngroup];
            const char *nm = NULL;
            char num[32];
            while (b < ps->nmem && ps->mem[b].dim == ps->mem[a].dim &&
                   ps->mem[b].tag == ps->mem[a].tag) b++;
            for (j = 0; j < ps->nphys; j++)
                if (ps->phys[j].dim == ps->mem[a].dim &&
                    ps->phys[j].tag == ps->mem[a].tag) nm = ps->phys[j].name;
            if (nm == NULL) {     /* unnamed physical group: its number */
                snprintf(num, sizeof(num), "%d", ps->mem[a].tag);
                nm = num;
            }
            m->ngroup++;
            g->name = pz_strdup(c, nm);
            g->dim = ps->mem[a].dim;
            g->tag = ps->mem[a].tag;
            g->elem = (int *)pz_malloc(c, b - a + 1, sizeof(int));
            if (g->name == NULL || g->elem == NULL) {
                st = PZ_ERR_NOMEM;
                goto done;
            }
            for (j = a; j < b; j++)
                if (g->nelem == 0 || g->elem[g->nelem - 1] != ps->mem[j].e)
                    g->elem[g->nelem++] = ps->mem[j].e;
            st = group_nodes(c, m, g);
            if (st) goto done;
            a = b;
        }
        /* named groups with no elements still exist (empty) */
        for (a = 0; a < ps->nphys; a++) {
            size_t j = a;
            int gk, found = 0;
            fe_group *g;
            for (gk = 0; gk < m->ngroup; gk++)
                if (m->group[gk].dim == ps->phys[j].dim &&
                    m->group[gk].tag == ps->phys[j].tag) found = 1;
            if (found) continue;
            g = &m->group[m->ngroup++];
            g->name = pz_strdup(c, ps->phys[j].name);
            g->dim = ps->phys[j].dim;
            g->tag = ps->phys[j].tag;
            g->elem = (int *)pz_malloc(c, 1, sizeof(int));
            g->node = (int *)pz_malloc(c, 1, sizeof(int));
            if (g->name == NULL || g->elem == NULL || g->node == NULL) {
                st = PZ_ERR_NOMEM;
                goto done;
            }
        }
    }
    *out = m;
    m = NULL;
done:
    pz_free(c, et);
    pz_free(c, remap);
    fe_mesh_free(c, &m);
    return st;
}

static void parser_free(parser *ps)
{
    pz_ctx *c = ps->c;
    size_t k;
    pz_free(c, ps->buf);
    pz_free(c, ps->ntag);
    pz_free(c, ps->xyz);
    pz_free(c, ps->nline);
    pz_free(c, ps->etype);
    pz_free(c, ps->etag);
    pz_free(c, ps->eline);
    pz_free(c, ps->enode_tag);
    pz_free(c, ps->eptr);
    pz_free(c, ps->eent);
    for (k = 0; k < ps->nphys; k++) pz_free(c, ps->phys[k].name);
    pz_free(c, ps->phys);
    for (k = 0; k < ps->nent; k++) pz_free(c, ps->ent[k].phys);
    pz_free(c, ps->ent);
    pz_free(c, ps->mem);
}

int fe_mesh_parse(pz_ctx *c, const char *name, const char *buf, size_t len,
                  fe_mesh **mesh)
{
    parser ps;
    char *l;
    int st = PZ_OK;
    memset(&ps, 0, sizeof(ps));
    ps.c = c;
    ps.name = name;
    if (mesh == NULL || (buf == NULL && len > 0))
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "NULL argument");
    *mesh = NULL;
    ps.buf = (char *)pz_malloc(c, len + 1, 1);
    if (ps.buf == NULL) return PZ_ERR_NOMEM;
    if (len) memcpy(ps.buf, buf, len);
    ps.buf[len] = '\0';
    ps.p = ps.buf;
    ps.end = ps.buf + len;
    while ((l = next_line(&ps)) != NULL) {
        const char *s = l;
        skip_ws(&s);
        if (*s == '\0') continue;
        if (!ps.seen_format && strcmp(l, "$MeshFormat") != 0) {
            st = MERR(c, "%s:%d: not a Gmsh mesh: expected "
                          "$MeshFormat, found '%.40s'", name, ps.line, l);
            break;
        }
        if (strcmp(l, "$MeshFormat") == 0) {
            if (ps.seen_format) {
                st = perr(&ps, "second $MeshFormat", NULL);
                break;
            }
            st = parse_format(&ps);
        } else if (strcmp(l, "$PhysicalNames") == 0) st = parse_physnames(&ps);
        else if (strcmp(l, "$Entities") == 0 && ps.version == 41)
            st = ps.binary ? parse_entities_bin(&ps) : parse_entities(&ps);
        else if (strcmp(l, "$Nodes") == 0)
            st = ps.binary ? parse_nodes_bin(&ps) : parse_nodes(&ps);
        else if (strcmp(l, "$Elements") == 0) {
            if (!ps.seen_nodes) {
                st = perr(&ps, "$Elements before $Nodes", NULL);
                break;
            }
            st = ps.binary ? parse_elements_bin(&ps) : parse_elements(&ps);
        } else if (strcmp(l, "$PartitionedEntities") == 0) {
            st = perr(&ps, "partitioned meshes are not supported (save "
                      "without partitions)", NULL);
        } else if (l[0] == '$') st = skip_section(&ps, l);
        else st = MERR(c, "%s:%d: text outside any section:"
                           " '%.40s'", name, ps.line, l);
        if (st) break;
    }
    if (!st) st = finish(&ps, mesh);
    parser_free(&ps);
    return st;
}

int fe_mesh_read(pz_ctx *c, const char *path, fe_mesh **mesh)
{
    FILE *f;
    char *buf = NULL;
    size_t len = 0, cap = 0;
    int st = PZ_OK;
    if (mesh == NULL || path == NULL)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "NULL argument");
    *mesh = NULL;
    f = fopen(path, "rb");
    if (f == NULL)
        return MERR(c, "%s: cannot open mesh: %s", path,
                        strerror(errno));
    {
        /* the text, its parsed copy and the arrays: about three times the
         * file (core/mem.h) */
        struct stat sb;
        char what[300];
        if (fstat(fileno(f), &sb) == 0 && S_ISREG(sb.st_mode)) {
            snprintf(what, sizeof what, "%.200s: reading the mesh (%lld "
                     "bytes)", path, (long long)sb.st_size);
            st = pz_mem_require(c, 3u * (uint64_t)sb.st_size, what,
                                "use a coarser mesh or a machine with "
                                "more memory");
            if (st != PZ_OK) goto done;
        }
    }
    for (;;) {
        size_t got;
        if (len + 65536 > cap) {
            size_t nc = cap ? 2 * cap : 1 << 20;
            char *q = (char *)pz_realloc(c, buf, nc, 1);
            if (q == NULL) { st = PZ_ERR_NOMEM; goto done; }
            buf = q;
            cap = nc;
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) break;
    }
    if (ferror(f)) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: read error", path);
        goto done;
    }
    st = fe_mesh_parse(c, path, buf, len, mesh);
done:
    fclose(f);
    pz_free(c, buf);
    return st;
}

int fe_mesh_build(pz_ctx *c, int nnode, const double *xyz, int nelem,
                  const int *etype, const int *enode, fe_mesh **mesh)
{
    fe_mesh *m = NULL;
    int k, j, p = 0, st = PZ_OK;
    *mesh = NULL;
    for (k = 0; k < nelem; k++) {
        if (fe_elem_nnodes(etype[k]) == 0)
            return PZ_ERROR(c, PZ_ERR_INPUT, "built:%d: unsupported element "
                            "type %d", k, etype[k]);
        p += fe_elem_nnodes(etype[k]);
    }
    for (k = 0; k < p; k++)
        if (enode[k] < 0 || enode[k] >= nnode)
            return PZ_ERROR(c, PZ_ERR_INPUT, "built: element node %d out of "
                            "range", enode[k]);
    for (k = 0; k < 3 * nnode; k++)
        if (!isfinite(xyz[k]))
            return PZ_ERROR(c, PZ_ERR_INPUT, "built: node %d has a NaN or "
                            "infinite coordinate", k / 3 + 1);
    m = (fe_mesh *)pz_calloc(c, 1, sizeof(fe_mesh));
    if (m == NULL) return PZ_ERR_NOMEM;
    m->path = pz_strdup(c, "built");
    m->nnode = nnode;
    m->ntag = (int64_t *)pz_malloc(c, (size_t)nnode + 1, sizeof(int64_t));
    m->xyz = (double *)pz_malloc(c, 3 * (size_t)nnode + 1, sizeof(double));
    m->nelem = nelem;
    m->etype = (int *)pz_malloc(c, (size_t)nelem + 1, sizeof(int));
    m->etag = (int64_t *)pz_malloc(c, (size_t)nelem + 1, sizeof(int64_t));
    m->eline = (int *)pz_calloc(c, (size_t)nelem + 1, sizeof(int));
    m->eptr = (int *)pz_malloc(c, (size_t)nelem + 1, sizeof(int));
    m->enode = (int *)pz_malloc(c, (size_t)p + 1, sizeof(int));
    m->group = (fe_group *)pz_calloc(c, 1, sizeof(fe_group));
    if (!m->path || !m->ntag || !m->xyz || !m->etype || !m->etag ||
        !m->eline || !m->eptr || !m->enode || !m->group) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (k = 0; k < nnode; k++) m->ntag[k] = k + 1;
    if (nnode) memcpy(m->xyz, xyz, 3 * (size_t)nnode * sizeof(double));
    m->eptr[0] = 0;
    p = 0;
    for (k = 0; k < nelem; k++) {
        m->etype[k] = etype[k];
        m->etag[k] = k + 1;
        for (j = 0; j < fe_elem_nnodes(etype[k]); j++, p++)
            m->enode[p] = enode[p];
        m->eptr[k + 1] = p;
    }
    st = build_lookup(c, m, NULL);
    if (st) goto done;
    *mesh = m;
    m = NULL;
done:
    fe_mesh_free(c, &m);
    return st;
}

int fe_mesh_group_add(pz_ctx *c, fe_mesh *m, const char *name, int dim,
                      int nelem, const int *elem)
{
    fe_group *ng, *g;
    int k, st;
    for (k = 0; k < nelem; k++)
        if (elem[k] < 0 || elem[k] >= m->nelem ||
            fe_elem_dim(m->etype[elem[k]]) != dim)
            return PZ_ERROR(c, PZ_ERR_INPUT, "group %s: element %d out of "
                            "range or of another dimension", name, elem[k]);
    if (fe_mesh_group(m, name) != NULL)
        return PZ_ERROR(c, PZ_ERR_INPUT, "group %s exists already", name);
    ng = (fe_group *)pz_realloc(c, m->group, (size_t)m->ngroup + 1,
                                sizeof(fe_group));
    if (ng == NULL) return PZ_ERR_NOMEM;
    m->group = ng;
    g = &m->group[m->ngroup];
    memset(g, 0, sizeof(*g));
    g->name = pz_strdup(c, name);
    g->dim = dim;
    g->elem = (int *)pz_malloc(c, (size_t)nelem + 1, sizeof(int));
    if (g->name == NULL || g->elem == NULL) {
        pz_free(c, g->name);
        pz_free(c, g->elem);
        return PZ_ERR_NOMEM;
    }
    m->ngroup++;
    for (k = 0; k < nelem; k++) g->elem[k] = elem[k];
    qsort(g->elem, (size_t)nelem, sizeof(int), cmp_int);
    g->nelem = 0;
    for (k = 0; k < nelem; k++)
        if (g->nelem == 0 || g->elem[g->nelem - 1] != g->elem[k])
            g->elem[g->nelem++] = g->elem[k];
    st = group_nodes(c, m, g);
    return st;
}

const fe_group *fe_mesh_group(const fe_mesh *m, const char *name)
{
    int k;
    for (k = 0; k < m->ngroup; k++)
        if (strcmp(m->group[k].name, name) == 0) return &m->group[k];
    return NULL;
}

void fe_mesh_free(pz_ctx *c, fe_mesh **mesh)
{
    fe_mesh *m;
    int k;
    if (mesh == NULL || *mesh == NULL) return;
    m = *mesh;
    for (k = 0; k < m->ngroup; k++) {
        pz_free(c, m->group[k].name);
        pz_free(c, m->group[k].elem);
        pz_free(c, m->group[k].node);
    }
    pz_free(c, m->group);
    pz_free(c, m->path);
    pz_free(c, m->ntag);
    pz_free(c, m->xyz);
    pz_free(c, m->etype);
    pz_free(c, m->etag);
    pz_free(c, m->eline);
    pz_free(c, m->eptr);
    pz_free(c, m->enode);
    pz_free(c, m->sorted_tag);
    pz_free(c, m->sorted_idx);
    pz_free(c, m);
    *mesh = NULL;
}
