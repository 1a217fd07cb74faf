/* mpi_compare.c: see mpi_compare.h. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "pz_test.h"
#include "core/dense.h"
#include "core/mm.h"
#include "mpi_compare.h"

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
