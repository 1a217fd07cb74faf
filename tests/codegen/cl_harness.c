/* cl_harness.c: the generated controller (prefix ctrl, any numeric type)
 * in closed loop with a discrete plant, host only.
 *
 *   cl_harness PLANT.txt MODE SETTLE_S WINDOW_S SEED [B0 B1 GAIN]
 * PLANT.txt (written by test_closedloop.c): "np nu ny nw", T, then Phi,
 * Gamma, Eps, C row by row, then the hardware numbers "y_fs u_fs gain
 * limit noise_rms adc_bits dac_bits w_max", then "ntones f1 f2 ...".
 * MODE 0: open loop (u = 0); 1: closed loop.
 * Signal chain: y = C x + ADC noise (Gaussian, noise_rms), quantized to the
 * ADC's bits over +-y_fs; the controller's u goes to the DAC (quantized to
 * dac_bits over +-u_fs), the amplifier (gain, clamp at +-limit) drives the
 * plant, and the DAC value is what the update is told (u_applied).
 * Disturbance: w = (w_max / ntones) sum_t sin(2 pi f_t k T), times GAIN
 * between B0 and B1 seconds (a burst, to drive the actuator into its
 * limit; default none).
 * Output: after SETTLE_S seconds, over WINDOW_S seconds, the amplitude of
 * each tone in y1 (least-squares sine/cosine fit), the broadband residual
 * (RMS of y1 with the fitted tones removed), the largest |patch V| and the
 * controller's status word:
 *   tone <f> <amp>   broadband <rms>   umax <V>   status <hex>
 * Written for the codegen tests; the sim stage builds the full simulator.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctrl.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define MAXN 64

static double Phi[MAXN][MAXN], Gam[MAXN][8], Eps[MAXN][8], Cm[8][MAXN];

static uint64_t rs = 88172645463325252ULL;
static double urand(void)
{
    rs ^= rs << 13;
    rs ^= rs >> 7;
    rs ^= rs << 17;
    return ((double)(rs >> 11) + 0.5) / 9007199254740992.0;
}
static double grand(void)
{
    return sqrt(-2.0 * log(urand())) * cos(2.0 * M_PI * urand());
}

static double quant(double v, double fs, int bits)
{
    double lsb = 2.0 * fs / ldexp(1.0, bits), code = floor(v / lsb + 0.5);
    double cmax = ldexp(1.0, bits - 1) - 1.0;
    if (code > cmax)
        code = cmax;
    if (code < -cmax - 1.0)
        code = -cmax - 1.0;
    return code * lsb;
}

int main(int argc, char **argv)
{
    FILE *f;
    int np, nu, ny, nw, i, j, t, nt, mode, abits, dbits;
    double T, yfs, ufs, gain, lim, noise, wmax, fr[16], settle, window;
    double x[MAXN], xn[MAXN], ac[16], as[16], umax = 0.0;
    double b0 = -1.0, b1 = -1.0, bg = 1.0;
    double *ylog;
    long k, N, K0, M;
    static ctrl_state s;
    ctrl_sig y[CTRL_NY], u[CTRL_NU], ua[CTRL_NU];
    double patch[CTRL_NU];

    if (argc < 6)
        return 2;
    f = fopen(argv[1], "r");
    mode = atoi(argv[2]);
    settle = atof(argv[3]);
    window = atof(argv[4]);
    rs += (uint64_t)atol(argv[5]);
    if (argc >= 9) {
        b0 = atof(argv[6]);
        b1 = atof(argv[7]);
        bg = atof(argv[8]);
    }
    if (!f || fscanf(f, "%d %d %d %d %lf", &np, &nu, &ny, &nw, &T) != 5
        || np > MAXN || nu != CTRL_NU || ny != CTRL_NY || nw > 8)
        return 2;
    for (i = 0; i < np; i++)
        for (j = 0; j < np; j++)
            if (fscanf(f, "%lf", &Phi[i][j]) != 1)
                return 2;
    for (i = 0; i < np; i++)
        for (j = 0; j < nu; j++)
            if (fscanf(f, "%lf", &Gam[i][j]) != 1)
                return 2;
    for (i = 0; i < np; i++)
        for (j = 0; j < nw; j++)
            if (fscanf(f, "%lf", &Eps[i][j]) != 1)
                return 2;
    for (i = 0; i < ny; i++)
        for (j = 0; j < np; j++)
            if (fscanf(f, "%lf", &Cm[i][j]) != 1)
                return 2;
    if (fscanf(f, "%lf %lf %lf %lf %lf %d %d %lf %d", &yfs, &ufs, &gain, &lim,
               &noise, &abits, &dbits, &wmax, &nt) != 9 || nt > 16)
        return 2;
    for (t = 0; t < nt; t++)
        if (fscanf(f, "%lf", &fr[t]) != 1)
            return 2;
    fclose(f);

    K0 = (long)(settle / T + 0.5);
    M = (long)(window / T + 0.5);
    N = K0 + M;
    ylog = calloc((size_t)M, sizeof(double));
    if (!ylog)
        return 2;
    memset(x, 0, sizeof x);
    ctrl_init(&s);
    for (k = 0; k < N; k++) {
        double w = 0.0;
        for (t = 0; t < nt; t++)
            w += wmax / nt * sin(2.0 * M_PI * fr[t] * (double)k * T);
        if ((double)k * T >= b0 && (double)k * T < b1)
            w *= bg;
        for (j = 0; j < ny; j++) {
            double v = noise * grand(), yv;
            for (i = 0; i < np; i++)
                v += Cm[j][i] * x[i];
            yv = quant(v, yfs, abits);
            if (j == 0 && k >= K0)
                ylog[k - K0] = v;
#ifdef CTRL_NUMERIC_FIXED
            {
                double q = floor(yv / yfs * (double)CTRL_ONE + 0.5);
                if (q > (double)CTRL_ONE)
                    q = (double)CTRL_ONE;
                if (q < -(double)CTRL_ONE)
                    q = -(double)CTRL_ONE;
                y[j] = (ctrl_sig)q;
            }
#else
            y[j] = (ctrl_sig)(yv / yfs);
#endif
        }
        if (mode) {
            ctrl_output(&s, y, u);
            for (j = 0; j < nu; j++) {
                double dv = quant((double)u[j] / (double)CTRL_ONE * ufs, ufs, dbits);
#ifdef CTRL_NUMERIC_FIXED
                ua[j] = (ctrl_sig)floor(dv / ufs * (double)CTRL_ONE + 0.5);
#else
                ua[j] = (ctrl_sig)(dv / ufs);
#endif
                patch[j] = dv * gain;
                if (patch[j] > lim)
                    patch[j] = lim;
                if (patch[j] < -lim)
                    patch[j] = -lim;
                if (fabs(patch[j]) > umax)
                    umax = fabs(patch[j]);
            }
            ctrl_update(&s, y, ua);
        } else
            for (j = 0; j < nu; j++)
                patch[j] = 0.0;
        for (i = 0; i < np; i++) {
            double v = 0.0;
            for (j = 0; j < np; j++)
                v += Phi[i][j] * x[j];
            for (j = 0; j < nu; j++)
                v += Gam[i][j] * patch[j];
            for (j = 0; j < nw; j++)
                v += Eps[i][j] * w;
            xn[i] = v;
        }
        memcpy(x, xn, sizeof(double) * (size_t)np);
    }
    /* tone fit over the window (the tones are nearly orthogonal over it) */
    for (t = 0; t < nt; t++) {
        double sc = 0.0, ss = 0.0;
        for (k = 0; k < M; k++) {
            double ph = 2.0 * M_PI * fr[t] * (double)(k + K0) * T;
            sc += ylog[k] * cos(ph);
            ss += ylog[k] * sin(ph);
        }
        ac[t] = 2.0 * sc / (double)M;
        as[t] = 2.0 * ss / (double)M;
        printf("tone %.6g %.6e\n", fr[t], hypot(ac[t], as[t]));
    }
    {
        double r2 = 0.0;
        for (k = 0; k < M; k++) {
            double v = ylog[k];
            for (t = 0; t < nt; t++) {
                double ph = 2.0 * M_PI * fr[t] * (double)(k + K0) * T;
                v -= ac[t] * cos(ph) + as[t] * sin(ph);
            }
            r2 += v * v;
        }
        printf("broadband %.6e\n", sqrt(r2 / (double)M));
    }
    printf("umax %.6g\nstatus %lx\n", umax, (unsigned long)ctrl_status(&s));
    free(ylog);
    return 0;
}
