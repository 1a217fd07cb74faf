/* mpi_compare.c: see mpi_compare.h. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include <zlib.h>

#include "pz_test.h"
#include "core/dense.h"
#include "core/mm.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "mpi_compare.h"

void mpit_expect_words(const char *cmd, const char *out, const char *words)
{
    for (const char *w = words; *w;) {
        const char *e = strchr(w, '|');
        size_t len = e ? (size_t)(e - w) : strlen(w);
        char word[256];
        snprintf(word, sizeof word, "%.*s", (int)len, w);
        if (strstr(out, word) == NULL)
            fail_msg("%s: no '%s' in the output:\n%s", cmd, word, out);
        w += len + (e ? 1 : 0);
    }
}

void mpit_write_plate_case(const char *path, const char *name,
                           const char *mesh, int geometry,
                           const char *reduce)
{
    char text[8192];
    snprintf(text, sizeof text,
             "name: %s\nmesh: %s\n%s"
             "materials:\n  al: {type: isotropic, E: 70.0e9, nu: 0.33, "
             "rho: 2700}\n"
             "sections:\n  plate: {group: shell, layers: [{material: al, "
             "thickness: 2.0e-3}], top: {direction: [0, 0, 1]}}\n"
             "supports:\n  root: {group: clamp, fix: [all]}\n"
             "reduce: %s\n", name, mesh,
             geometry ? "geometry: {Lx: 0.30, Ly: 0.20, lc: 0.04}\n" : "",
             reduce);
    pz_test_write(path, text);
}

int mpit_run(const char *cmd, char *out, size_t size)
{
    char full[8192];
    FILE *p;
    size_t n;
    int ws;
    snprintf(full, sizeof full, "%s 2>&1", cmd);
    p = popen(full, "r");
    if (p == NULL) fail_msg("popen %s: %s", full, strerror(errno));
    n = fread(out, 1, size - 1, p);
    out[n] = '\0';
    ws = pclose(p);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
}

static char out_buf[1 << 16];

void mpit_seq(const char *casepath, const char *dir, const char *sets)
{
    char cmd[4096];
    const char *bin = getenv("PZ_BINARY_DIR");
    int rc;
    snprintf(cmd, sizeof cmd, "%s/bin/piezoshell fe %s -o %s -q %s && "
             "%s/bin/piezoshell reduce %s -o %s -q %s", bin, casepath, dir,
             sets, bin, casepath, dir, sets);
    rc = mpit_run(cmd, out_buf, sizeof out_buf);
    if (rc != 0) fail_msg("%s: exit %d\n%s", cmd, rc, out_buf);
}

void mpit_mpi(const char *casepath, const char *dir, int np, int shapes,
              const char *sets)
{
    char cmd[4096];
    const char *bin = getenv("PZ_BINARY_DIR");
    int rc;
    /* as root (CI), Open MPI wants both of these; more ranks than cores
     * need --oversubscribe */
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    snprintf(cmd, sizeof cmd, "mpirun --oversubscribe -np %d "
             "%s/bin/piezoshell-mpi reduce %s -o %s -q %s %s", np, bin,
             casepath, dir, shapes ? "--shapes" : "", sets);
    rc = mpit_run(cmd, out_buf, sizeof out_buf);
    if (rc != 0) fail_msg("%s: exit %d\n%s", cmd, rc, out_buf);
}

static pz_mat *read_dense(pz_ctx *c, const char *path)
{
    pz_mat *A = NULL;
    if (pz_mm_read_dense(c, path, &A) != PZ_OK)
        fail_msg("%s: %s", path, c->msg);
    return A;
}

double mpit_freq(const char *dir_a, const char *dir_b, const char *sub,
                 double rtol)
{
    pz_ctx c;
    char pa[4096], pb[4096];
    pz_mat *A, *B;
    double worst = 0;
    pz_ctx_init(&c);
    snprintf(pa, sizeof pa, "%s/reduce/%sfreq_hz.mtx", dir_a, sub);
    snprintf(pb, sizeof pb, "%s/reduce/%sfreq_hz.mtx", dir_b, sub);
    A = read_dense(&c, pa);
    B = read_dense(&c, pb);
    assert_int_equal(A->m, B->m);
    assert_true(A->m >= 1);
    for (int k = 0; k < A->m; k++) {
        double d = fabs(A->x[k] - B->x[k]) / fabs(A->x[k]);
        if (d > worst) worst = d;
        assert_close(B->x[k], A->x[k], rtol, 0.0);
    }
    pz_mat_free(&c, &A);
    pz_mat_free(&c, &B);
    return worst;
}

/* big-endian PETSc binary vectors (classid 1211214, int32 n, n doubles) */
static int read_petsc_vecs(const char *path, int n, int k, double *X)
{
    FILE *f = fopen(path, "rb");
    unsigned char h[8], b[8];
    if (f == NULL) return -1;
    for (int j = 0; j < k; j++) {
        int32_t cls, len;
        if (fread(h, 1, 8, f) != 8) { fclose(f); return -2; }
        cls = (int32_t)((uint32_t)h[0] << 24 | (uint32_t)h[1] << 16 |
                        (uint32_t)h[2] << 8 | h[3]);
        len = (int32_t)((uint32_t)h[4] << 24 | (uint32_t)h[5] << 16 |
                        (uint32_t)h[6] << 8 | h[7]);
        if (cls != 1211214 || len != n) { fclose(f); return -3; }
        for (int i = 0; i < n; i++) {
            uint64_t u = 0;
            double v;
            if (fread(b, 1, 8, f) != 8) { fclose(f); return -4; }
            for (int q = 0; q < 8; q++) u = u << 8 | b[q];
            memcpy(&v, &u, 8);
            X[(size_t)j * (size_t)n + (size_t)i] = v;
        }
    }
    fclose(f);
    return 0;
}

/* modified Gram-Schmidt on k columns of X (n rows), in place */
static void orthonormalize(double *X, int n, int k)
{
    for (int j = 0; j < k; j++) {
        double *x = X + (size_t)j * (size_t)n, nr = 0;
        for (int i = 0; i < j; i++) {
            double *q = X + (size_t)i * (size_t)n, d = 0;
            for (int t = 0; t < n; t++) d += q[t] * x[t];
            for (int t = 0; t < n; t++) x[t] -= d * q[t];
        }
        for (int t = 0; t < n; t++) nr += x[t] * x[t];
        nr = sqrt(nr);
        for (int t = 0; t < n; t++) x[t] /= nr;
    }
}

double mpit_shapes(const char *seq, const char *mpi, double tol)
{
    pz_ctx c;
    char p[4096];
    pz_mat *U, *F;
    double *V, worst = 0;
    int n, r, j0 = 0;
    pz_ctx_init(&c);
    snprintf(p, sizeof p, "%s/reduce/Phi_m.mtx", seq);
    U = read_dense(&c, p);
    snprintf(p, sizeof p, "%s/reduce/freq_hz.mtx", seq);
    F = read_dense(&c, p);
    n = U->m;
    r = U->n;
    V = (double *)malloc((size_t)n * (size_t)r * sizeof(double));
    assert_non_null(V);
    snprintf(p, sizeof p, "%s/reduce/Phi_m.petsc", mpi);
    assert_int_equal(read_petsc_vecs(p, n, r, V), 0);
    /* clusters of equal frequencies (relative gap 1e-6): degenerate pairs
     * are compared as subspaces */
    while (j0 < r) {
        int j1 = j0 + 1;
        while (j1 < r && fabs(F->x[j1] - F->x[j1 - 1]) <= 1e-6 * F->x[j1])
            j1++;
        orthonormalize(U->x + (size_t)j0 * (size_t)n, n, j1 - j0);
        orthonormalize(V + (size_t)j0 * (size_t)n, n, j1 - j0);
        for (int j = j0; j < j1; j++) {      /* sin of the angle of v to U */
            double *v = V + (size_t)j * (size_t)n, s = 0;
            double *res = (double *)malloc((size_t)n * sizeof(double));
            assert_non_null(res);
            memcpy(res, v, (size_t)n * sizeof(double));
            for (int i = j0; i < j1; i++) {
                double *q = U->x + (size_t)i * (size_t)n, d = 0;
                for (int t = 0; t < n; t++) d += q[t] * v[t];
                for (int t = 0; t < n; t++) res[t] -= d * q[t];
            }
            for (int t = 0; t < n; t++) s += res[t] * res[t];
            s = sqrt(s);
            free(res);
            if (s > worst) worst = s;
        }
        j0 = j1;
    }
    free(V);
    pz_mat_free(&c, &U);
    pz_mat_free(&c, &F);
    if (!(worst <= tol)) fail_msg("mode shapes differ: sin(angle) %.3g > %.3g",
                                  worst, tol);
    return worst;
}

/* ---- participation.yaml: the strain-energy overlap ------------------- */

double mpit_energy(const char *seq, const char *mpi, double rtol)
{
    pz_ctx c;
    pz_ydoc *da = NULL, *db = NULL;
    char pa[4096], pb[4096];
    const pz_ynode *A, *B;
    double worst = 0;
    int nvals = 0;
    pz_ctx_init(&c);
    snprintf(pa, sizeof pa, "%s/reduce/participation.yaml", seq);
    snprintf(pb, sizeof pb, "%s/reduce/participation.yaml", mpi);
    assert_int_equal(pz_yaml_load_file(&c, pa, &da), PZ_OK);
    assert_int_equal(pz_yaml_load_file(&c, pb, &db), PZ_OK);
    A = pz_ymap_get(da->root, "patches");
    B = pz_ymap_get(db->root, "patches");
    if (A == NULL || B == NULL) fail_msg("no patches table in %s or %s", pa, pb);
    assert_int_equal(A->n, B->n);
    if (pz_ymap_get(db->root, "definition_energy") == NULL)
        fail_msg("%s: no definition_energy", pb);
    for (int j = 0; j < A->n; j++) {
        const pz_ynode *pa_ = A->vals[j], *pb_ = pz_ymap_get(B, A->keys[j]->str);
        static const char *const keys[] = {"energy", "energy_abs",
                                           "score_energy", "area_m2"};
        if (pb_ == NULL) fail_msg("%s: no patch %s", pb, A->keys[j]->str);
        for (size_t k = 0; k < 4; k++) {
            const pz_ynode *x = pz_ymap_get(pa_, keys[k]),
                           *y = pz_ymap_get(pb_, keys[k]);
            int n = 1;
            if (x == NULL || y == NULL)
                fail_msg("patch %s: no %s (sequential %p, mpi %p)",
                         A->keys[j]->str, keys[k], (const void *)x,
                         (const void *)y);
            if (x->kind == PZ_Y_SEQ) {
                assert_int_equal(y->kind, PZ_Y_SEQ);
                assert_int_equal(x->n, y->n);
                n = x->n;
            }
            for (int i = 0; i < n; i++) {
                const pz_ynode *u = x->kind == PZ_Y_SEQ ? x->vals[i] : x,
                               *v = y->kind == PZ_Y_SEQ ? y->vals[i] : y;
                double a = strtod(u->str, NULL), b = strtod(v->str, NULL);
                double rel = fabs(a - b) / fmax(fabs(a), 1e-300);
                if (a == b) rel = 0;
                if (!(rel <= rtol))
                    fail_msg("patch %s %s[%d]: %.17g (sequential) vs %.17g"
                             " (mpi): relative %.3g", A->keys[j]->str,
                             keys[k], i, a, b, rel);
                worst = fmax(worst, rel);
                nvals++;
            }
        }
    }
    assert_true(nvals > 0);
    pz_ydoc_free(&c, &da);
    pz_ydoc_free(&c, &db);
    return worst;
}

/* ---- the VTK pieces ---------------------------------------------------- */

typedef struct vtkf {
    char *buf;
    size_t len;
    const unsigned char *app;  /* past the '_' of <AppendedData>, or NULL */
    int np, nc, narrays;
    int64_t *tag;              /* np node tags */
} vtkf;

static int attr_int(const char *s, const char *name)
{
    char key[64];
    const char *p;
    snprintf(key, sizeof key, "%s=\"", name);
    p = strstr(s, key);
    if (p == NULL) fail_msg("no %s in '%.60s'", name, s);
    return atoi(p + strlen(key));
}

/* attribute name of the start tag at s (up to '>'): out, or 0 if absent */
static int attr_str(const char *s, const char *name, char *out, size_t cap)
{
    char key[64];
    const char *p, *gt = strchr(s, '>'), *q;
    snprintf(key, sizeof key, " %s=\"", name);
    p = strstr(s, key);
    if (p == NULL || (gt != NULL && p > gt)) return 0;
    p += strlen(key);
    q = strchr(p, '"');
    snprintf(out, cap, "%.*s", (int)(q - p), p);
    return 1;
}

/* An appended array, as VTK reads it (vtkXMLDataParser): at app + off,
 * with the file's header_type UInt64 and compressor vtkZLibDataCompressor,
 * UInt64 [blocks, block size, partial last block size or 0, compressed
 * size of each block], then the zlib blocks; the n values of esize bytes
 * (Int64 or Float64, this machine's byte order) into doubles. */
static double *vtk_appended(const vtkf *f, const char *name, long off,
                            const char *type, size_t n)
{
    const unsigned char *p = f->app + off, *end = (const unsigned char *)
                                                  f->buf + f->len;
    uint64_t h[3], *zs, want = 8 * (uint64_t)n, got = 0;
    unsigned char *raw;
    double *v;
    if (f->app == NULL) fail_msg("array %s is appended, no AppendedData", name);
    if (strcmp(type, "Float64") != 0 && strcmp(type, "Int64") != 0)
        fail_msg("array %s: type %s (Int64 or Float64 expected)", name, type);
    if (p + 24 > end) fail_msg("array %s: offset %ld past the end", name, off);
    memcpy(h, p, 24);
    p += 24;
    if (h[1] == 0 || h[0] != (want + h[1] - 1) / h[1] ||
        h[2] != want % h[1] || p + 8 * h[0] > end)
        fail_msg("array %s: compression header [%llu %llu %llu] for %llu "
                 "bytes", name, (unsigned long long)h[0],
                 (unsigned long long)h[1], (unsigned long long)h[2],
                 (unsigned long long)want);
    zs = (uint64_t *)malloc(8 * (size_t)h[0] + 8);
    memcpy(zs, p, 8 * (size_t)h[0]);
    p += 8 * h[0];
    raw = (unsigned char *)malloc((size_t)want + 1);
    for (uint64_t k = 0; k < h[0]; k++) {
        uLongf out = (uLongf)(k + 1 < h[0] || h[2] == 0 ? h[1] : h[2]);
        uLongf exp = out;
        if (p + zs[k] > end ||
            uncompress(raw + got, &out, p, (uLong)zs[k]) != Z_OK ||
            out != exp)
            fail_msg("array %s: block %llu does not inflate to %lu bytes",
                     name, (unsigned long long)k, (unsigned long)exp);
        got += out;
        p += zs[k];
    }
    if (got != want) fail_msg("array %s: %llu bytes, %llu expected", name,
                              (unsigned long long)got,
                              (unsigned long long)want);
    v = (double *)malloc((n + 1) * sizeof *v);
    for (size_t k = 0; k < n; k++) {
        if (type[0] == 'F') memcpy(&v[k], raw + 8 * k, 8);
        else {
            int64_t t;
            memcpy(&t, raw + 8 * k, 8);
            v[k] = (double)t;
        }
    }
    free(raw);
    free(zs);
    return v;
}

/* the n numbers of the DataArray named name (NULL if absent): ASCII
 * (reduce's modes.vtu) or appended (piezoshell-mpi's pieces) */
static double *vtk_array(const vtkf *f, const char *name, size_t n)
{
    char key[128], fmt[32] = "", type[32] = "", ofs[32] = "";
    const char *p, *s;
    char *q;
    double *v;
    snprintf(key, sizeof key, "Name=\"%s\"", name);
    p = strstr(f->buf, key);
    if (p == NULL) return NULL;
    for (s = p; s > f->buf && strncmp(s, "<DataArray", 10) != 0; s--) {}
    attr_str(s, "format", fmt, sizeof fmt);
    attr_str(s, "type", type, sizeof type);
    if (strcmp(fmt, "appended") == 0) {
        if (!attr_str(s, "offset", ofs, sizeof ofs))
            fail_msg("array %s: appended without an offset", name);
        return vtk_appended(f, name, atol(ofs), type, n);
    }
    p = strchr(p, '>') + 1;
    v = (double *)malloc((n + 1) * sizeof *v);
    for (size_t k = 0; k < n; k++) {
        v[k] = strtod(p, &q);
        if (q == p) fail_msg("array %s: value %zu is not a number", name, k);
        p = q;
    }
    while (*p == ' ' || *p == '\n') p++;
    if (strncmp(p, "</DataArray>", 12) != 0)
        fail_msg("array %s has more than %zu values", name, n);
    return v;
}

/* the next 'Name="mode_<digits>' at or after p (not mode_number) */
static const char *next_mode(const char *p)
{
    while ((p = strstr(p, "Name=\"mode_")) != NULL) {
        if (p[11] >= '0' && p[11] <= '9') return p;
        p++;
    }
    return NULL;
}

static void vtk_read(const char *path, vtkf *f)
{
    FILE *fp = fopen(path, "rb");
    long len;
    const char *p;
    double *t;
    if (fp == NULL) fail_msg("cannot open %s", path);
    fseek(fp, 0, SEEK_END);
    len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    f->buf = (char *)malloc((size_t)len + 1);
    if (fread(f->buf, 1, (size_t)len, fp) != (size_t)len) fail_msg("read %s", path);
    f->buf[len] = '\0';
    f->len = (size_t)len;
    fclose(fp);
    f->app = NULL;
    p = strstr(f->buf, "<AppendedData encoding=\"raw\">");
    if (p != NULL) {
        char ht[32] = "", cp[64] = "";
        const char *vf = strstr(f->buf, "<VTKFile ");
        p = strchr(p, '_');
        if (p == NULL) fail_msg("%s: AppendedData without '_'", path);
        f->app = (const unsigned char *)p + 1;
        if (vf == NULL || !attr_str(vf, "header_type", ht, sizeof ht) ||
            strcmp(ht, "UInt64") != 0 ||
            !attr_str(vf, "compressor", cp, sizeof cp) ||
            strcmp(cp, "vtkZLibDataCompressor") != 0)
            fail_msg("%s: appended data without header_type=\"UInt64\" "
                     "compressor=\"vtkZLibDataCompressor\"", path);
    }
    p = strstr(f->buf, "<Piece ");
    if (p == NULL || strstr(f->buf, "type=\"UnstructuredGrid\"") == NULL)
        fail_msg("%s: not an UnstructuredGrid with a Piece", path);
    f->np = attr_int(p, "NumberOfPoints");
    f->nc = attr_int(p, "NumberOfCells");
    f->narrays = 0;
    for (p = f->buf; (p = strstr(p, "<DataArray ")) != NULL; p++) f->narrays++;
    t = vtk_array(f, "node_tag", (size_t)f->np);
    if (t == NULL) fail_msg("%s: no node_tag", path);
    f->tag = (int64_t *)malloc(((size_t)f->np + 1) * sizeof(int64_t));
    for (int k = 0; k < f->np; k++) f->tag[k] = (int64_t)t[k];
    free(t);
}

static void vtk_free(vtkf *f)
{
    free(f->buf);
    free(f->tag);
}

double mpit_vtk(const char *seq, const char *mpi, int np, double tol)
{
    char path[4096];
    vtkf s, pc;
    double worst = 0;
    int nmode = 0, cells = 0;
    int64_t maxtag = 0;
    int *where = NULL;           /* node tag -> point of the sequential */
    int sgn[64];
    /* the program's own Phi_m.petsc, rows through dofmap.mtx: the pieces'
     * doubles must be its values bit for bit */
    pz_ctx c;
    pz_mat *dmap;
    double *Phi, umax[64];
    int nd, *row = NULL;         /* 3 tag + comp - 1 -> row of Phi_m */
    int64_t maxdt = 0;

    snprintf(path, sizeof path, "%s/reduce/modes.vtu", seq);
    vtk_read(path, &s);
    for (int k = 0; k < s.np; k++) if (s.tag[k] > maxtag) maxtag = s.tag[k];
    where = (int *)malloc(((size_t)maxtag + 1) * sizeof *where);
    for (int64_t t = 0; t <= maxtag; t++) where[t] = -1;
    for (int k = 0; k < s.np; k++) where[s.tag[k]] = k;
    for (const char *p = s.buf; (p = next_mode(p)) != NULL; p++) nmode++;
    assert_true(nmode <= 64);
    assert_true(nmode > 0);
    pz_ctx_init(&c);
    snprintf(path, sizeof path, "%s/reduce/dofmap.mtx", mpi);
    dmap = read_dense(&c, path);
    nd = dmap->m;
    for (int d = 0; d < nd; d++)
        if ((int64_t)PZ_AT(dmap, d, 0) > maxdt) maxdt = (int64_t)PZ_AT(dmap, d, 0);
    row = (int *)malloc(3 * ((size_t)maxdt + 1) * sizeof *row);
    for (int64_t q = 0; q < 3 * (maxdt + 1); q++) row[q] = -1;
    for (int d = 0; d < nd; d++) {
        int cp = (int)PZ_AT(dmap, d, 1);
        if (cp <= 3) row[3 * (int64_t)PZ_AT(dmap, d, 0) + cp - 1] = d;
    }
    Phi = (double *)malloc((size_t)nd * (size_t)nmode * sizeof *Phi);
    snprintf(path, sizeof path, "%s/reduce/Phi_m.petsc", mpi);
    assert_int_equal(read_petsc_vecs(path, nd, nmode, Phi), 0);
    for (int i = 0; i < nmode; i++) umax[i] = 0;
    /* the masters exist and name every piece */
    {
        static const char *const masters[] = {"modes.pvtu", "modes.pvd"};
        for (int k = 0; k < 2; k++) {
            FILE *fp;
            char buf[1 << 16];
            size_t n;
            snprintf(path, sizeof path, "%s/reduce/%s", mpi, masters[k]);
            fp = fopen(path, "rb");
            if (fp == NULL) fail_msg("no %s", path);
            n = fread(buf, 1, sizeof buf - 1, fp);
            buf[n] = '\0';
            fclose(fp);
            if (k == 0) {
                int pieces = 0;
                for (const char *p = buf; (p = strstr(p, "<Piece ")) != NULL; p++)
                    pieces++;
                assert_int_equal(pieces, np);
                assert_non_null(strstr(buf, "PUnstructuredGrid"));
            } else {
                int sets = 0;
                for (const char *p = buf; (p = strstr(p, "<DataSet ")) != NULL; p++)
                    sets++;
                assert_int_equal(sets, nmode);
                assert_non_null(strstr(buf, ".pvtu"));
            }
        }
    }
    for (int r = 0; r < np; r++) {
        snprintf(path, sizeof path, "%s/reduce/modes/modes_p%d.vtu", mpi, r);
        vtk_read(path, &pc);
        cells += pc.nc;
        /* points, connectivity, offsets, types, 4 cell data, node_tag,
         * the modes; field data freq_hz, mode_number */
        assert_int_equal(pc.narrays, 2 + 1 + 3 + 4 + 1 + nmode);
        for (int i = 0; i < nmode; i++) {
            char name[32];
            const char *p = next_mode(s.buf);
            double *a, *b, amax = 0, dp = 0, dm = 0, dif;
            for (int k = 0; k < i; k++) p = next_mode(p + 1);
            snprintf(name, sizeof name, "%.*s", (int)(strchr(p + 6, '"') - p - 6),
                     p + 6);
            a = vtk_array(&s, name, 3 * (size_t)s.np);
            b = vtk_array(&pc, name, 3 * (size_t)pc.np);
            if (b == NULL) fail_msg("%s: no %s", path, name);
            for (int k = 0; k < 3 * s.np; k++) amax = fmax(amax, fabs(a[k]));
            /* up to sign: the piece's values against the sequential ones
             * at the same node tag */
            for (int k = 0; k < pc.np; k++) {
                int q = pc.tag[k] <= maxtag ? where[pc.tag[k]] : -1;
                if (q < 0) fail_msg("%s: node tag %lld not in %s/reduce/"
                                    "modes.vtu", path, (long long)pc.tag[k],
                                    seq);
                for (int d = 0; d < 3; d++) {
                    dp = fmax(dp, fabs(b[3 * k + d] - a[3 * q + d]));
                    dm = fmax(dm, fabs(b[3 * k + d] + a[3 * q + d]));
                }
            }
            /* one sign per mode, over all pieces (piece 0 sets it) */
            if (r == 0) sgn[i] = dp <= dm ? 1 : -1;
            dif = sgn[i] > 0 ? dp : dm;
            /* bit for bit Phi_m.petsc's column of this name (the pieces'
             * modes are in its column order), 0 at fixed DOFs */
            {
                int j = 0;
                for (const char *t = next_mode(pc.buf);
                     t != NULL && strncmp(t + 6, name, strlen(name)) != 0;
                     t = next_mode(t + 1))
                    j++;
                assert_true(j < nmode);
                for (int k = 0; k < pc.np; k++)
                    for (int d = 0; d < 3; d++) {
                        int64_t t = pc.tag[k];
                        int q = t <= maxdt ? row[3 * t + d] : -1;
                        double want = q >= 0 ? Phi[(size_t)j * (size_t)nd +
                                                   (size_t)q] : 0.0;
                        if (b[3 * k + d] != want)
                            fail_msg("%s %s: point %d (tag %lld) comp %d: "
                                     "%.17g, Phi_m.petsc %.17g", path, name,
                                     k, (long long)t, d + 1, b[3 * k + d],
                                     want);
                    }
            }
            if (!(dif <= tol * amax))
                fail_msg("%s %s: difference %.3g of %.3g (sign %d)", path,
                         name, dif, amax, sgn[i]);
            worst = fmax(worst, dif / amax);
            free(a);
            free(b);
        }
        /* one file per mode and piece: "displacement" is the piece's
         * mode times one factor (the largest translation over all pieces
         * 1, checked below) */
        {
            int nm = 0;
            char mname[32];
            for (const char *p = s.buf; (p = next_mode(p)) != NULL; p++) {
                int k = atoi(p + 11);
                vtkf mf;
                double *u, *ph, big = 0, ratio = 0, err = 0, un = 0;
                snprintf(path, sizeof path, "%s/reduce/modes/mode_%d_p%d.vtu",
                         mpi, k, r);
                vtk_read(path, &mf);
                assert_int_equal(mf.np, pc.np);
                assert_int_equal(mf.nc, pc.nc);
                u = vtk_array(&mf, "displacement", 3 * (size_t)mf.np);
                snprintf(mname, sizeof mname, "mode_%d", k);
                ph = vtk_array(&pc, mname, 3 * (size_t)pc.np);
                if (u == NULL || ph == NULL) fail_msg("%s: no displacement", path);
                for (int q = 0; q < 3 * mf.np; q++)
                    if (fabs(ph[q]) > big) { big = fabs(ph[q]); ratio = u[q] / ph[q]; }
                for (int q = 0; q < 3 * mf.np; q++)
                    err = fmax(err, fabs(u[q] - ratio * ph[q]));
                for (int q = 0; q < mf.np; q++)
                    un = fmax(un, sqrt(u[3 * q] * u[3 * q] + u[3 * q + 1] *
                                       u[3 * q + 1] + u[3 * q + 2] * u[3 * q + 2]));
                if (!(err <= 1e-14)) fail_msg("%s: displacement is not a "
                                              "multiple of %s (%.3g)", path,
                                              mname, err);
                umax[nm] = fmax(umax[nm], un);
                free(u);
                free(ph);
                vtk_free(&mf);
                nm++;
            }
            assert_int_equal(nm, nmode);
        }
        vtk_free(&pc);
    }
    assert_int_equal(cells, s.nc);        /* the pieces cover the mesh once */
    for (int i = 0; i < nmode; i++)
        if (!(fabs(umax[i] - 1.0) <= 1e-12))
            fail_msg("mode file %d: largest translation %.17g, not 1", i,
                     umax[i]);
    free(row);
    free(Phi);
    pz_mat_free(&c, &dmap);
    free(where);
    vtk_free(&s);
    return worst;
}

int mpit_pictures(const char *seq, const char *mpi)
{
    pz_ctx c;
    pz_stage_in *a = NULL, *b = NULL;
    const pz_ynode *pa, *pb;
    int n;
    pz_ctx_init(&c);
    if (pz_stage_open(&c, seq, "reduce", &a) != PZ_OK)
        fail_msg("%s/reduce: %s", seq, c.msg);
    if (pz_stage_open(&c, mpi, "reduce", &b) != PZ_OK)
        fail_msg("%s/reduce: %s", mpi, c.msg);
    pa = pz_stage_in_data(a, "mode_view.pictures");
    pb = pz_stage_in_data(b, "mode_view.pictures");
    if (pa == NULL || pa->kind != PZ_Y_SEQ)
        fail_msg("%s: no data.mode_view.pictures list", seq);
    if (pb == NULL || pb->kind != PZ_Y_SEQ)
        fail_msg("%s: no data.mode_view.pictures list", mpi);
    if (pa->n != pb->n)
        fail_msg("pictures: %d in %s, %d in %s", pa->n, seq, pb->n, mpi);
    /* gnuplot absent: both say why, as reduce does */
    if (pa->n == 0 &&
        (pz_stage_in_data(a, "mode_view.pictures_skipped") == NULL ||
         pz_stage_in_data(b, "mode_view.pictures_skipped") == NULL))
        fail_msg("no pictures and no data.mode_view.pictures_skipped");
    for (int k = 0; k < pa->n; k++) {
        char *path = NULL, sig[8];
        FILE *f;
        size_t got;
        long size;
        static const char png[8] = {'\x89', 'P', 'N', 'G', '\r', '\n',
                                    '\x1a', '\n'};
        assert_string_equal(pa->vals[k]->str, pb->vals[k]->str);
        /* listed among the manifest's files (hash verified by open) */
        if (pz_stage_in_path(&c, b, pb->vals[k]->str, &path) != PZ_OK)
            fail_msg("%s: %s", mpi, c.msg);
        f = fopen(path, "rb");
        if (f == NULL) fail_msg("%s: %s", path, strerror(errno));
        got = fread(sig, 1, 8, f);
        fseek(f, 0, SEEK_END);
        size = ftell(f);
        fclose(f);
        if (got != 8 || memcmp(sig, png, 8) != 0 || size < 1000)
            fail_msg("%s: not a PNG (%ld bytes)", path, size);
        pz_free(&c, path);
    }
    n = pa->n;
    pz_stage_in_free(&c, &a);
    pz_stage_in_free(&c, &b);
    return n;
}
