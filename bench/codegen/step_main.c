/* step_main.c: NSTEP controller steps (output + update) on fixed inputs,
 * for instruction counting (bench/codegen/count.sh): the count of a build
 * with NSTEP = N minus that of NSTEP = 0, divided by N, is the cost of one
 * step.  Links against any generated folder (PFX = its prefix). */
#include <stdint.h>
#include <stdio.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define P(x) CAT(PFX, x)
#include PFX_H

#ifndef NSTEP
#define NSTEP 100
#endif

int main(void)
{
    static P(_state) s;
    P(_sig) y[8], u[8];
    int k, j;
    P(_init)(&s);
    for (j = 0; j < 8; j++)
        y[j] = (P(_sig))(0.01 * 1000);   /* a small, nonzero reading */
    for (k = 0; k < NSTEP; k++) {
        P(_output)(&s, y, u);
        P(_update)(&s, y, u);
    }
    printf("done %d\n", (int)s.status);
    return 0;
}
