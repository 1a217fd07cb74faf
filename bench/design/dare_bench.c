/* dare_bench.c: time dsn_dare_solve on one case folder (A B Q R .mtx) and
 * write its solution as P_pz.mtx; one JSON line on stdout.
 *   dare_bench DIR MODE REPS     MODE: full (QZ + SDA cross-check + checks)
 *                                      qz   (QZ alone, with the checks)
 *                                      sda  (SDA alone, with the checks)
 * Built and run by bench/design/run.py (not part of the product). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/ctx.h"
#include "core/mm.h"
#include "design/dare.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    pz_ctx c;
    pz_mat *A = NULL, *B = NULL, *Q = NULL, *R = NULL, *P = NULL;
    dsn_dare_opts o;
    dsn_dare_info info;
    char p[4096];
    double t[64];
    int reps, k, st = 0;
    if (argc < 4) return 2;
    pz_ctx_init(&c);
    reps = atoi(argv[3]);
    if (reps < 1) reps = 1;
    if (reps > 64) reps = 64;
    snprintf(p, sizeof(p), "%s/A.mtx", argv[1]);
    if (pz_mm_read_dense(&c, p, &A)) goto fail;
    snprintf(p, sizeof(p), "%s/B.mtx", argv[1]);
    if (pz_mm_read_dense(&c, p, &B)) goto fail;
    snprintf(p, sizeof(p), "%s/Q.mtx", argv[1]);
    if (pz_mm_read_dense(&c, p, &Q)) goto fail;
    snprintf(p, sizeof(p), "%s/R.mtx", argv[1]);
    if (pz_mm_read_dense(&c, p, &R)) goto fail;
    dsn_dare_opts_init(&o);
    if (strcmp(argv[2], "qz") == 0) o.crosscheck = 0;
    if (strcmp(argv[2], "sda") == 0) { o.crosscheck = 0; o.method = DSN_DARE_SDA; }
    for (k = 0; k < reps; k++) {
        double t0 = now();
        pz_mat_free(&c, &P);
        pz_ctx_clear(&c);
        st = dsn_dare_solve(&c, A, B, Q, R, &o, &P, NULL, &info);
        t[k] = now() - t0;
    }
    qsort(t, (size_t)reps, sizeof(double), cmp);
    if (st >= 0) {
        snprintf(p, sizeof(p), "%s/P_pz_%s.mtx", argv[1], argv[2]);
        pz_mm_write_dense(&c, p, P, NULL);
    }
    /* JSON has no inf/nan: non-finite values are written as -1 (status
     * < 0 says the solution is absent) */
#define FIN(x) (isfinite(x) ? (x) : -1.0)
    printf("{\"status\": %d, \"time\": %.6g, \"residual\": %.6g, "
           "\"cond\": %.6g, \"digits\": %.3g, \"rho\": %.17g, "
           "\"solver\": \"%s\", \"qz_residual\": %.6g, "
           "\"sda_residual\": %.6g, \"error_estimate\": %.6g, "
           "\"newton_steps\": %d, \"msg\": \"", st, t[0],
           FIN(info.residual), FIN(info.cond), FIN(info.digits),
           FIN(info.spectral_radius),
           info.method == DSN_DARE_QZ ? "qz" : "sda", FIN(info.qz_residual),
           FIN(info.sda_residual), FIN(info.error_estimate),
           info.newton_steps);
    for (k = 0; c.msg[k] && k < 300; k++)
        if (c.msg[k] != '"' && c.msg[k] != '\\') putchar(c.msg[k]);
    printf("\"}\n");
    pz_mat_free(&c, &A); pz_mat_free(&c, &B); pz_mat_free(&c, &Q);
    pz_mat_free(&c, &R); pz_mat_free(&c, &P);
    return 0;
fail:
    printf("{\"status\": -9, \"msg\": \"read failed\"}\n");
    return 1;
}
