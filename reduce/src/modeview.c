/* modeview.c: the mode shapes on fe's mesh -- a reader for fe's mesh.vtu,
 * our own small VTK XML writer (modes.vtu, modes/mode_<k>.vtu, modes.pvd)
 * and gnuplot pictures (mode_<k>.png).  Definitions: reduce/modeview.h.
 *
 * The reader knows the ASCII UnstructuredGrid that fe writes (one Piece;
 * DataArray elements with format="ascii"), finds each array by its
 * section (Points, Cells, CellData, PointData) and Name, and checks every
 * count against NumberOfPoints / NumberOfCells.  Messages give the line of
 * the file.  gnuplot runs through posix_spawnp (no shell) in dir, its
 * output in modes/gnuplot.log; a missing gnuplot is a warning.
 * Workspace: the file text, the mesh arrays, one line buffer.
 */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/stage.h"
#include "reduce/modeview.h"

extern char **environ;

/* ---- reading ----------------------------------------------------------- */

static int rd_line_of(const char *buf, const char *p)
{
    int line = 1;
    for (const char *q = buf; q < p; q++) line += *q == '\n';
    return line;
}

/* The element <tag ...> ... </tag> in [b, e): *s its start, *end past its
 * closing tag; NULL when absent. */
static const char *rd_find_elem(const char *b, const char *e, const char *tag,
                                const char **end)
{
    char open[64], close[64];
    const char *s, *t;
    size_t lo;
    snprintf(open, sizeof open, "<%s", tag);
    snprintf(close, sizeof close, "</%s>", tag);
    lo = strlen(open);
    for (s = b; (s = strstr(s, open)) != NULL && s < e; s += lo)
        if (s[lo] == '>' || s[lo] == ' ' || s[lo] == '\n' || s[lo] == '\t')
            break;
    if (s == NULL || s >= e) return NULL;
    t = strstr(s, close);
    if (t == NULL || t >= e) return NULL;
    *end = t + strlen(close);
    return s;
}

/* Value of attribute name in the start tag at s (up to '>'), copied into
 * out; 0 when absent. */
static int rd_attr(const char *s, const char *name, char *out, size_t cap)
{
    const char *gt = strchr(s, '>'), *p = s;
    char key[64];
    size_t kl;
    snprintf(key, sizeof key, " %s=\"", name);
    kl = strlen(key);
    while ((p = strstr(p, key)) != NULL && (gt == NULL || p < gt)) {
        const char *v = p + kl, *q = strchr(v, '"');
        size_t n;
        if (q == NULL) return 0;
        n = (size_t)(q - v) < cap - 1 ? (size_t)(q - v) : cap - 1;
        memcpy(out, v, n);
        out[n] = '\0';
        return 1;
    }
    return 0;
}

/* The DataArray named name in [b, e) (name NULL: the first one): *data
 * and *dend the text between the start and the end tag. */
static const char *rd_find_array(const char *b, const char *e,
                                 const char *name, const char **data,
                                 const char **dend)
{
    const char *s = b, *end;
    char nm[256];
    while ((s = rd_find_elem(s, e, "DataArray", &end)) != NULL) {
        if (name == NULL || (rd_attr(s, "Name", nm, sizeof nm) &&
                             strcmp(nm, name) == 0)) {
            *data = strchr(s, '>') + 1;
            *dend = end - strlen("</DataArray>");
            return s;
        }
        s = end;
    }
    return NULL;
}

/* Parse exactly count numbers (doubles, or integers when ival) from the
 * array text [p, e). */
static int rd_parse_nums(pz_ctx *c, const char *path, const char *buf,
                         const char *start, const char *p, const char *e,
                         const char *what, int64_t count, double *dval,
                         int64_t *ival)
{
    char fmt[32];
    int64_t k = 0;
    if (!rd_attr(start, "format", fmt, sizeof fmt) || strcmp(fmt, "ascii"))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: %s: only format=\"ascii\""
                        " DataArrays are read", path, rd_line_of(buf, start),
                        what);
    while (1) {
        char *q;
        while (p < e && (*p == ' ' || *p == '\n' || *p == '\t' || *p == '\r'))
            p++;
        if (p >= e) break;
        if (k >= count)
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: %s has more than %lld"
                            " values", path, rd_line_of(buf, p), what,
                            (long long)count);
        errno = 0;
        if (ival) {
            long long v = strtoll(p, &q, 10);
            if (q == p || errno || (q < e && *q != ' ' && *q != '\n' &&
                                    *q != '\t' && *q != '\r'))
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: %s: '%.16s' is not"
                                " an integer", path, rd_line_of(buf, p), what,
                                p);
            ival[k++] = (int64_t)v;
        } else {
            double v = strtod(p, &q);
            if (q == p || !isfinite(v) ||
                (q < e && *q != ' ' && *q != '\n' && *q != '\t' && *q != '\r'))
                return PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: %s: '%.16s' is not"
                                " a finite number", path, rd_line_of(buf, p),
                                what, p);
            dval[k++] = v;
        }
        p = q;
    }
    if (k != count)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: %s has %lld values, %lld"
                        " expected", path, rd_line_of(buf, start), what,
                        (long long)k, (long long)count);
    return PZ_OK;
}

/* Find and parse one array (required). */
static int rd_read_array(pz_ctx *c, const char *path, const char *buf,
                         const char *sb, const char *se, const char *section,
                         const char *name, int64_t count, double *dval,
                         int64_t *ival)
{
    const char *d, *de, *s = rd_find_array(sb, se, name, &d, &de);
    char what[128];
    snprintf(what, sizeof what, "%s %s", section, name ? name : "DataArray");
    if (s == NULL)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: no %s array (not a mesh.vtu"
                        " of fe)", path, rd_line_of(buf, sb), what);
    return rd_parse_nums(c, path, buf, s, d, de, what, count, dval, ival);
}

int rd_vtu_mesh_read(pz_ctx *c, const char *path, rd_vtu_mesh **out)
{
    char *buf = NULL, att[64];
    size_t len = 0;
    int st, np, nc;
    const char *e, *piece, *pend, *sb, *se;
    rd_vtu_mesh *m = NULL;

    *out = NULL;
    st = pz_read_file(c, path, &buf, &len);
    if (st != PZ_OK) return st;
    e = buf + len;
    if (strstr(buf, "type=\"UnstructuredGrid\"") == NULL ||
        (piece = rd_find_elem(buf, e, "Piece", &pend)) == NULL) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:1: not a VTK XML UnstructuredGrid"
                      " with a Piece", path);
        goto done;
    }
    if (!rd_attr(piece, "NumberOfPoints", att, sizeof att) ||
        sscanf(att, "%d", &np) != 1 || np < 1 ||
        !rd_attr(piece, "NumberOfCells", att, sizeof att) ||
        sscanf(att, "%d", &nc) != 1 || nc < 1 || np > 100000000 ||
        nc > 100000000) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: Piece: NumberOfPoints and"
                      " NumberOfCells must be positive integers", path,
                      rd_line_of(buf, piece));
        goto done;
    }
    m = (rd_vtu_mesh *)pz_calloc(c, 1, sizeof *m);
    if (m == NULL) { st = PZ_ERR_NOMEM; goto done; }
    m->nnode = np;
    m->ncell = nc;
    m->xyz = (double *)pz_malloc(c, 3 * (size_t)np, sizeof(double));
    m->ntag = (int64_t *)pz_malloc(c, (size_t)np, sizeof(int64_t));
    m->off = (int64_t *)pz_malloc(c, (size_t)nc + 1, sizeof(int64_t));
    m->type = (int *)pz_malloc(c, (size_t)nc, sizeof(int));
    if (!m->xyz || !m->ntag || !m->off || !m->type) { st = PZ_ERR_NOMEM; goto done; }

    /* Points */
    if ((sb = rd_find_elem(piece, pend, "Points", &se)) == NULL) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: Piece has no Points", path,
                      rd_line_of(buf, piece));
        goto done;
    }
    st = rd_read_array(c, path, buf, sb, se, "Points", NULL, 3 * (int64_t)np,
                       m->xyz, NULL);
    if (st != PZ_OK) goto done;

    /* Cells: offsets first (they size the connectivity) */
    if ((sb = rd_find_elem(piece, pend, "Cells", &se)) == NULL) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: Piece has no Cells", path,
                      rd_line_of(buf, piece));
        goto done;
    }
    m->off[0] = 0;
    st = rd_read_array(c, path, buf, sb, se, "Cells", "offsets", nc,
                       NULL, m->off + 1);
    if (st != PZ_OK) goto done;
    for (int k = 0; k < nc; k++)
        if (m->off[k + 1] <= m->off[k] || m->off[k + 1] - m->off[k] > 8) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: Cells offsets: cell %d"
                          " has %lld points (offsets must increase, at most"
                          " 8 points a cell)", path, rd_line_of(buf, sb), k,
                          (long long)(m->off[k + 1] - m->off[k]));
            goto done;
        }
    m->conn = (int64_t *)pz_malloc(c, (size_t)m->off[nc], sizeof(int64_t));
    if (m->conn == NULL) { st = PZ_ERR_NOMEM; goto done; }
    st = rd_read_array(c, path, buf, sb, se, "Cells", "connectivity",
                       m->off[nc], NULL, m->conn);
    if (st != PZ_OK) goto done;
    for (int64_t k = 0; k < m->off[nc]; k++)
        if (m->conn[k] < 0 || m->conn[k] >= np) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: Cells connectivity: point"
                          " index %lld out of range [0, %d)", path,
                          rd_line_of(buf, sb), (long long)m->conn[k], np);
            goto done;
        }
    {
        int64_t *t = (int64_t *)pz_malloc(c, (size_t)nc, sizeof *t);
        if (t == NULL) { st = PZ_ERR_NOMEM; goto done; }
        st = rd_read_array(c, path, buf, sb, se, "Cells", "types", nc, NULL, t);
        for (int k = 0; st == PZ_OK && k < nc; k++) {
            m->type[k] = (int)t[k];
            if (t[k] < 1 || t[k] > 100)
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: Cells types: %lld is"
                              " not a VTK cell type", path,
                              rd_line_of(buf, sb), (long long)t[k]);
        }
        pz_free(c, t);
        if (st != PZ_OK) goto done;
    }

    /* PointData node_tag */
    if ((sb = rd_find_elem(piece, pend, "PointData", &se)) == NULL) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s:%d: Piece has no PointData (the"
                      " node_tag array)", path, rd_line_of(buf, piece));
        goto done;
    }
    st = rd_read_array(c, path, buf, sb, se, "PointData", "node_tag", np,
                       NULL, m->ntag);
    if (st != PZ_OK) goto done;

    /* CellData: every Int64/Int32 array with a name (optional) */
    if ((sb = rd_find_elem(piece, pend, "CellData", &se)) != NULL) {
        const char *s = sb, *end, *d, *de;
        int cap = 0;
        char nm[128];
        while ((s = rd_find_elem(s, se, "DataArray", &end)) != NULL) {
            if (rd_attr(s, "Name", nm, sizeof nm) &&
                rd_attr(s, "type", att, sizeof att) &&
                (strcmp(att, "Int64") == 0 || strcmp(att, "Int32") == 0)) {
                if (m->ncd == cap) {
                    int nc2 = cap ? 2 * cap : 4;
                    char **n2 = (char **)pz_realloc(c, m->cd_name, (size_t)nc2,
                                                    sizeof *n2);
                    int64_t **v2;
                    if (n2 == NULL) { st = PZ_ERR_NOMEM; goto done; }
                    m->cd_name = n2;
                    v2 = (int64_t **)pz_realloc(c, m->cd, (size_t)nc2, sizeof *v2);
                    if (v2 == NULL) { st = PZ_ERR_NOMEM; goto done; }
                    m->cd = v2;
                    cap = nc2;
                }
                m->cd_name[m->ncd] = pz_asprintf(c, "%s", nm);
                m->cd[m->ncd] = (int64_t *)pz_malloc(c, (size_t)nc, sizeof(int64_t));
                if (m->cd_name[m->ncd] == NULL || m->cd[m->ncd] == NULL) {
                    m->ncd++;
                    st = PZ_ERR_NOMEM;
                    goto done;
                }
                d = strchr(s, '>') + 1;
                de = end - strlen("</DataArray>");
                m->ncd++;
                {
                    char what[160];
                    snprintf(what, sizeof what, "CellData %s", nm);
                    st = rd_parse_nums(c, path, buf, s, d, de, what, nc, NULL,
                                       m->cd[m->ncd - 1]);
                }
                if (st != PZ_OK) goto done;
            }
            s = end;
        }
    }
    *out = m;
    m = NULL;
done:
    rd_vtu_mesh_free(c, &m);
    pz_free(c, buf);
    return st;
}

void rd_vtu_mesh_free(pz_ctx *c, rd_vtu_mesh **mp)
{
    rd_vtu_mesh *m = mp ? *mp : NULL;
    if (m == NULL) return;
    for (int k = 0; k < m->ncd; k++) {
        pz_free(c, m->cd_name[k]);
        pz_free(c, m->cd[k]);
    }
    pz_free(c, m->cd_name);
    pz_free(c, m->cd);
    pz_free(c, m->xyz);
    pz_free(c, m->ntag);
    pz_free(c, m->off);
    pz_free(c, m->conn);
    pz_free(c, m->type);
    pz_free(c, m);
    *mp = NULL;
}

/* ---- Phi on the mesh --------------------------------------------------- */

typedef struct { int64_t tag; int idx; } rd_tagidx;

static int rd_tagidx_cmp(const void *a, const void *b)
{
    int64_t x = ((const rd_tagidx *)a)->tag, y = ((const rd_tagidx *)b)->tag;
    return (x > y) - (x < y);
}

int rd_modes_on_mesh(pz_ctx *c, const rd_vtu_mesh *m, const pz_mat *dm,
                     const char *dmname, const pz_mat *Phi, pz_mat **U)
{
    int st = PZ_OK, n = Phi->m, r = Phi->n;
    rd_tagidx *ti = NULL;
    unsigned char *seen = NULL;

    *U = NULL;
    if (dm->m != n || dm->n != 2)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s is %d x %d, the modes have %d"
                        " DOFs (n x 2 expected: node tag, component)", dmname,
                        dm->m, dm->n, n);
    ti = (rd_tagidx *)pz_malloc(c, (size_t)m->nnode, sizeof *ti);
    seen = (unsigned char *)pz_calloc(c, 6 * (size_t)m->nnode, 1);
    if (ti == NULL || seen == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (int p = 0; p < m->nnode; p++) {
        ti[p].tag = m->ntag[p];
        ti[p].idx = p;
    }
    qsort(ti, (size_t)m->nnode, sizeof *ti, rd_tagidx_cmp);
    st = pz_mat_new(c, 3 * m->nnode, r, U);
    if (st != PZ_OK) goto done;
    for (int d = 0; d < n; d++) {
        double tg = PZ_AT(dm, d, 0), cp = PZ_AT(dm, d, 1);
        rd_tagidx key, *hit;
        int k = (int)cp;
        if (!(tg >= 1 && tg < 9.007199254740992e15 && tg == floor(tg)) ||
            (double)k != cp || k < 1 || k > 6) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: row %d: (%g, %g) is not a node"
                          " tag and a component 1-6", dmname, d + 1, tg, cp);
            goto done;
        }
        key.tag = (int64_t)tg;
        key.idx = 0;
        hit = (rd_tagidx *)bsearch(&key, ti, (size_t)m->nnode, sizeof *ti,
                                   rd_tagidx_cmp);
        if (hit == NULL) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: row %d: node tag %lld is not"
                          " in the mesh (fe artifacts are inconsistent)",
                          dmname, d + 1, (long long)key.tag);
            goto done;
        }
        if (seen[6 * (size_t)hit->idx + (size_t)k - 1]++) {
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: row %d: node %lld component"
                          " %d appears twice", dmname, d + 1,
                          (long long)key.tag, k);
            goto done;
        }
        if (k <= 3)
            for (int i = 0; i < r; i++)
                PZ_AT(*U, 3 * hit->idx + k - 1, i) = PZ_AT(Phi, d, i);
    }
done:
    if (st != PZ_OK) pz_mat_free(c, U);
    pz_free(c, ti);
    pz_free(c, seen);
    return st;
}

/* ---- writing ----------------------------------------------------------- */

static int rd_fopen(pz_ctx *c, const char *path, FILE **f)
{
    *f = fopen(path, "w");
    if (*f == NULL)
        return PZ_ERROR(c, PZ_ERR_IO, "cannot write %s: %s", path,
                        strerror(errno));
    return PZ_OK;
}

static int rd_fclose(pz_ctx *c, const char *path, FILE *f, int st)
{
    int bad = ferror(f);
    if (fclose(f) != 0 || bad)
        if (st == PZ_OK)
            st = PZ_ERROR(c, PZ_ERR_IO, "cannot write %s", path);
    return st;
}

double rd_modes_umax(const pz_mat *U, int i)
{
    double mx = 0;
    for (int p = 0; 3 * p < U->m; p++) {
        double a = PZ_AT(U, 3 * p, i), b = PZ_AT(U, 3 * p + 1, i),
               d = PZ_AT(U, 3 * p + 2, i), s = sqrt(a * a + b * b + d * d);
        if (s > mx) mx = s;
    }
    return mx;
}

int rd_modes_vtu_write(pz_ctx *c, const char *path, const rd_vtu_mesh *m,
                       const pz_mat *U, int i0, int i1,
                       const char *const *names, const double *scale,
                       const double *freq_hz, const int *number)
{
    FILE *f;
    int st = rd_fopen(c, path, &f);
    if (st != PZ_OK) return st;
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\""
            " version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>"
            "\n<FieldData>\n<DataArray type=\"Float64\" Name=\"freq_hz\""
            " NumberOfTuples=\"%d\" format=\"ascii\">\n", i1 - i0);
    for (int i = i0; i < i1; i++) fprintf(f, "%.17g\n", freq_hz[i]);
    fprintf(f, "</DataArray>\n<DataArray type=\"Int64\" Name=\"mode_number\""
            " NumberOfTuples=\"%d\" format=\"ascii\">\n", i1 - i0);
    for (int i = i0; i < i1; i++) fprintf(f, "%d\n", number[i]);
    fprintf(f, "</DataArray>\n</FieldData>\n<Piece NumberOfPoints=\"%d\""
            " NumberOfCells=\"%d\">\n<Points>\n<DataArray type=\"Float64\""
            " NumberOfComponents=\"3\" format=\"ascii\">\n", m->nnode,
            m->ncell);
    for (int p = 0; p < m->nnode; p++)
        fprintf(f, "%.17g %.17g %.17g\n", m->xyz[3 * p], m->xyz[3 * p + 1],
                m->xyz[3 * p + 2]);
    fprintf(f, "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\""
            " Name=\"connectivity\" format=\"ascii\">\n");
    for (int k = 0; k < m->ncell; k++) {
        for (int64_t j = m->off[k]; j < m->off[k + 1]; j++)
            fprintf(f, "%s%lld", j > m->off[k] ? " " : "", (long long)m->conn[j]);
        fputc('\n', f);
    }
    fprintf(f, "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\""
            " format=\"ascii\">\n");
    for (int k = 0; k < m->ncell; k++) fprintf(f, "%lld\n", (long long)m->off[k + 1]);
    fprintf(f, "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\""
            " format=\"ascii\">\n");
    for (int k = 0; k < m->ncell; k++) fprintf(f, "%d\n", m->type[k]);
    fprintf(f, "</DataArray>\n</Cells>\n");
    if (m->ncd > 0) {
        fprintf(f, "<CellData Scalars=\"%s\">\n", m->cd_name[0]);
        for (int a = 0; a < m->ncd; a++) {
            fprintf(f, "<DataArray type=\"Int64\" Name=\"%s\" format=\"ascii\">"
                    "\n", m->cd_name[a]);
            for (int k = 0; k < m->ncell; k++)
                fprintf(f, "%lld\n", (long long)m->cd[a][k]);
            fprintf(f, "</DataArray>\n");
        }
        fprintf(f, "</CellData>\n");
    }
    fprintf(f, "<PointData Scalars=\"node_tag\" Vectors=\"%s\">\n<DataArray"
            " type=\"Int64\" Name=\"node_tag\" format=\"ascii\">\n", names[0]);
    for (int p = 0; p < m->nnode; p++) fprintf(f, "%lld\n", (long long)m->ntag[p]);
    fprintf(f, "</DataArray>\n");
    for (int i = i0; i < i1; i++) {
        double s = scale[i - i0];
        fprintf(f, "<DataArray type=\"Float64\" Name=\"%s\""
                " NumberOfComponents=\"3\" format=\"ascii\">\n", names[i - i0]);
        for (int p = 0; p < m->nnode; p++)
            fprintf(f, "%.9g %.9g %.9g\n", s * PZ_AT(U, 3 * p, i),
                    s * PZ_AT(U, 3 * p + 1, i), s * PZ_AT(U, 3 * p + 2, i));
        fprintf(f, "</DataArray>\n");
    }
    fprintf(f, "</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    return rd_fclose(c, path, f, st);
}

/* The mesh's edges, each once: keys a nnode + b (a < b, point indices),
 * sorted, into *e (*ne of them); the cells are polygons (triangles and
 * quads), their edges between consecutive points. */
static int rd_key_cmp(const void *x, const void *y)
{
    uint64_t a = *(const uint64_t *)x, b = *(const uint64_t *)y;
    return a < b ? -1 : a > b;
}

static int rd_mesh_edges(pz_ctx *c, const rd_vtu_mesh *m, uint64_t **e,
                         size_t *ne)
{
    size_t n = 0, u = 0;
    uint64_t *k = (uint64_t *)pz_malloc(c, (size_t)m->off[m->ncell] + 1,
                                        sizeof *k);
    if (k == NULL) return PZ_ERR_NOMEM;
    for (int q = 0; q < m->ncell; q++)
        for (int64_t j = m->off[q]; j < m->off[q + 1]; j++) {
            uint64_t a = (uint64_t)m->conn[j];
            uint64_t b = (uint64_t)m->conn[j + 1 < m->off[q + 1] ? j + 1
                                                                  : m->off[q]];
            if (a == b) continue;
            k[n++] = a < b ? a * (uint64_t)m->nnode + b
                           : b * (uint64_t)m->nnode + a;
        }
    qsort(k, n, sizeof *k, rd_key_cmp);
    for (size_t j = 0; j < n; j++)
        if (u == 0 || k[j] != k[u - 1]) k[u++] = k[j];
    *e = k;
    *ne = u;
    return PZ_OK;
}

/* Edges as gnuplot vectors, one line each: x y z of the first end, dx dy
 * dz to the second, points x + s u(:, i) (i < 0: undeformed), 7th column
 * the mean |u| / umax of the ends.  One record per edge, not one data
 * block per cell: gnuplot gives every block an array of its own (about
 * 7 KB per cell and file plotted, measured; 3.9 GB for a 2.2e6-DOF
 * funnel), a record costs it one point. */
static int rd_write_edges(pz_ctx *c, const char *path, const rd_vtu_mesh *m,
                          const uint64_t *e, size_t ne, const pz_mat *U,
                          int i, double s, double umax)
{
    FILE *f;
    int st = rd_fopen(c, path, &f);
    if (st != PZ_OK) return st;
    fprintf(f, "# x y z [m], dx dy dz [m] to the edge's other end (deformed: "
            "x + %.6g u), mean |u| / max |u| of its ends; one edge a line\n",
            s);
    for (size_t j = 0; j < ne; j++) {
        int64_t p[2] = { (int64_t)(e[j] / (uint64_t)m->nnode),
                         (int64_t)(e[j] % (uint64_t)m->nnode) };
        double x[2][3], a[2] = { 0, 0 };
        for (int t = 0; t < 2; t++)
            for (int d = 0; d < 3; d++) {
                double v = i >= 0 ? PZ_AT(U, 3 * p[t] + d, i) : 0.0;
                x[t][d] = m->xyz[3 * p[t] + d] + s * v;
                a[t] += v * v;
            }
        fprintf(f, "%.9g %.9g %.9g %.9g %.9g %.9g %.4f\n", x[0][0], x[0][1],
                x[0][2], x[1][0] - x[0][0], x[1][1] - x[0][1],
                x[1][2] - x[0][2],
                umax > 0 ? 0.5 * (sqrt(a[0]) + sqrt(a[1])) / umax : 0.0);
    }
    return rd_fclose(c, path, f, st);
}

/* gnuplot modes/modes.gp in dir; 0 ok, -1 not started, else its status */
static int rd_run_gnuplot(const char *dir)
{
    posix_spawn_file_actions_t fa;
    pid_t pid;
    int status = 0, rc;
    char *argv[3];
    argv[0] = (char *)"gnuplot";
    argv[1] = (char *)"modes/modes.gp";
    argv[2] = NULL;
    if (posix_spawn_file_actions_init(&fa) != 0) return -1;
    posix_spawn_file_actions_addchdir_np(&fa, dir);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "modes/gnuplot.log",
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    rc = posix_spawnp(&pid, "gnuplot", &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) return -1;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

int rd_modes_pvd_write(pz_ctx *c, const char *path, int r,
                       const int *number, const char *ext)
{
    FILE *f;
    int st = rd_fopen(c, path, &f);
    if (st != PZ_OK) return st;
    fprintf(f, "<?xml version=\"1.0\"?>\n<!-- piezoshell reduce: one data set"
            " per mode (timestep = mode number); in ParaView apply Warp By"
            " Vector on \"displacement\" (largest translation 1) and step"
            " through the modes with the time controls -->\n<VTKFile"
            " type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">"
            "\n<Collection>\n");
    for (int i = 0; i < r; i++)
        fprintf(f, "<DataSet timestep=\"%d\" group=\"\" part=\"0\""
                " file=\"modes/mode_%d.%s\"/>\n", number[i], number[i], ext);
    fprintf(f, "</Collection>\n</VTKFile>\n");
    return rd_fclose(c, path, f, st);
}

int rd_modes_pvtu_write(pz_ctx *c, const char *path, const rd_vtu_mesh *m,
                        int nvec, const char *const *names, int npieces,
                        const char *piece_prefix)
{
    FILE *f;
    int st = rd_fopen(c, path, &f);
    if (st != PZ_OK) return st;
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\""
            " version=\"0.1\" byte_order=\"LittleEndian\">\n"
            "<PUnstructuredGrid GhostLevel=\"0\">\n<PPoints>\n<PDataArray"
            " type=\"Float64\" NumberOfComponents=\"3\"/>\n</PPoints>\n");
    if (m->ncd > 0) {
        fprintf(f, "<PCellData Scalars=\"%s\">\n", m->cd_name[0]);
        for (int a = 0; a < m->ncd; a++)
            fprintf(f, "<PDataArray type=\"Int64\" Name=\"%s\"/>\n",
                    m->cd_name[a]);
        fprintf(f, "</PCellData>\n");
    }
    fprintf(f, "<PPointData Scalars=\"node_tag\" Vectors=\"%s\">\n"
            "<PDataArray type=\"Int64\" Name=\"node_tag\"/>\n", names[0]);
    for (int i = 0; i < nvec; i++)
        fprintf(f, "<PDataArray type=\"Float64\" Name=\"%s\""
                " NumberOfComponents=\"3\"/>\n", names[i]);
    fprintf(f, "</PPointData>\n");
    for (int k = 0; k < npieces; k++)
        fprintf(f, "<Piece Source=\"%s%d.vtu\"/>\n", piece_prefix, k);
    fprintf(f, "</PUnstructuredGrid>\n</VTKFile>\n");
    return rd_fclose(c, path, f, st);
}

int rd_modes_pictures_write(pz_ctx *c, const char *dir, const rd_vtu_mesh *m,
                            const pz_mat *U, const double *freq_hz,
                            const int *number, int npng, int *npng_done)
{
    int st = PZ_OK, r = U->n, rc;
    char *path = NULL;
    double diag = 0, lo[3], hi[3];
    FILE *f = NULL;
    uint64_t *e = NULL;
    size_t ne = 0;

    if (npng_done) *npng_done = 0;
    if (U->m != 3 * m->nnode || r < 1)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "modes view: U is %d x %d for %d"
                        " points", U->m, U->n, m->nnode);
    if (npng <= 0) return PZ_OK;
    path = pz_asprintf(c, "%s/modes", dir);
    if (path == NULL) return PZ_ERR_NOMEM;
    st = pz_mkdirs(c, path);
    PZ_FREE(c, &path);
    if (st != PZ_OK) return st;
    if (npng > r) npng = r;
    for (int d = 0; d < 3; d++) lo[d] = hi[d] = m->xyz[d];
    for (int p = 0; p < m->nnode; p++)
        for (int d = 0; d < 3; d++) {
            if (m->xyz[3 * p + d] < lo[d]) lo[d] = m->xyz[3 * p + d];
            if (m->xyz[3 * p + d] > hi[d]) hi[d] = m->xyz[3 * p + d];
        }
    for (int d = 0; d < 3; d++) diag += (hi[d] - lo[d]) * (hi[d] - lo[d]);
    diag = sqrt(diag);
    if ((st = rd_mesh_edges(c, m, &e, &ne)) != PZ_OK) goto done;
    path = pz_asprintf(c, "%s/modes/mesh.dat", dir);
    if (path == NULL) { st = PZ_ERR_NOMEM; goto done; }
    st = rd_write_edges(c, path, m, e, ne, U, -1, 0.0, 0.0);
    PZ_FREE(c, &path);
    for (int i = 0; i < npng && st == PZ_OK; i++) {
        double mx = rd_modes_umax(U, i);
        path = pz_asprintf(c, "%s/modes/mode_%d.dat", dir, number[i]);
        if (path == NULL) { st = PZ_ERR_NOMEM; goto done; }
        st = rd_write_edges(c, path, m, e, ne, U, i,
                            mx > 0 ? 0.1 * diag / mx : 0, mx);
        PZ_FREE(c, &path);
    }
    if (st != PZ_OK) goto done;
    path = pz_asprintf(c, "%s/modes/modes.gp", dir);
    if (path == NULL) { st = PZ_ERR_NOMEM; goto done; }
    if ((st = rd_fopen(c, path, &f)) != PZ_OK) goto done;
    fprintf(f, "# modes.gp: pictures of the first modes (run 'gnuplot"
            " modes/modes.gp' in the reduce folder)\n"
            "set terminal pngcairo size 1000,800 noenhanced font ',11'\n"
            "set view equal xyz\nset view 60, 30, 1.2\n"
            "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset zlabel 'z [m]'\n"
            "set ticslevel 0\nset tics font ',8'\nunset key\n"
            "set palette rgbformulae 33,13,10\nset cbrange [0:1]\n"
            "set cblabel '|u| / max |u|'\n"
            "set colorbox vertical user origin 0.90, 0.30 size 0.02, 0.40\n"
            "set rmargin at screen 0.86\n");
    {
        /* tics at about 5 per axis of the largest extent */
        double ext = 0, t;
        for (int d = 0; d < 3; d++)
            if (hi[d] - lo[d] > ext) ext = hi[d] - lo[d];
        t = ext > 0 ? pow(10.0, floor(log10(ext / 4))) : 1;
        if (ext / t > 20) t *= 5;
        else if (ext / t > 10) t *= 2;
        fprintf(f, "set xtics %.6g\nset ytics %.6g\nset ztics %.6g\n", t, t, t);
    }
    for (int i = 0; i < npng; i++)
        fprintf(f, "set output 'mode_%d.png'\nset title 'mode %d: %.4f Hz"
                " (deformed, largest translation 10%% of the model size;"
                " grey: undeformed)'\nsplot 'modes/mesh.dat' using 1:2:3:4:5:6"
                " with vectors nohead lc rgb '#c8c8c8' lw 0.5,"
                " 'modes/mode_%d.dat' using 1:2:3:4:5:6:7 with vectors nohead"
                " lc palette lw 1\n", number[i], number[i],
                freq_hz[i], number[i]);
    st = rd_fclose(c, path, f, st);
    f = NULL;
    PZ_FREE(c, &path);
    if (st != PZ_OK) goto done;
    rc = rd_run_gnuplot(dir);
    if (rc != 0) {
        for (int i = 0; i < npng; i++) {          /* no half-made pictures */
            path = pz_asprintf(c, "%s/mode_%d.png", dir, number[i]);
            if (path) remove(path);
            PZ_FREE(c, &path);
        }
        st = PZ_WARN(c, "no mode pictures: gnuplot %s (apt-get install"
                     " gnuplot-nox; the data and script are in modes/)",
                     rc < 0 ? "not found" : "failed, see modes/gnuplot.log");
        goto done;
    }
    {
        struct stat sb;
        path = pz_asprintf(c, "%s/modes/gnuplot.log", dir);
        if (path && stat(path, &sb) == 0 && sb.st_size == 0) unlink(path);
        PZ_FREE(c, &path);
    }
    if (npng_done) *npng_done = npng;
done:
    if (f) fclose(f);
    pz_free(c, path);
    pz_free(c, e);
    return st;
}

int rd_modes_view_write(pz_ctx *c, const char *dir, const rd_vtu_mesh *m,
                        const pz_mat *U, const double *freq_hz,
                        const int *number, int npng, int *npng_done)
{
    int st = PZ_OK, r = U->n;
    char *path = NULL, **names = NULL;
    double *scale = NULL;

    if (npng_done) *npng_done = 0;
    if (U->m != 3 * m->nnode || r < 1)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "modes view: U is %d x %d for %d"
                        " points", U->m, U->n, m->nnode);
    names = (char **)pz_calloc(c, (size_t)r, sizeof *names);
    scale = (double *)pz_malloc(c, (size_t)r, sizeof *scale);
    if (names == NULL || scale == NULL) { st = PZ_ERR_NOMEM; goto done; }
    for (int i = 0; i < r; i++) {
        names[i] = pz_asprintf(c, "mode_%d", number[i]);
        if (names[i] == NULL) { st = PZ_ERR_NOMEM; goto done; }
        scale[i] = 1.0;
    }
    /* modes.vtu: every mode, mass-normalized */
    path = pz_asprintf(c, "%s/modes.vtu", dir);
    if (path == NULL) { st = PZ_ERR_NOMEM; goto done; }
    st = rd_modes_vtu_write(c, path, m, U, 0, r, (const char *const *)names, scale,
                      freq_hz, number);
    PZ_FREE(c, &path);
    if (st != PZ_OK) goto done;
    /* modes/mode_<k>.vtu: "displacement", largest translation 1 */
    path = pz_asprintf(c, "%s/modes", dir);
    if (path == NULL) { st = PZ_ERR_NOMEM; goto done; }
    st = pz_mkdirs(c, path);
    PZ_FREE(c, &path);
    if (st != PZ_OK) goto done;
    for (int i = 0; i < r && st == PZ_OK; i++) {
        const char *disp = "displacement";
        double mx = rd_modes_umax(U, i), s1 = mx > 0 ? 1.0 / mx : 1.0;
        path = pz_asprintf(c, "%s/modes/mode_%d.vtu", dir, number[i]);
        if (path == NULL) { st = PZ_ERR_NOMEM; goto done; }
        st = rd_modes_vtu_write(c, path, m, U, i, i + 1, &disp, &s1, freq_hz,
                          number);
        PZ_FREE(c, &path);
    }
    if (st != PZ_OK) goto done;
    /* modes.pvd */
    path = pz_asprintf(c, "%s/modes.pvd", dir);
    if (path == NULL) { st = PZ_ERR_NOMEM; goto done; }
    st = rd_modes_pvd_write(c, path, r, number, "vtu");
    PZ_FREE(c, &path);
    if (st != PZ_OK || npng <= 0) goto done;
    st = rd_modes_pictures_write(c, dir, m, U, freq_hz, number, npng,
                                 npng_done);
done:
    pz_free(c, path);
    for (int i = 0; names && i < r; i++) pz_free(c, names[i]);
    pz_free(c, names);
    pz_free(c, scale);
    return st;
}
