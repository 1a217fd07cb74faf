/* rt_signal.h: shaker excitations, the hardware signal chain and a seeded
 * random number generator, for the host simulator.
 *
 * Excitations (the sum of a list, as the case's sim.excitation):
 *   sine:  a sin(2 pi f t + phase), optionally only in a window [t0, t1)
 *   chirp: a sin(phi(t)), linear sweep f0 -> f1 over [t0, t1]
 *          (phi' = 2 pi f(t)), zero outside the window;
 *   noise: Gaussian white noise at the sub-step rate through a band-pass
 *          (a 2nd-order Butterworth high-pass at f_lo and low-pass at f_hi,
 *          bilinear transform with pre-warping, RBJ cookbook biquads),
 *          scaled so that its RMS is a (the filter's impulse-response
 *          energy is computed at set-up).  Seeded: the same seed gives the
 *          same sequence.
 * Signal chain (case section 'hardware'):
 *   actuator: patch volts u -> DAC volts u / amp_gain, clipped to the DAC
 *             range, quantized to dac_bits (mid-tread, LSB = range / 2^bits)
 *             -> amplifier: times amp_gain, clipped to +-amp_limit;
 *   sensor:   ADC-input volts y (reduce's C already includes the sensor
 *             conditioning, see docs/sim.md) times cond_gain (1 unless a
 *             gain error is simulated) plus Gaussian noise of noise_rms,
 *             clipped to the ADC range, quantized to adc_bits.
 */
#ifndef RT_SIGNAL_H
#define RT_SIGNAL_H

#include <stdint.h>

#include "core/ctx.h"

#ifdef __cplusplus
extern "C" {
#endif

/* xoshiro256** (Blackman and Vigna, 2018), seeded by splitmix64. */
typedef struct rt_rng {
    uint64_t s[4];
    int have_spare;
    double spare;
} rt_rng;
void rt_rng_seed(rt_rng *r, uint64_t seed);
uint64_t rt_rng_next(rt_rng *r);
/* Uniform in [0, 1). */
double rt_rng_uniform(rt_rng *r);
/* Standard normal (Box-Muller, polar form). */
double rt_rng_normal(rt_rng *r);

enum { RT_EX_SINE = 0, RT_EX_CHIRP = 1, RT_EX_NOISE = 2 };

/* Biquad y = b0 x + b1 x1 + b2 x2 - a1 y1 - a2 y2 (direct form I). */
typedef struct rt_biquad {
    double b0, b1, b2, a1, a2;
    double x1, x2, y1, y2;
} rt_biquad;

typedef struct rt_excitation {
    int kind;              /* RT_EX_*                                        */
    int channel;           /* disturbance channel (0-based column of E)     */
    double amplitude;      /* N (sine, chirp: peak; noise: RMS)              */
    double f;              /* sine: Hz                                      */
    double phase;          /* sine: rad                                     */
    double f0, f1;         /* chirp: start and end frequency, Hz             */
    double t0, t1;         /* window (s): chirp: the sweep; sine, noise:
                              on in [t0, t1), t1 <= t0: always           */
    double f_lo, f_hi;     /* noise: band edges (Hz; f_lo 0: low-pass only)  */
    uint64_t seed;         /* noise                                          */
    /* noise state (rt_excitation_prepare) */
    rt_rng rng;
    rt_biquad hp, lp;
    double gain;           /* scale to the wanted RMS                        */
} rt_excitation;

/* Check e and prepare its state for steps of dt seconds.  PZ_ERR_INPUT
 * naming "sim.excitation[k]" (k = index, given) for a frequency not in
 * (0, Nyquist), a negative amplitude, an empty band or window. */
int rt_excitation_prepare(pz_ctx *c, rt_excitation *e, int index, double dt);
/* Value at time t.  Noise must be called once per dt step, in order. */
double rt_excitation_next(rt_excitation *e, double t);

typedef struct rt_chain {
    double dac_min, dac_max;   /* DAC output range (V)                      */
    int dac_bits;              /* 0: no quantization                        */
    double amp_gain;           /* patch V per DAC V, > 0                    */
    double amp_limit;          /* patch V limit, > 0                        */
    double cond_gain;          /* sensor gain factor (1: as modelled)       */
    double adc_min, adc_max;   /* ADC input range (V)                       */
    int adc_bits;              /* 0: no quantization                        */
    double noise_rms;          /* ADC-input noise (V RMS)                   */
} rt_chain;

/* The case file's sketch defaults: DAC +-10 V 16 bits, gain 20, limit 200 V,
 * ADC +-10 V 16 bits, noise 1 mV RMS, cond_gain 1. */
void rt_chain_default(rt_chain *ch);
/* Clip v to [lo, hi] and quantize to a mid-tread grid of 2^bits codes over
 * the range (LSB = (hi - lo) / 2^bits, codes -2^(bits-1) .. 2^(bits-1)-1
 * about the range's middle); bits 0: clip only.  *clipped (may be NULL)
 * gets 1 when v was outside the codes. */
double rt_quantize(double v, double lo, double hi, int bits, int *clipped);
/* Patch volts actually applied for a command u (patch V).  *sat gets 1
 * when the DAC range or the amplifier limit clipped it. */
double rt_chain_actuate(const rt_chain *ch, double u, int *sat);
/* ADC reading (V) for a sensor signal y (V), noise drawn from rng. */
double rt_chain_sense(const rt_chain *ch, rt_rng *rng, double y);
/* The lowest and highest ADC readings (the rails). */
void rt_chain_adc_rails(const rt_chain *ch, double *lo, double *hi);
/* The actuator limits in patch volts (DAC range and amplifier limit). */
void rt_chain_u_limits(const rt_chain *ch, double *lo, double *hi);
/* Check a chain: PZ_ERR_INPUT naming the hardware.* key at fault. */
int rt_chain_check(pz_ctx *c, const rt_chain *ch);

#ifdef __cplusplus
}
#endif
#endif /* RT_SIGNAL_H */
