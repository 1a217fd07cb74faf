/* rd_bench.c: time rd_modes_compute on K.mtx, M.mtx (the reduce benchmark
 * driver; bench/reduce/bench.py builds and runs it).
 *
 * usage: rd_bench K.mtx M.mtx k [sigma] [tol] [free] [block] [ncv]
 *   block: rd_modes_opts.block (0: single-vector Spectra; default: the
 *   library's, RD_BLOCK_AUTO = -1); ncv: rd_modes_opts.ncv.
 * RD_BENCH_LOG set: the library's -v lines (time breakdown) on stderr.
 * Prints one line of JSON: n, k, the frequencies, the times (total and by
 * part), solves, residual, M-orthonormality error, factor size and peak RSS.
 */
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <time.h>

#include "core/mm.h"
#include "reduce/modes.h"

/* the log line, with the peak resident memory so far (VmHWM) */
static void log_line(int level, const char *line, void *data)
{
    char buf[256];
    long hwm = -1;
    FILE *f = fopen("/proc/self/status", "r");
    (void)level;
    (void)data;
    while (f != NULL && fgets(buf, sizeof buf, f) != NULL)
        if (sscanf(buf, "VmHWM: %ld", &hwm) == 1) break;
    if (f != NULL) fclose(f);
    fprintf(stderr, "[peak %ld MB] %s\n", hwm / 1024, line);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    pz_ctx c;
    pz_sparse *K = NULL, *M = NULL;
    rd_modes_opts o;
    rd_modes *md = NULL;
    struct rusage ru;
    double t0, t_read;
    int st;

    if (argc < 4) {
        fprintf(stderr, "usage: rd_bench K.mtx M.mtx k [sigma] [tol] [free] [block]\n");
        return 2;
    }
    pz_ctx_init(&c);
    pz_suitesparse_install(&c);
    if (getenv("RD_BENCH_LOG") != NULL) {  /* the breakdown lines (-v) */
        c.verbosity = 2;
        c.log = log_line;
    }
    t0 = now();
    st = pz_mm_read_sparse(&c, argv[1], &K);
    if (st == PZ_OK) st = pz_mm_read_sparse(&c, argv[2], &M);
    t_read = now() - t0;
    if (st != PZ_OK) {
        fprintf(stderr, "rd_bench: %s\n", c.msg);
        return 1;
    }
    rd_modes_opts_init(&o);
    o.count = atoi(argv[3]);
    if (argc > 4) o.sigma = atof(argv[4]);
    if (argc > 5) o.tol = atof(argv[5]);
    if (argc > 6) o.free = atoi(argv[6]);
    if (argc > 7) o.block = atoi(argv[7]);
    if (argc > 8) o.ncv = atoi(argv[8]);
    st = rd_modes_compute(&c, K, M, &o, &md);
    if (st < 0) {
        fprintf(stderr, "rd_bench: %s\n", c.msg);
        return 1;
    }
    getrusage(RUSAGE_SELF, &ru);
    printf("{\"n\": %d, \"k\": %d, \"t_read\": %.4f, \"t_total\": %.4f,"
           " \"t_factor\": %.4f, \"t_lanczos\": %.4f, \"t_solve\": %.4f,"
           " \"t_inertia\": %.4f, \"block\": %d,"
           " \"nops\": %ld, \"nruns\": %d, \"sigma\": %.17g,"
           " \"max_resid\": %.3e, \"orth\": %.3e, \"factor_nnz\": %.0f,"
           " \"nnz_K\": %lld, \"nnz_M\": %lld, \"maxrss_kb\": %ld,"
           " \"freq_hz\": [",
           md->n, md->r, t_read, md->t_total, md->t_factor, md->t_lanczos,
           md->t_solve,
           md->t_inertia, md->block, md->nops, md->nruns, md->sigma, md->max_resid,
           md->orth, md->factor_nnz, (long long)K->p[K->n],
           (long long)M->p[M->n], ru.ru_maxrss);
    for (int i = 0; i < md->r; i++)
        printf("%s%.12g", i ? ", " : "", md->freq_hz[i]);
    printf("]}\n");
    rd_modes_free(&c, &md);
    pz_sparse_free(&c, &K);
    pz_sparse_free(&c, &M);
    return 0;
}
