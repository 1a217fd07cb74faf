/* stage.c: the 'codegen' stage (codegen/stage.h): keys, reading design/
 * and reduce/, realization, scaling, quantization, emission, manifest.
 * Failure modes: every user-input fault (a key out of range, an asymmetric
 * range, a word length too short) is PZ_ERR_INPUT naming the key and its
 * place in the case file; numerical failures PZ_ERR_NUMERIC.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "codegen/cg.h"
#include "codegen/stage.h"
#include "core/hash.h"
#include "core/stage.h"
#include "core/yaml.h"

#define INF HUGE_VAL
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

const pz_keydef cg_keys[] = {
    {"codegen.numeric", PZ_KEY_STRING, "", "fixed", 0, 0, 0, 0,
     "arithmetic of the generated controller: double, float or fixed"},
    {"codegen.coef_bits", PZ_KEY_INT, "", "32", 16, 32, 0, 0,
     "fixed point: coefficient word length, 16 or 32"},
    {"codegen.state_bits", PZ_KEY_INT, "", "32", 16, 32, 0, 0,
     "fixed point: state and signal word length, 16 or 32"},
    {"codegen.prefix", PZ_KEY_STRING, "", "ctrl", 0, 0, 0, 0,
     "prefix of every generated symbol and of the folder codegen/<prefix>/"},
    {"codegen.vectors", PZ_KEY_INT, "", "1000", 10, 100000, 0, 0,
     "number of test-vector steps in the emitted folder"},
    {"hardware.dac.range", PZ_KEY_REALS, "V", "[-10, 10]", 0, 0, 0, 0,
     "DAC output range (symmetric)"},
    {"hardware.dac.bits", PZ_KEY_INT, "", "16", 1, 32, 0, 0, "DAC bits"},
    {"hardware.amplifier.gain", PZ_KEY_REAL, "V/V", "20", 0, INF, 1, 0,
     "patch volts per DAC volt"},
    {"hardware.amplifier.limit", PZ_KEY_REAL, "V", "200", 0, INF, 1, 0,
     "patch voltage limit"},
    {"hardware.sensor_conditioning.gain", PZ_KEY_REAL, "V/V", "1", 0,
     INF, 1, 0, "ADC volts per sensor volt (already in reduce's C)"},
    {"hardware.adc.range", PZ_KEY_REALS, "V", "[-10, 10]", 0, 0, 0, 0,
     "ADC input range (symmetric)"},
    {"hardware.adc.bits", PZ_KEY_INT, "", "16", 1, 32, 0, 0, "ADC bits"},
    {"hardware.adc.noise_rms", PZ_KEY_REAL, "V", "1.0e-3", 0, INF, 0, 0,
     "ADC input noise, RMS"},
    {"hardware.disturbance.amplitude_max", PZ_KEY_REAL, "N", "1", 0, INF,
     0, 0, "disturbance bound per channel (codegen scaling)"},
};
const int cg_nkeys = (int)(sizeof(cg_keys) / sizeof(cg_keys[0]));

static const char *const cg_sections[] = {"codegen", "hardware", NULL};
static const char *const cg_upstream[] = {"design", "reduce", NULL};

/* The full scale of a symmetric range [-fs, fs]. */
static int read_range(pz_ctx *c, const pz_case *cs, const char *path,
                      double *fs)
{
    double *v = NULL;
    int n = 0, st;
    char where[256];
    if ((st = pz_case_reals(c, cs, path, &v, &n)))
        return st;
    pz_case_where(cs, path, where, sizeof where);
    if (n != 2 || !(v[1] > 0.0) || v[0] != -v[1]) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s must be a symmetric range "
                      "[-a, a] with a > 0 (the generated code scales by one "
                      "full scale)", where, path);
    } else
        *fs = v[1];
    pz_free(c, v);
    return st;
}

static int read_bits(pz_ctx *c, const pz_case *cs, const char *path, int *b)
{
    long v = 0;
    char where[256];
    int st = pz_case_int(c, cs, path, &v);
    if (st)
        return st;
    if (v != 16 && v != 32) {
        pz_case_where(cs, path, where, sizeof where);
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s = %ld: must be 16 or 32",
                        where, path, v);
    }
    *b = (int)v;
    return PZ_OK;
}

/* Hash of what the generated folder depends on: the two sections and the
 * upstream manifests (not the build id: the bytes stay the same across
 * rebuilds of piezoshell). */
static int inputs_hash(pz_ctx *c, const pz_case *cs, const char *outdir,
                       char hex[PZ_HASH_HEX])
{
    char *buf = NULL, *p = NULL, *t = NULL;
    size_t len = 0;
    uint64_t h[4] = {0, 0, 0, 0}, hb;
    const char *sec[2] = {"codegen", "hardware"}, *up[2] = {"design", "reduce"};
    int k, st = PZ_OK;
    for (k = 0; k < 2 && !st; k++) {
        const pz_ynode *n = pz_case_node(cs, sec[k]);
        if (n) {
            st = pz_yaml_canonical(c, n, &t, &len);
            if (!st)
                h[k] = pz_hash_bytes(t, len);
            pz_free(c, t);
            t = NULL;
        }
    }
    for (k = 0; k < 2 && !st; k++) {
        if (!(p = pz_asprintf(c, "%s/%s/manifest.yaml", outdir, up[k])))
            return PZ_ERR_NOMEM;
        st = pz_hash_file(c, p, &h[2 + k], &hb);
        pz_free(c, p);
    }
    (void)buf;
    if (!st)
        pz_hash_hex(pz_hash_bytes(h, sizeof h), hex);
    return st;
}

static int cg_stage_run(pz_ctx *c, const pz_case *cs, const char *outdir,
                        pz_stage_writer *w)
{
    pz_stage_in *din = NULL, *rin = NULL;
    cg_inputs *in = NULL;
    cg_real *r = NULL;
    cg_scale *s = NULL;
    cg_impl *im = NULL;
    cg_hw hw;
    cg_emit_info info;
    const char *numname = NULL, *prefix = NULL;
    char hex[PZ_HASH_HEX], where[256], key[128];
    pz_ynode *man, *blocks = NULL;
    double err = 0.0;
    long nvec = 1000, bits = 16;
    int st, numeric, cb = 32, sb = 32, k, i;

    memset(&hw, 0, sizeof hw);
#define TRY(x) do { if ((st = (x)) != PZ_OK) goto done; } while (0)
    TRY(pz_case_string(c, cs, "codegen.numeric", &numname));
    if (!strcmp(numname, "double"))
        numeric = CG_NUM_DOUBLE;
    else if (!strcmp(numname, "float"))
        numeric = CG_NUM_FLOAT;
    else if (!strcmp(numname, "fixed"))
        numeric = CG_NUM_FIXED;
    else {
        pz_case_where(cs, "codegen.numeric", where, sizeof where);
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: codegen.numeric = '%s': must be "
                      "double, float or fixed", where, numname);
        goto done;
    }
    TRY(read_bits(c, cs, "codegen.coef_bits", &cb));
    TRY(read_bits(c, cs, "codegen.state_bits", &sb));
    TRY(pz_case_string(c, cs, "codegen.prefix", &prefix));
    TRY(pz_case_int(c, cs, "codegen.vectors", &nvec));
    TRY(read_range(c, cs, "hardware.dac.range", &hw.u_fs));
    TRY(read_range(c, cs, "hardware.adc.range", &hw.y_fs));
    TRY(pz_case_int(c, cs, "hardware.dac.bits", &bits));
    hw.dac_bits = (int)bits;
    TRY(pz_case_int(c, cs, "hardware.adc.bits", &bits));
    hw.adc_bits = (int)bits;
    TRY(pz_case_real(c, cs, "hardware.amplifier.gain", &hw.amp_gain));
    TRY(pz_case_real(c, cs, "hardware.amplifier.limit", &hw.amp_limit));
    TRY(pz_case_real(c, cs, "hardware.adc.noise_rms", &hw.noise_rms));
    TRY(pz_case_real(c, cs, "hardware.disturbance.amplitude_max", &hw.w_max));

    TRY(pz_stage_open(c, outdir, "design", &din));
    TRY(pz_stage_open(c, outdir, "reduce", &rin));
    TRY(cg_inputs_load(c, din->dir, rin->dir, &in));
    TRY(inputs_hash(c, cs, outdir, hex));

    /* the first realization (largest blocks split) that agrees to 1e-9;
     * else the best of three thresholds (clusters grow as it falls) */
    {
        const double lims[3] = {CG_CLUSTER_XMAX, 1e2, 1e1};
        double best = HUGE_VAL;
        int li;
        for (li = 0; li < 3; li++) {
            cg_real *rt = NULL;
            double e = HUGE_VAL;
            TRY(cg_realize_ex(c, &in->d, lims[li], &rt));
            st = cg_real_check(c, &in->d, rt, 400, &e);
            if (st) {
                cg_real_free(c, &rt);
                goto done;
            }
            if (e < best) {
                cg_real_free(c, &r);
                r = rt;
                best = e;
            } else
                cg_real_free(c, &rt);
            if (best < 1e-9)
                break;
        }
        err = best;
    }
    if (!(err < 1e-8)) {
        st = PZ_ERROR(c, PZ_ERR_NUMERIC, "the block-diagonal realization "
                      "differs from design/ (Ac, Bc, Cc, Dc, Bcu) by %.3g "
                      "relative on the frequency grid", err);
        goto done;
    }
    TRY(cg_scale_compute(c, r, &in->p, &hw, &s));
    if (numeric == CG_NUM_FIXED && s->headroom > 2.0) {
        /* x4 headroom (the output can clamp on the worst-case input) only
         * where the word length carries it: when the rounding bound with
         * it exceeds the ADC noise, x2 (the bound decides with that) */
        cg_impl *t = NULL;
        int l, over = 0;
        if (cg_impl_build_ex(c, r, s, &in->p, &hw, numeric, cb, sb, 1, &t)
            == PZ_OK) {
            for (l = 0; l < t->ny; l++)
                over = over || t->yround[l] > t->noise_floor;
        } else
            over = 1;
        cg_impl_free(c, &t);
        if (over)
            cg_scale_rescale(r, s, 2.0);
    }
    st = cg_impl_build(c, r, s, &in->p, &hw, numeric, cb, sb, &im);
    if (st == PZ_ERR_INPUT) {
        /* name the place of the key in the case file */
        char msg[PZ_MSG_LEN];
        const char *kp = strstr(c->msg, "codegen.state_bits") ? "codegen.state_bits"
                                                              : "codegen.coef_bits";
        snprintf(msg, sizeof msg, "%s", c->msg);
        pz_case_where(cs, kp, where, sizeof where);
        pz_ctx_clear(c);
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s", where, msg);
        goto done;
    }
    if (st)
        goto done;

    memset(&info, 0, sizeof info);
    info.prefix = prefix;
    info.casename = cs->name;
    info.input_hash = hex;
    info.ynames = (const char *const *)in->ynames;
    info.unames = (const char *const *)in->unames;
    info.T = in->d.T;
    info.nvec = (int)nvec;
    TRY(cg_emit(c, im, r, s, &in->p, &hw, &info, pz_stage_dir(w)));

    man = pz_stage_manifest(w);
    TRY(pz_ymap_set_str(c, man, "data.prefix", prefix));
    TRY(pz_ymap_set_str(c, man, "data.numeric", numname));
    if (numeric == CG_NUM_FIXED) {
        TRY(pz_ymap_set_int(c, man, "data.coef_bits", cb));
        TRY(pz_ymap_set_int(c, man, "data.state_bits", sb));
        TRY(pz_ymap_set_real(c, man, "data.accumulator_bound_log2",
                             log2(im->acc_bound)));
        TRY(pz_ymap_set_reals(c, man, "data.rounding_rms_at_y", im->ynoise,
                              r->ny));
        TRY(pz_ymap_set_reals(c, man, "data.rounding_worst_at_y", im->yround,
                              r->ny));
    }
    TRY(pz_ymap_set_real(c, man, "data.T", in->d.T));
    TRY(pz_ymap_set_int(c, man, "data.ny", r->ny));
    TRY(pz_ymap_set_int(c, man, "data.nu", r->nu));
    TRY(pz_ymap_set_int(c, man, "data.nx", r->nz));
    TRY(pz_ymap_set_real(c, man, "data.y_fullscale", hw.y_fs));
    TRY(pz_ymap_set_real(c, man, "data.u_fullscale", hw.u_fs));
    TRY(pz_ymap_set_real(c, man, "data.u_limit_fraction", im->ulim));
    TRY(pz_ymap_set_real(c, man, "data.headroom", s->headroom));
    TRY(pz_ymap_set_real(c, man, "data.equivalence_error", err));
    TRY(pz_ymap_set_real(c, man, "data.realization_cond", r->cond_P));
    TRY(pz_ymap_set_real(c, man, "data.closed_loop.spectral_radius", im->rho_d));
    TRY(pz_ymap_set_real(c, man, "data.closed_loop.spectral_radius_quantized",
                         im->rho_q));
    TRY(pz_ymap_set_reals(c, man, "data.bounds.y", s->ybound, r->ny));
    TRY(pz_ymap_set_reals(c, man, "data.bounds.u", s->ubound, r->nu));
    TRY(pz_ymap_set_real(c, man, "data.bounds.noise_peak", s->v_peak));
    blocks = pz_ynode_new_seq(c);
    if (!blocks) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    for (k = 0; k < r->nblk; k++) {
        pz_ynode *b = pz_ynode_new_map(c);
        double bd = 0.0;
        int i0 = r->bstart[k];
        if (!b) {
            st = PZ_ERR_NOMEM;
            goto done;
        }
        for (i = i0; i < r->bstart[k + 1]; i++)
            bd = fmax(bd, s->bound[i]);
        st = pz_ymap_set_str(c, b, "kind", r->bkind[k] == CG_BLK_REAL ? "real"
                             : r->bkind[k] == CG_BLK_PAIR ? "pair"
                             : r->bkind[k] == CG_BLK_CLUSTER ? "cluster"
                             : "resonator");
        if (!st)
            st = pz_ymap_set_int(c, b, "states", r->bstart[k + 1] - i0);
        if (!st)
            st = pz_ymap_set_int(c, b, "state", i0);
        if (!st)
            st = pz_ymap_set_int(c, b, "scale_log2", (long)lround(log2(s->S[i0])));
        if (!st)
            st = pz_ymap_set_real(c, b, "bound", bd);
        if (!st && r->bkind[k] == CG_BLK_RESONATOR) {
            st = pz_ymap_set_real(c, b, "freq_hz", r->theta[k] / (2 * M_PI * in->d.T));
            if (!st)
                st = pz_ymap_set_real(c, b, "freq_hz_quantized",
                                      im->theta_q[k] / (2 * M_PI * in->d.T));
        } else if (!st)
            st = pz_ymap_set_int(c, b, "unstable", r->bunstable[k]);
        if (!st)
            st = pz_yseq_push(c, blocks, b);
        else
            pz_ynode_free(c, b);
        if (st)
            goto done;
    }
    snprintf(key, sizeof key, "data.blocks");
    TRY(pz_ymap_set_at(c, man, key, blocks));
    blocks = NULL;
    st = PZ_OK;
#undef TRY
done:
    if (blocks)
        pz_ynode_free(c, blocks);
    cg_impl_free(c, &im);
    cg_scale_free(c, &s);
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
    pz_stage_in_free(c, &din);
    pz_stage_in_free(c, &rin);
    return st;
}

const pz_stage_def cg_stage = {
    "codegen",
    "C controller (double, float or fixed point) from the design",
    "Reads OUTDIR/design/ and OUTDIR/reduce/ and the case's codegen and\n"
    "hardware sections; writes OUTDIR/codegen/<prefix>/: a self-contained\n"
    "C99 folder (header, step, tables, example main, test vectors,\n"
    "CMakeLists.txt, Makefile, README.md).  Realization: real block-\n"
    "diagonal form, delta form, magic-circle internal-model resonators;\n"
    "scaling from closed-loop worst-case bounds.  Keys: codegen.numeric\n"
    "(double|float|fixed), coef_bits, state_bits (16|32), prefix, vectors;\n"
    "hardware.dac/amplifier/adc/disturbance.  A word length too short for\n"
    "the design is refused (exit 2).  See docs/codegen.md.",
    1,
    cg_sections,
    cg_upstream,
    cg_keys,
    (int)(sizeof(cg_keys) / sizeof(cg_keys[0])),
    NULL,
    cg_stage_run,
};
