/* cg_test.h: helpers shared by the codegen tests (header-only). */
#ifndef CG_TEST_H
#define CG_TEST_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pz_test.h"
#include "codegen/cg.h"

/* What tests/codegen/cl_harness.c reports of a closed-loop run. */
typedef struct cg_cl_result {
    double tone[16], broad, umax;
    int nt;
    unsigned long status;
} cg_cl_result;

/* Parse the harness's report file (lines "tone f a", "broadband x",
 * "umax x", "status hex"); asserts the file opens and has a tone. */
static inline void cg_test_read_report(const char *path, cg_cl_result *res)
{
    char line[256];
    FILE *p = fopen(path, "r");
    assert_non_null(p);
    memset(res, 0, sizeof *res);
    while (fgets(line, sizeof line, p)) {
        double f, a;
        if (sscanf(line, "tone %lf %lf", &f, &a) == 2 && res->nt < 16)
            res->tone[res->nt++] = a;
        sscanf(line, "broadband %lf", &res->broad);
        sscanf(line, "umax %lf", &res->umax);
        sscanf(line, "status %lx", &res->status);
    }
    fclose(p);
    assert_true(res->nt >= 1);
}

/* The hardware section of the funnel sketch in DESIGN.md. */
static inline cg_hw cg_test_hw(void)
{
    cg_hw hw;
    hw.y_fs = 10.0;
    hw.u_fs = 10.0;
    hw.amp_gain = 20.0;
    hw.amp_limit = 200.0;
    hw.noise_rms = 1e-3;
    hw.w_max = 1.0;
    hw.adc_bits = 16;
    hw.dac_bits = 16;
    return hw;
}

/* Load a design: 0 the synthetic design at 1 kHz (tests/data/synthetic),
 * 1 at 10 kHz (tests/data/codegen/synthetic_10k, made by make_design.py),
 * 2 and 3 the order-8 (one tone) designs at 1 and 10 kHz, 4 a two-sensor,
 * two-actuator design (order 18) for the MIMO code paths. */
static const char *const CG_TEST_DESIGNS[5] = {
    "tests/data/synthetic/design", "tests/data/codegen/synthetic_10k",
    "tests/data/codegen/order8_1k", "tests/data/codegen/order8_10k",
    "tests/data/codegen/mimo_1k"};
static const char *const CG_TEST_NAMES[5] = {
    "order 12, 1 kHz", "order 12, 10 kHz", "order 8, 1 kHz", "order 8, 10 kHz",
    "2x2, order 18, 1 kHz"};

static inline cg_inputs *cg_test_load(pz_ctx *c, int which)
{
    char dd[1024], rd[1024];
    cg_inputs *in = NULL;
    int st;
    snprintf(dd, sizeof dd, "%s", pz_test_src(CG_TEST_DESIGNS[which]));
    snprintf(rd, sizeof rd, "%s", pz_test_src("tests/data/synthetic/reduce"));
    st = cg_inputs_load(c, dd, rd, &in);
    if (st)
        print_error("load: %s\n", c->msg);
    assert_int_equal(st, PZ_OK);
    return in;
}

/* The plant file of the closed-loop harness (cl_harness.c reads it):
 * sizes and T, Phi, Gamma, Eps, C row-major, the hardware line with the
 * disturbance amplitude w (the harness drives w / ntones per tone), and
 * the tone frequencies. */
static inline void cg_test_write_plant(const cg_inputs *in, const cg_hw *hw,
                                       double w, const char *path)
{
    FILE *f = fopen(path, "w");
    const cg_plant *p = &in->p;
    int np = p->Phi->m, i, j, k;
    assert_non_null(f);
    fprintf(f, "%d %d %d %d %.17g\n", np, p->Gamma->n, p->C->m, p->Eps->n,
            in->d.T);
    for (i = 0; i < np; i++)
        for (j = 0; j < np; j++)
            fprintf(f, "%.17g\n", PZ_AT(p->Phi, i, j));
    for (i = 0; i < np; i++)
        for (j = 0; j < p->Gamma->n; j++)
            fprintf(f, "%.17g\n", PZ_AT(p->Gamma, i, j));
    for (i = 0; i < np; i++)
        for (j = 0; j < p->Eps->n; j++)
            fprintf(f, "%.17g\n", PZ_AT(p->Eps, i, j));
    for (i = 0; i < p->C->m; i++)
        for (j = 0; j < np; j++)
            fprintf(f, "%.17g\n", PZ_AT(p->C, i, j));
    fprintf(f, "%.17g %.17g %.17g %.17g %.17g %d %d %.17g %d\n", hw->y_fs,
            hw->u_fs, hw->amp_gain, hw->amp_limit, hw->noise_rms,
            hw->adc_bits, hw->dac_bits, w, in->d.ntones);
    for (k = 0; k < in->d.ntones; k++)
        fprintf(f, "%.17g\n", in->freq_hz[k]);
    fclose(f);
}

#endif /* CG_TEST_H */
