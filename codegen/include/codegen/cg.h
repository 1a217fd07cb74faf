/* cg.h: the codegen module -- from the design's controller (Ac, Bc, Cc, Dc,
 * Bcu) to a self-contained C folder in double, float or fixed point.
 *
 * Method (docs/codegen.md, ../shared/FIXEDPOINT.md):
 *   1. cg_realize: real block-diagonal (modal) form of the controller,
 *      s = P z, with 1x1 and normal 2x2 blocks for the estimator part (real
 *      Schur form by LAPACKE_dgees, unstable modes ordered first, then
 *      block-diagonalizing Sylvester solves by dtrsyl), and the internal
 *      model (exact rotation blocks of the design, kept exact because Ac's
 *      lower-left block is zero) as magic-circle resonators
 *      x1 <- x1 + e x2, x2 <- x2 - e x1 (new x1), e = 2 sin(theta/2).
 *      cg_real_check compares the transfer functions on a frequency grid.
 *   2. cg_scale_compute: closed-loop worst-case (L1) bounds of every
 *      controller state for the bounded inputs (disturbance amplitude, ADC
 *      noise peak), x2 headroom, one power-of-two scale per block.
 *   3. cg_impl_build: normalized tables (y and u as fractions of the ADC and
 *      DAC full scale, states as fractions of their scale), and for fixed
 *      point the integer coefficients with per-row, per-group exponents
 *      chosen so that no partial sum can overflow the int64 accumulator;
 *      refuses word lengths that a stability or noise bound shows too short.
 *   4. cg_emit: writes the folder codegen/<prefix>/.
 * The controller form (../shared/DESIGN.md, "THE CONTROLLER FORM"):
 *   u[k] = Cc s[k] + Dc y[k],
 *   s[k+1] = Ac s[k] + Bc y[k] + Bcu (u_app[k] - u[k]).
 */
#ifndef CG_H
#define CG_H

#include <stdint.h>

#include "core/ctx.h"
#include "core/dense.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { CG_NUM_DOUBLE = 0, CG_NUM_FLOAT = 1, CG_NUM_FIXED = 2 };

/* Kinds of diagonal blocks of the realization. */
enum {
    CG_BLK_REAL = 0,       /* 1x1 real pole                                 */
    CG_BLK_PAIR = 1,       /* 2x2 normal block [s w; -w s]                  */
    CG_BLK_RESONATOR = 2,  /* 2x2 internal-model magic circle [1 e; -e 1-e^2]
                              (row 2 uses the new x1)                        */
    CG_BLK_CLUSTER = 3     /* a dense block of close eigenvalues (Schur form,
                              up to CG_MAX_BLOCK states)                     */
};
enum { CG_MAX_BLOCK = 8 };
/* Largest |X| of a block-diagonalizing Sylvester solution accepted before
 * the blocks are merged into a cluster. */
#define CG_CLUSTER_XMAX 1.0e3

/* The design's controller (borrowed pointers, not freed by codegen). */
typedef struct cg_design {
    const pz_mat *Ac, *Bc, *Cc, *Dc, *Bcu;  /* nx x nx, nx x ny, nu x nx,
                                               nu x ny, nx x nu            */
    int n_est;            /* estimator states [0, n_est)                   */
    int ntones;           /* internal-model 2x2 rotation blocks; block k is
                             states n_est + 2k, n_est + 2k + 1             */
    const double *theta;  /* ntones angles 2 pi f T (rad), block order     */
    double T;             /* sample time (s)                               */
} cg_design;

/* The discrete plant of the design's channels (borrowed):
 * x[k+1] = Phi x + Gamma u + Eps w, y = C x (eq. 2.2). */
typedef struct cg_plant {
    const pz_mat *Phi, *Gamma, *Eps, *C;   /* np x np, np x nu, np x nw,
                                              ny x np                      */
} cg_plant;

/* The signal chain (case section 'hardware'). */
typedef struct cg_hw {
    double y_fs;          /* ADC full scale (V at the ADC input), > 0      */
    double u_fs;          /* DAC full scale (V at the DAC output), > 0     */
    double amp_gain;      /* patch V per DAC V, > 0                        */
    double amp_limit;     /* patch V limit, > 0                            */
    double noise_rms;     /* ADC noise (V RMS at the ADC input), >= 0      */
    double w_max;         /* disturbance amplitude bound per channel (N)   */
    int adc_bits, dac_bits;
} cg_hw;

/* The realization z[k+1] = A z + B y + G (u_app - u), u = C z + D y,
 * s = P z (s the design's controller state). */
typedef struct cg_real {
    int nz, ny, nu;
    int nblk;
    int *bstart;          /* nblk first state of each block                */
    int *bkind;           /* nblk CG_BLK_*                                 */
    int *bunstable;       /* nblk 1: |lambda| >= 1 (estimator modes)       */
    double *e;            /* nblk resonator coefficient (0 otherwise)      */
    double *theta;        /* nblk resonator angle (rad; 0 otherwise)       */
    pz_mat *A, *B, *G, *C, *D;
    pz_mat *Bsat;         /* nz x ny: B while the output saturates, with the
                             internal model held (conditional integration):
                             P^-1 [Bc_estimator; 0]                        */
    pz_mat *P;            /* nz x nz                                       */
    double offblock;      /* max |P^-1 Ac P| outside the blocks, relative  */
    double cond_P;        /* ||P||_1 ||P^-1||_1                            */
} cg_real;

/* Realize the design's controller (see the top of the file).  Checks the
 * structure (sizes, Ac lower-left block zero, the internal-model blocks are
 * the rotations of theta, Bcu has zero internal-model rows): PZ_ERR_INPUT
 * naming the item.  PZ_ERR_NUMERIC when the Schur form fails or an
 * estimator pole coincides with a tone (Sylvester solve perturbed).
 * Allocates *r (cg_real_free). */
int cg_realize(pz_ctx *c, const cg_design *d, cg_real **r);
/* As cg_realize with the cluster threshold xmax (CG_CLUSTER_XMAX for
 * cg_realize): a smaller xmax merges more, larger, better conditioned
 * blocks. */
int cg_realize_ex(pz_ctx *c, const cg_design *d, double xmax, cg_real **r);
/* Realize an already block-diagonal controller without LAPACK: A is given
 * by its blocks (kinds, starts), P = I.  For golden files and tests. */
int cg_real_from_blocks(pz_ctx *c, int nblk, const int *kind,
                        const double *blkA, const double *theta,
                        const pz_mat *B, const pz_mat *G, const pz_mat *C,
                        const pz_mat *D, cg_real **r);
void cg_real_free(pz_ctx *c, cg_real **r);

/* Largest relative difference ||H_d(z) - H_r(z)||_F / ||H_d(z)||_F over
 * nfreq points z = exp(i w), w in (0, pi) log-spaced, of the transfer
 * functions from [y, u_app - u] to u of the design and of the realization
 * (points within 1e-6 rad of a tone are skipped), and of the held form:
 * (Ac, [Bc_estimator; 0]) against (A, Bsat). */
int cg_real_check(pz_ctx *c, const cg_design *d, const cg_real *r,
                  int nfreq, double *err);

/* State scaling from closed-loop worst-case bounds. */
typedef struct cg_scale {
    int nz, ny, nu;
    double *bound;        /* nz L1 bound of |z_i| (no headroom)            */
    double *S;            /* nz power-of-two scale (>= headroom x bound),
                             per block                                     */
    double headroom;      /* 2, or 4 when some ubound exceeds the actuator's
                             range min(amp_limit, amp_gain u_fs): the output
                             then clamps on the worst-case input and the
                             states can exceed their linear bounds        */
    double *ybound;       /* ny L1 bound of |y| (V)                        */
    double *ubound;       /* nu L1 bound of |u| (patch V)                  */
    double rho;           /* closed-loop spectral radius                   */
    long steps;           /* impulse-response steps summed                 */
    double v_peak;        /* the noise peak used: 4 noise_rms + LSB/2      */
} cg_scale;

/* Closed-loop L1 bounds of z, y and u for |w_j| <= w_max and
 * |v_l| <= v_peak (sensor noise), plant and realization unsaturated; S_i
 * the smallest power of two >= headroom x bound, one per block (the
 * largest of its states).  PZ_ERR_NUMERIC when the closed loop is not stable. */
int cg_scale_compute(pz_ctx *c, const cg_real *r, const cg_plant *p,
                     const cg_hw *hw, cg_scale **s);
/* Recompute the scales of s for another headroom h (>= 1): S_i the
 * smallest power of two >= h x the largest bound of its block.  No
 * allocation. */
void cg_scale_rescale(const cg_real *r, cg_scale *s, double headroom);
void cg_scale_free(pz_ctx *c, cg_scale **s);

/* The implementation: normalized tables (and integers for fixed point).
 * Row i of the state update (block order, state by state):
 *   z_i += a_i . zsrc + b_i . y + g_i . du,  du = u_app - u_lin
 * zsrc the old states of the block, except row 2 of a resonator, which
 * uses the new z_1.  While the output saturates (|du_m| > 1/256 of full
 * scale for some m) b is replaced by bs: the internal model is held (it
 * keeps rotating, its input is suspended: conditional integration) and the
 * estimator runs on as before.  u_lin = c . z + d . y,  u = clamp(u_lin, +-ulim).
 * All signals as fractions: y of y_fs, u of u_fs, z_i of S_i. */
typedef struct cg_impl {
    int numeric, coef_bits, state_bits;
    int nz, ny, nu, nblk;
    int *bstart, *bkind, *bunstable;   /* copies of the realization's     */
    double *S;                          /* nz scales                        */
    int amax;             /* largest block size (>= 2)                    */
    double *a;            /* nz x amax row-major: coefficients on the
                             block's states (first, second, ...)          */
    double *b, *g;        /* nz x ny, nz x nu row-major                    */
    double *bs;           /* nz x ny: b while saturated (internal model held) */
    double *cm, *dm;      /* nu x nz, nu x ny row-major                    */
    double ulim;          /* output clamp (fraction of u_fs)               */
    /* fixed point: q = round(coef * 2^f) */
    int64_t *qa, *qb, *qg, *qc, *qd;   /* same shapes                      */
    int64_t *qs;          /* nz x ny, quantized bs                          */
    int *fa, *fb, *fg;    /* nz group exponents                            */
    int *fs;              /* nz exponent of the bs group                    */
    int *F;               /* nz row exponent (max of the groups)           */
    int *fc, *fd, *Fu;    /* nu                                            */
    int64_t xmax;         /* 2^(state_bits-1) - 1                          */
    int esplit;           /* resonator e = E 2^-fa stored as e_hi 2^esplit
                             + e_lo, 0 <= e_lo < 2^esplit (15 for 16-bit
                             coefficients, 0 for 32: e_hi = E, e_lo = 0)   */
    int64_t ulimq;        /* round(ulim * xmax)                            */
    double acc_bound;     /* largest bound of a partial sum (<= 2^62.5)    */
    /* checks */
    double rho_q;         /* closed-loop spectral radius, quantized        */
    double rho_d;         /* closed-loop spectral radius, exact tables     */
    double *ynoise;       /* ny RMS at y (V) from the fixed-point rounding */
    double *yround;       /* ny worst case (L1) at y (V) of the rounding:
                             sum_i (LSB_i / 2) sum_k |y response|        */
    double noise_floor;   /* the threshold: max(noise_rms, ADC LSB/sqrt 12) */
    double *theta_q;      /* nblk resonator angle after quantization       */
} cg_impl;

/* Build the implementation for numeric (CG_NUM_*), coef_bits and
 * state_bits (16 or 32; fixed point only).  Refuses with PZ_ERR_INPUT
 * naming codegen.coef_bits or codegen.state_bits when the quantized closed
 * loop (plant p) loses stability margin (1 - rho_q < (1 - rho_d) / 2) or
 * when the worst-case (L1) error that the fixed-point rounding (half an LSB
 * per state update and per output) can cause at a sensor exceeds the ADC
 * noise (max of hw->noise_rms and the ADC quantization noise): then the
 * fixed-point controller cannot stay within a few dB of the double one. */
int cg_impl_build(pz_ctx *c, const cg_real *r, const cg_scale *s,
                  const cg_plant *p, const cg_hw *hw, int numeric,
                  int coef_bits, int state_bits, cg_impl **im);
/* As cg_impl_build; force = 1 computes the checks but refuses nothing (the
 * tests use it to show that a refused word length does fail in closed
 * loop). */
int cg_impl_build_ex(pz_ctx *c, const cg_real *r, const cg_scale *s,
                     const cg_plant *p, const cg_hw *hw, int numeric,
                     int coef_bits, int state_bits, int force, cg_impl **im);
void cg_impl_free(pz_ctx *c, cg_impl **im);

/* ---- host emulation of the generated arithmetic ---------------------- */

/* Status bits of the generated code (same values as <PREFIX>_ST_*). */
enum {
    CG_ST_SAT_U = 1u,      /* last output clamped                          */
    CG_ST_SAT_U_ANY = 2u,  /* sticky: an output was clamped                */
    CG_ST_SAT_X = 4u,      /* sticky: a state store saturated              */
    CG_ST_SAT_DU = 8u,     /* sticky: u_app - u clipped to +-2 full scale  */
    CG_ST_FAULT = 16u,     /* sticky: non-finite input (float/double)      */
    CG_ST_HOLD = 32u       /* the last update held the internal model      */
};

typedef struct cg_emu {
    const cg_impl *im;
    double *x;            /* real variants: states (fractions)             */
    double *ulin;
    int64_t *xq;          /* fixed: integer states                         */
    int64_t *ulinq;
    unsigned status;
    double max_partial;   /* fixed: largest |partial sum| seen (checked)  */
} cg_emu;

int cg_emu_new(pz_ctx *c, const cg_impl *im, cg_emu **e);
void cg_emu_free(pz_ctx *c, cg_emu **e);
void cg_emu_reset(cg_emu *e);
/* Real variants (double arithmetic): y, u fractions of full scale. */
void cg_emu_output(cg_emu *e, const double *y, double *u);
void cg_emu_update(cg_emu *e, const double *y, const double *u_app);
/* Fixed variant: y, u in Q(state_bits-1). Return PZ_ERR_INTERNAL if a
 * partial sum ever leaves int64 (cannot happen by construction). */
int cg_emu_output_q(cg_emu *e, const int64_t *y, int64_t *u);
int cg_emu_update_q(cg_emu *e, const int64_t *y, const int64_t *u_app);

/* ---- emission --------------------------------------------------------- */

typedef struct cg_emit_info {
    const char *prefix;       /* C identifier, lower case                  */
    const char *casename;     /* for the README and header comment          */
    const char *input_hash;   /* 16 hex: hash of the inputs                 */
    const char *const *ynames;  /* ny "S2L [V]" or NULL                     */
    const char *const *unames;  /* nu                                       */
    double T;                 /* sample time (s)                            */
    int nvec;                 /* test-vector steps (0: 1000)                */
} cg_emit_info;

/* Write the folder dir/<prefix>/ (dir must exist): <prefix>.h,
 * <prefix>.c, <prefix>_data.c, <prefix>_internal.h, <prefix>_vectors.c,
 * main.c, CMakeLists.txt, Makefile, README.md, <prefix>_model.txt (the
 * tables, for independent models).  The test vectors come from a closed
 * loop of the emulator with the plant p (may be NULL: open-loop random
 * inputs).  Deterministic bytes.  PZ_ERR_IO naming the path. */
int cg_emit(pz_ctx *c, const cg_impl *im, const cg_real *r,
            const cg_scale *s, const cg_plant *p, const cg_hw *hw,
            const cg_emit_info *info, const char *dir);

/* ---- reading the upstream folders ----------------------------------- */

/* Everything codegen reads from design/ and reduce/. */
typedef struct cg_inputs {
    pz_mat *Ac, *Bc, *Cc, *Dc, *Bcu;  /* design/ (.mtx)                     */
    pz_mat *Phi, *Gamma, *Eps;        /* design/ (eq. 2.2)                  */
    pz_mat *C;                        /* reduce/C.mtx, the design's sensors */
    double *theta;                    /* ntones                             */
    double *freq_hz;                  /* ntones                             */
    char **ynames, **unames;          /* "S2L [V]"                          */
    cg_design d;                      /* views of the above                 */
    cg_plant p;
} cg_inputs;

/* Read design_dir (Ac Bc Cc Dc Bcu Phi Gamma Eps .mtx and manifest data:
 * T, partition, tones, sensors, inputs, outputs) and reduce_dir (C.mtx,
 * manifest data.outputs to find the sensor rows).  PZ_ERR_INPUT naming
 * the file and item for anything missing or inconsistent.  Allocates *in
 * (cg_inputs_free). */
int cg_inputs_load(pz_ctx *c, const char *design_dir, const char *reduce_dir,
                   cg_inputs **in);
void cg_inputs_free(pz_ctx *c, cg_inputs **in);

#ifdef __cplusplus
}
#endif
#endif /* CG_H */
