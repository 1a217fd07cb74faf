/* cg_test.h: helpers shared by the codegen tests (header-only). */
#ifndef CG_TEST_H
#define CG_TEST_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pz_test.h"
#include "codegen/cg.h"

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

/* Load the synthetic design at 1 kHz (tests/data/synthetic) or 10 kHz
 * (tests/data/codegen/synthetic_10k, made by make_design.py). */
static inline cg_inputs *cg_test_load(pz_ctx *c, int tenk)
{
    char dd[1024], rd[1024];
    cg_inputs *in = NULL;
    int st;
    snprintf(dd, sizeof dd, "%s", pz_test_src(tenk ? "tests/data/codegen/synthetic_10k"
                                                   : "tests/data/synthetic/design"));
    snprintf(rd, sizeof rd, "%s", pz_test_src("tests/data/synthetic/reduce"));
    st = cg_inputs_load(c, dd, rd, &in);
    if (st)
        print_error("load: %s\n", c->msg);
    assert_int_equal(st, PZ_OK);
    return in;
}

#endif /* CG_TEST_H */
