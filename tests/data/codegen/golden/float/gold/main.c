/* main.c: example use of "gold" -- runs the test vectors and reports.
 * Exit status 0 when every output matches.  Only this file uses stdio.
 * Define GOLD_DUMP to print every output (for external models). */
#include <stdio.h>

#include "gold.h"
#include "gold_vectors.h"

int main(void)
{
    static gold_state s;
    gold_sig u[GOLD_NU];
    double maxerr = 0.0, ss = 0.0, rms;
    long k, bad = 0;
    int m;

    gold_init(&s);
    for (k = 0; k < GOLD_NVEC; k++) {
        gold_output(&s, gold_vec_y[k], u);
        for (m = 0; m < GOLD_NU; m++) {
            double ref = (double)gold_vec_u[k][m];
            double err = (double)u[m] - ref;
            if (err < 0)
                err = -err;
            if (err > maxerr)
                maxerr = err;
            ss += ref * ref;
#ifdef GOLD_DUMP
            printf("%ld %d %.17g\n", k, m, (double)u[m]);
#endif
        }
        gold_update(&s, gold_vec_y[k], gold_vec_uapp[k]);
    }
    rms = ss > 0.0 ? ss / ((double)GOLD_NVEC * GOLD_NU) : 1.0;
    /* sqrt without libm: a few Newton steps */
    {
        double r = rms > 1.0 ? rms : 1.0;
        int it;
        for (it = 0; it < 200; it++)
            r = 0.5 * (r + rms / r);
        rms = r;
    }
#ifdef GOLD_NUMERIC_FIXED
    bad = maxerr > 0.0;
#else
    bad = maxerr > GOLD_VEC_TOL * rms;
#endif
    printf("gold: %d steps, max |u - ref| = %.6g (%.3g of RMS), "
           "status 0x%lx: %s\n", (int)GOLD_NVEC, maxerr,
           maxerr / rms, (unsigned long)gold_status(&s),
           bad ? "FAIL" : "ok");
    return bad ? 1 : 0;
}
