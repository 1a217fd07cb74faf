/* rt_signal.c: random numbers, shaker excitations and the signal chain
 * (see runtime/rt_signal.h).
 *
 * References: xoshiro256** and splitmix64, D. Blackman and S. Vigna,
 * "Scrambled linear pseudorandom number generators", ACM TOMS 47(4), 2021
 * (algorithm re-typed from the paper's description, no code copied);
 * biquads from R. Bristow-Johnson, "Cookbook formulae for audio EQ biquad
 * filter coefficients" (Q = 1/sqrt 2: 2nd-order Butterworth).
 */
#include "runtime/rt_signal.h"

#include <math.h>

#define RT_PI 3.14159265358979323846

/* ---- random numbers ---------------------------------------------------- */

static uint64_t rt_splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

void rt_rng_seed(rt_rng *r, uint64_t seed)
{
    uint64_t x = seed;
    int i;
    for (i = 0; i < 4; i++) r->s[i] = rt_splitmix64(&x);
    r->have_spare = 0;
    r->spare = 0.0;
}

static uint64_t rt_rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t rt_rng_next(rt_rng *r)
{
    uint64_t *s = r->s;
    uint64_t result = rt_rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rt_rotl(s[3], 45);
    return result;
}

double rt_rng_uniform(rt_rng *r)
{
    return (double)(rt_rng_next(r) >> 11) * 0x1.0p-53;   /* 53 bits */
}

double rt_rng_normal(rt_rng *r)
{
    double u, v, s, f;
    if (r->have_spare) {
        r->have_spare = 0;
        return r->spare;
    }
    do {                                     /* Marsaglia's polar method */
        u = 2.0 * rt_rng_uniform(r) - 1.0;
        v = 2.0 * rt_rng_uniform(r) - 1.0;
        s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    f = sqrt(-2.0 * log(s) / s);
    r->spare = v * f;
    r->have_spare = 1;
    return u * f;
}

/* ---- excitations ------------------------------------------------------- */

static void rt_biquad_set(rt_biquad *q, int highpass, double f, double dt)
{
    double w0 = 2.0 * RT_PI * f * dt, cs = cos(w0);
    double alpha = sin(w0) / (2.0 * (1.0 / sqrt(2.0))), a0 = 1.0 + alpha;
    if (highpass) {
        q->b0 = (1.0 + cs) / 2.0 / a0;
        q->b1 = -(1.0 + cs) / a0;
        q->b2 = (1.0 + cs) / 2.0 / a0;
    } else {
        q->b0 = (1.0 - cs) / 2.0 / a0;
        q->b1 = (1.0 - cs) / a0;
        q->b2 = (1.0 - cs) / 2.0 / a0;
    }
    q->a1 = -2.0 * cs / a0;
    q->a2 = (1.0 - alpha) / a0;
    q->x1 = q->x2 = q->y1 = q->y2 = 0.0;
}

static double rt_biquad_step(rt_biquad *q, double x)
{
    double y = q->b0 * x + q->b1 * q->x1 + q->b2 * q->x2 - q->a1 * q->y1
               - q->a2 * q->y2;
    q->x2 = q->x1;
    q->x1 = x;
    q->y2 = q->y1;
    q->y1 = y;
    return y;
}

static double rt_band_step(rt_excitation *e, double x)
{
    if (e->f_lo > 0.0) x = rt_biquad_step(&e->hp, x);
    return rt_biquad_step(&e->lp, x);
}

int rt_excitation_prepare(pz_ctx *c, rt_excitation *e, int k, double dt)
{
    double nyq = 0.5 / dt;
    if (!(e->amplitude >= 0.0) || !isfinite(e->amplitude))
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim.excitation[%d]: amplitude %g "
                        "must be >= 0 and finite", k, e->amplitude);
    switch (e->kind) {
    case RT_EX_SINE:
        if (!(e->f > 0.0 && e->f < nyq))
            return PZ_ERROR(c, PZ_ERR_INPUT, "sim.excitation[%d]: sine "
                            "frequency %g Hz must be in (0, %g) (Nyquist of "
                            "the simulation step)", k, e->f, nyq);
        return PZ_OK;
    case RT_EX_CHIRP:
        if (!(e->f0 > 0.0 && e->f0 < nyq && e->f1 > 0.0 && e->f1 < nyq))
            return PZ_ERROR(c, PZ_ERR_INPUT, "sim.excitation[%d]: chirp "
                            "frequencies %g..%g Hz must be in (0, %g)", k,
                            e->f0, e->f1, nyq);
        if (!(e->t1 > e->t0))
            return PZ_ERROR(c, PZ_ERR_INPUT, "sim.excitation[%d]: chirp "
                            "window [%g, %g] s is empty", k, e->t0, e->t1);
        return PZ_OK;
    case RT_EX_NOISE: {
        rt_biquad hp, lp;
        double energy = 0.0, h;
        long n, nmax;
        if (!(e->f_hi > 0.0 && e->f_hi < nyq && e->f_lo >= 0.0
              && e->f_lo < e->f_hi))
            return PZ_ERROR(c, PZ_ERR_INPUT, "sim.excitation[%d]: noise band "
                            "[%g, %g] Hz must satisfy 0 <= f_lo < f_hi < %g",
                            k, e->f_lo, e->f_hi, nyq);
        rt_biquad_set(&e->hp, 1, e->f_lo > 0.0 ? e->f_lo : 1.0, dt);
        rt_biquad_set(&e->lp, 0, e->f_hi, dt);
        hp = e->hp;
        lp = e->lp;
        /* impulse-response energy: white unit-variance input gives output
         * variance sum h^2; run for 50 time constants of the lowest edge */
        nmax = (long)(50.0 / ((e->f_lo > 0.0 ? e->f_lo : e->f_hi) * dt));
        if (nmax > 50000000L) nmax = 50000000L;
        for (n = 0; n < nmax; n++) {
            double x = n == 0 ? 1.0 : 0.0;
            if (e->f_lo > 0.0) x = rt_biquad_step(&hp, x);
            h = rt_biquad_step(&lp, x);
            energy += h * h;
        }
        if (!(energy > 0.0))
            return PZ_ERROR(c, PZ_ERR_INPUT, "sim.excitation[%d]: noise band "
                            "[%g, %g] Hz passes nothing at step %g s", k,
                            e->f_lo, e->f_hi, dt);
        e->gain = e->amplitude / sqrt(energy);
        rt_rng_seed(&e->rng, e->seed);
        return PZ_OK;
    }
    default:
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "sim.excitation[%d]: unknown "
                        "kind %d", k, e->kind);
    }
}

double rt_excitation_next(rt_excitation *e, double t)
{
    switch (e->kind) {
    case RT_EX_SINE:
        if (e->t1 > e->t0 && (t < e->t0 || t >= e->t1)) return 0.0;
        return e->amplitude * sin(2.0 * RT_PI * e->f * t + e->phase);
    case RT_EX_CHIRP: {
        double tau, rate;
        if (t < e->t0 || t > e->t1) return 0.0;
        tau = t - e->t0;
        rate = (e->f1 - e->f0) / (e->t1 - e->t0);
        /* phi = 2 pi (f0 tau + rate tau^2 / 2) */
        return e->amplitude
               * sin(2.0 * RT_PI * (e->f0 * tau + 0.5 * rate * tau * tau));
    }
    case RT_EX_NOISE: {
        double v = rt_band_step(e, rt_rng_normal(&e->rng));
        if (e->t1 > e->t0 && (t < e->t0 || t > e->t1)) return 0.0;
        return e->gain * v;
    }
    default:
        return 0.0;
    }
}

/* ---- signal chain ------------------------------------------------------ */

void rt_chain_default(rt_chain *ch)
{
    ch->dac_min = -10.0;
    ch->dac_max = 10.0;
    ch->dac_bits = 16;
    ch->amp_gain = 20.0;
    ch->amp_limit = 200.0;
    ch->cond_gain = 1.0;
    ch->adc_min = -10.0;
    ch->adc_max = 10.0;
    ch->adc_bits = 16;
    ch->noise_rms = 1.0e-3;
}

int rt_chain_check(pz_ctx *c, const rt_chain *ch)
{
    if (!(ch->dac_min < ch->dac_max))
        return PZ_ERROR(c, PZ_ERR_INPUT, "hardware.dac.range [%g, %g]: must "
                        "be increasing", ch->dac_min, ch->dac_max);
    if (!(ch->adc_min < ch->adc_max))
        return PZ_ERROR(c, PZ_ERR_INPUT, "hardware.adc.range [%g, %g]: must "
                        "be increasing", ch->adc_min, ch->adc_max);
    if (!(ch->dac_min <= 0.0 && ch->dac_max >= 0.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "hardware.dac.range [%g, %g]: must "
                        "contain 0 (the safe output)", ch->dac_min,
                        ch->dac_max);
    if (ch->dac_bits < 0 || ch->dac_bits > 32)
        return PZ_ERROR(c, PZ_ERR_INPUT, "hardware.dac.bits = %d: must be in "
                        "[0, 32]", ch->dac_bits);
    if (ch->adc_bits < 0 || ch->adc_bits > 32)
        return PZ_ERROR(c, PZ_ERR_INPUT, "hardware.adc.bits = %d: must be in "
                        "[0, 32]", ch->adc_bits);
    if (!(ch->amp_gain > 0.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "hardware.amplifier.gain = %g: must "
                        "be > 0", ch->amp_gain);
    if (!(ch->amp_limit > 0.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "hardware.amplifier.limit = %g: "
                        "must be > 0", ch->amp_limit);
    if (!(ch->noise_rms >= 0.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "hardware.adc.noise_rms = %g: must "
                        "be >= 0", ch->noise_rms);
    if (!(ch->cond_gain > 0.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "sensor conditioning gain = %g: "
                        "must be > 0", ch->cond_gain);
    return PZ_OK;
}

double rt_quantize(double v, double lo, double hi, int bits, int *clipped)
{
    double lsb, mid, code, cmin, cmax;
    int clip = 0;
    if (v != v) {                      /* NaN passes through (a fault test) */
        if (clipped) *clipped = 0;
        return v;
    }
    if (bits <= 0) {
        if (v < lo) { v = lo; clip = 1; }
        if (v > hi) { v = hi; clip = 1; }
        if (clipped) *clipped = clip;
        return v;
    }
    lsb = (hi - lo) / ldexp(1.0, bits);
    mid = 0.5 * (hi + lo);
    cmin = -ldexp(1.0, bits - 1);
    cmax = ldexp(1.0, bits - 1) - 1.0;
    code = floor((v - mid) / lsb + 0.5);          /* round half up */
    if (code < cmin) { code = cmin; clip = 1; }
    if (code > cmax) { code = cmax; clip = 1; }
    if (clipped) *clipped = clip;
    return mid + code * lsb;
}

void rt_chain_adc_rails(const rt_chain *ch, double *lo, double *hi)
{
    *lo = rt_quantize(-HUGE_VAL, ch->adc_min, ch->adc_max, ch->adc_bits, NULL);
    *hi = rt_quantize(HUGE_VAL, ch->adc_min, ch->adc_max, ch->adc_bits, NULL);
}

void rt_chain_u_limits(const rt_chain *ch, double *lo, double *hi)
{
    double dlo = rt_quantize(-HUGE_VAL, ch->dac_min, ch->dac_max,
                             ch->dac_bits, NULL);
    double dhi = rt_quantize(HUGE_VAL, ch->dac_min, ch->dac_max, ch->dac_bits,
                             NULL);
    *lo = fmax(dlo * ch->amp_gain, -ch->amp_limit);
    *hi = fmin(dhi * ch->amp_gain, ch->amp_limit);
}

double rt_chain_actuate(const rt_chain *ch, double u, int *sat)
{
    int clip = 0;
    double d = rt_quantize(u / ch->amp_gain, ch->dac_min, ch->dac_max,
                           ch->dac_bits, &clip);
    double v = d * ch->amp_gain;
    if (v > ch->amp_limit) { v = ch->amp_limit; clip = 1; }
    if (v < -ch->amp_limit) { v = -ch->amp_limit; clip = 1; }
    if (sat) *sat = clip;
    return v;
}

double rt_chain_sense(const rt_chain *ch, rt_rng *rng, double y)
{
    double v = ch->cond_gain * y;
    if (ch->noise_rms > 0.0) v += ch->noise_rms * rt_rng_normal(rng);
    return rt_quantize(v, ch->adc_min, ch->adc_max, ch->adc_bits, NULL);
}
