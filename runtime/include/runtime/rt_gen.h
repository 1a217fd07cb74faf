/* rt_gen.h: run the generated controller itself -- compile an emitted
 * codegen/<prefix>/ folder with the system C compiler into a shared
 * object, load it with dlopen, and drive it through the loop's rt_ctrl
 * interface.
 *
 * What is compiled: <prefix>.c, <prefix>_data.c and <prefix>_vectors.c of
 * the emitted folder, unchanged, plus a small shim (source embedded in
 * rt_gen.c) that includes <prefix>.h, so that it knows the state struct
 * and the signal type, and exports fixed-name entry points:
 *   rt_shim_state_size, _ny, _nu, _y_fs, _u_fs, _fixed, _one, _nvec,
 *   rt_shim_init/_reset/_output/_update/_status  (call <prefix>_init ...)
 *   rt_shim_vec(k, y, uapp, u)                    (the emitted vectors)
 * The shim converts between double fractions of full scale and the
 * generated signal type (float: a cast; fixed: round half up and clamp,
 * the README's round(V / FS * ONE)) and nothing else: the arithmetic is the
 * generated code's.  dlsym also checks that <prefix>_output, _update,
 * _reset and _status are defined in the object.
 *
 * Units at the rt_ctrl boundary (the loop's): y volts at the ADC input,
 * u patch volts.  y fraction = y / Y_FS; u patch V = u fraction * U_FS *
 * amp_gain (the generated code works in DAC units, 1/amp_gain folded in);
 * the applied patch volts are converted back the same way for _update.
 *
 * Compiler: $CC if set, else "cc"; flags -std=c99 -O2 -fPIC -shared.  The
 * build folder is a fresh mkdtemp folder under $TMPDIR (or /tmp), removed
 * by rt_gen_free.
 */
#ifndef RT_GEN_H
#define RT_GEN_H

#include <stddef.h>
#include <stdint.h>

#include "core/ctx.h"
#include "runtime/rt_loop.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct rt_gen rt_gen;

/* Compile srcdir (the emitted codegen/<prefix>/ folder) and load it.
 * amp_gain: patch V per DAC V (hardware.amplifier.gain).  PZ_ERR_INPUT
 * when a file of the folder is missing ("<dir>/<prefix>.h: missing") or
 * the compiler fails (its first error line in the message), PZ_ERR_IO when
 * the compiler cannot be run, PZ_ERR_NOMEM.  Allocates *g. */
int rt_gen_load(pz_ctx *c, const char *srcdir, const char *prefix,
                double amp_gain, rt_gen **g);
void rt_gen_free(pz_ctx *c, rt_gen **g);

/* Sizes and scaling of the loaded controller. */
int rt_gen_ny(const rt_gen *g);
int rt_gen_nu(const rt_gen *g);
int rt_gen_nx_bytes(const rt_gen *g);    /* sizeof(<prefix>_state)         */
double rt_gen_y_fs(const rt_gen *g);     /* ADC full scale (V)              */
double rt_gen_u_fs(const rt_gen *g);     /* DAC full scale (V)              */
int rt_gen_fixed(const rt_gen *g);       /* 1: integer signal type          */

/* The loop adapter (volts in, patch volts out; see the top). */
void rt_gen_ops(rt_gen *g, rt_ctrl *ops);

/* The emitted test vectors, as fractions of full scale: step k of
 * rt_gen_nvec: y (ny), u_app (nu), and the expected u (nu). */
long rt_gen_nvec(const rt_gen *g);
void rt_gen_vec(const rt_gen *g, long k, double *y, double *uapp, double *u);
/* The generated step on fractions of full scale (what the adapter calls
 * after its unit conversion). */
void rt_gen_reset(rt_gen *g);
void rt_gen_output_frac(rt_gen *g, const double *y, double *u);
void rt_gen_update_frac(rt_gen *g, const double *y, const double *uapp);
uint32_t rt_gen_status(const rt_gen *g);

#ifdef __cplusplus
}
#endif
#endif /* RT_GEN_H */
