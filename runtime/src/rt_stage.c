/* rt_stage.c: the 'sim' stage (see runtime/rt_stage.h and docs/sim.md).
 *
 * Reads the case keys (table below), the upstream folders, compiles and
 * loads the emitted controller, runs the simulation, computes the metrics
 * and writes the artifacts.  Every user-input fault is PZ_ERR_INPUT naming
 * the key (with file:line:col) or the upstream file.
 */
#include "runtime/rt_stage.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/mm.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "runtime/rt_gen.h"
#include "runtime/rt_plant.h"
#include "runtime/rt_sim.h"

extern char **environ;

#define RT_PI 3.14159265358979323846
enum { RT_MAX_EXC = 32, RT_MAX_INJ = 32 };

static const pz_keydef rt_sim_keys[] = {
    {"sim.duration", PZ_KEY_REAL, "s", "20", 0, 3600, 1, 0,
     "simulated time"},
    {"sim.control_on", PZ_KEY_REAL, "s", "5", 0, HUGE_VAL, 0, 0,
     "time at which control is switched on (metrics need >= 2 s before and "
     "3 s after)"},
    {"sim.model", PZ_KEY_STRING, "", "truth", 0, 0, 0, 0,
     "plant: 'truth' (reduce/truth/, all modes and static correction) or "
     "'design' (the reduced model the controller was designed on)"},
    {"sim.controller", PZ_KEY_STRING, "", "", 0, 0, 0, 0,
     "prefix of the emitted controller folder codegen/<prefix>/ to run "
     "(empty: the one codegen wrote)"},
    {"sim.perturb", PZ_KEY_REAL, "", "0", -0.49, 0.49, 0, 0,
     "relative change of every plant modal frequency (mismatch), e.g. 0.03"},
    {"sim.substeps", PZ_KEY_INT, "", "1", 1, 1000, 0, 0,
     "plant sub-steps per control period (the shaker signal is held per "
     "sub-step, the actuator per period)"},
    {"sim.seed", PZ_KEY_INT, "", "1", 0, 2147483647.0, 0, 0,
     "seed of the ADC noise (noise excitations: seed + 1000 + index unless "
     "they set their own)"},
    {"sim.stuck_samples", PZ_KEY_INT, "", "200", 0, 1e9, 0, 0,
     "identical consecutive sensor samples that count as a stuck sensor "
     "(0: off)"},
    {"sim.max_dropped", PZ_KEY_INT, "", "2", 0, 1e9, 0, 0,
     "lost sensor samples held in a row before the loop goes safe"},
    {"sim.recover_samples", PZ_KEY_INT, "", "100", 0, 1e9, 0, 0,
     "good samples in a row before the loop leaves the safe state"},
    {"sim.plots", PZ_KEY_BOOL, "", "true", 0, 0, 0, 0,
     "write PNG plots with gnuplot"},
    {"sim.excitation", PZ_KEY_LIST, "", NULL, 0, 0, 0, 0,
     "shaker signals, summed: items {sine: f} | {chirp: [f0, f1]} | "
     "{noise: [f_lo, f_hi]} with amplitude, ..."},
    {"sim.excitation.[]", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0,
     "one excitation"},
    {"sim.excitation.[].sine", PZ_KEY_REAL, "Hz", NULL, 0, HUGE_VAL, 1, 0,
     "sine frequency"},
    {"sim.excitation.[].chirp", PZ_KEY_REALS, "Hz", NULL, 0, HUGE_VAL, 1, 0,
     "linear sweep [f0, f1] over [t0, t1] (default the whole run)"},
    {"sim.excitation.[].noise", PZ_KEY_REALS, "Hz", NULL, 0, HUGE_VAL, 0, 0,
     "band-limited Gaussian noise, band [f_lo, f_hi] (f_lo 0: low-pass)"},
    {"sim.excitation.[].amplitude", PZ_KEY_REAL, "N", "1", 0, HUGE_VAL, 0, 0,
     "peak force (noise: RMS)"},
    {"sim.excitation.[].phase", PZ_KEY_REAL, "rad", "0", 0, 0, 0, 0,
     "sine phase"},
    {"sim.excitation.[].t0", PZ_KEY_REAL, "s", "0", 0, HUGE_VAL, 0, 0,
     "start of the window"},
    {"sim.excitation.[].t1", PZ_KEY_REAL, "s", "0", 0, HUGE_VAL, 0, 0,
     "end of the window (<= t0: to the end)"},
    {"sim.excitation.[].seed", PZ_KEY_INT, "", "-1", -1, 2147483647.0, 0, 0,
     "noise seed (-1: sim.seed + 1000 + index)"},
    {"sim.excitation.[].channel", PZ_KEY_INT, "", "1", 1, 1000, 0, 0,
     "disturbance input (1-based column of E)"},
    {"sim.faults", PZ_KEY_LIST, "", NULL, 0, 0, 0, 0,
     "injected faults: items {kind: nan|stuck|value|drop|overrun, t0, t1, "
     "channel, value}"},
    {"sim.faults.[]", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "one fault"},
    {"sim.faults.[].kind", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1,
     "nan, stuck, value (the sensor reads 'value'), drop (lost samples), "
     "overrun (missed ticks)"},
    {"sim.faults.[].t0", PZ_KEY_REAL, "s", NULL, 0, HUGE_VAL, 0, 1,
     "start"},
    {"sim.faults.[].t1", PZ_KEY_REAL, "s", NULL, 0, HUGE_VAL, 0, 1, "end"},
    {"sim.faults.[].channel", PZ_KEY_INT, "", "0", 0, 1000, 0, 0,
     "controller input (1-based; 0: all)"},
    {"sim.faults.[].value", PZ_KEY_REAL, "V", "0", 0, 0, 0, 0,
     "the reading for kind 'value'"},
    /* the signal chain (section owned by codegen; same defaults) */
    {"hardware.dac.range", PZ_KEY_REALS, "V", "[-10, 10]", 0, 0, 0, 0,
     "DAC output range"},
    {"hardware.dac.bits", PZ_KEY_INT, "", "16", 1, 32, 0, 0, "DAC bits"},
    {"hardware.amplifier.gain", PZ_KEY_REAL, "V/V", "20", 0, HUGE_VAL, 1, 0,
     "patch volts per DAC volt"},
    {"hardware.amplifier.limit", PZ_KEY_REAL, "V", "200", 0, HUGE_VAL, 1, 0,
     "patch voltage limit"},
    {"hardware.sensor_conditioning.gain", PZ_KEY_REAL, "V/V", "1", 0,
     HUGE_VAL, 1, 0, "ADC volts per sensor volt (already in reduce's C)"},
    {"hardware.adc.range", PZ_KEY_REALS, "V", "[-10, 10]", 0, 0, 0, 0,
     "ADC input range"},
    {"hardware.adc.bits", PZ_KEY_INT, "", "16", 1, 32, 0, 0, "ADC bits"},
    {"hardware.adc.noise_rms", PZ_KEY_REAL, "V", "1.0e-3", 0, HUGE_VAL, 0, 0,
     "ADC input noise, RMS"},
    {"hardware.disturbance.amplitude_max", PZ_KEY_REAL, "N", "1", 0, HUGE_VAL,
     0, 0, "disturbance bound (codegen scaling)"},
};

static const char *const rt_sim_sections[] = {"sim", "hardware", NULL};
static const char *const rt_sim_upstream[] = {"codegen", "design", "reduce",
                                              NULL};

/* ---- small helpers ------------------------------------------------------ */

/* Index (0-based, from the key's number: y2 -> 1) of the channel whose
 * name (text before " [") is name in the manifest mapping map, or -1. */
static int rt_channel(const pz_ynode *map, const char *name)
{
    int k;
    size_t n = strlen(name);
    if (map == NULL || map->kind != PZ_Y_MAP) return -1;
    for (k = 0; k < map->n; k++) {
        const char *v = map->vals[k]->str, *key = map->keys[k]->str;
        if (v != NULL && strncmp(v, name, n) == 0
            && (v[n] == '\0' || v[n] == ' ')) {
            const char *d = key;
            while (*d != '\0' && (*d < '0' || *d > '9')) d++;
            return *d ? atoi(d) - 1 : k;
        }
    }
    return -1;
}

/* Text of the k-th value of a manifest mapping ("S2L [V]"), or fallback. */
static const char *rt_name_at(const pz_ynode *map, int k, const char *fb)
{
    int i;
    if (map == NULL || map->kind != PZ_Y_MAP) return fb;
    for (i = 0; i < map->n; i++) {
        const char *d = map->keys[i]->str;
        while (*d != '\0' && (*d < '0' || *d > '9')) d++;
        if (*d && atoi(d) - 1 == k && map->vals[i]->str != NULL)
            return map->vals[i]->str;
    }
    return fb;
}

/* First word of a channel label ("S2L [V]" -> "S2L") into buf. */
static const char *rt_short(const char *label, char *buf, size_t size)
{
    size_t n = strcspn(label, " ");
    if (n >= size) n = size - 1;
    memcpy(buf, label, n);
    buf[n] = '\0';
    return buf;
}

static int rt_get_real(pz_ctx *c, const pz_case *cs, const char *fmt, int k,
                       double *v)
{
    char path[128];
    snprintf(path, sizeof path, fmt, k);
    return pz_case_real(c, cs, path, v);
}

static int rt_get_int(pz_ctx *c, const pz_case *cs, const char *fmt, int k,
                      long *v)
{
    char path[128];
    snprintf(path, sizeof path, fmt, k);
    return pz_case_int(c, cs, path, v);
}

static int rt_has(const pz_case *cs, const char *fmt, int k)
{
    char path[128];
    snprintf(path, sizeof path, fmt, k);
    return pz_case_node(cs, path) != NULL;
}

static int rt_pair(pz_ctx *c, const pz_case *cs, const char *path, double *a,
                   double *b)
{
    double *v = NULL;
    int n = 0, st = pz_case_reals(c, cs, path, &v, &n);
    char where[256];
    if (st != PZ_OK) return st;
    if (n != 2) {
        pz_free(c, v);
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s must have two numbers, has "
                        "%d", pz_case_where(cs, path, where, sizeof where),
                        path, n);
    }
    *a = v[0];
    *b = v[1];
    pz_free(c, v);
    return PZ_OK;
}

/* ---- reading the case ---------------------------------------------------- */

typedef struct rt_job {
    rt_sim_cfg cfg;
    rt_excitation exc[RT_MAX_EXC];
    rt_inject inj[RT_MAX_INJ];
    double perturb;
    long substeps;
    const char *model, *prefix;
    int plots;
} rt_job;

static int rt_read_chain(pz_ctx *c, const pz_case *cs, rt_chain *ch)
{
    long bits;
    int st;
    rt_chain_default(ch);
    if ((st = rt_pair(c, cs, "hardware.dac.range", &ch->dac_min,
                      &ch->dac_max)) != PZ_OK)
        return st;
    if ((st = pz_case_int(c, cs, "hardware.dac.bits", &bits)) != PZ_OK)
        return st;
    ch->dac_bits = (int)bits;
    if ((st = pz_case_real(c, cs, "hardware.amplifier.gain", &ch->amp_gain)))
        return st;
    if ((st = pz_case_real(c, cs, "hardware.amplifier.limit",
                           &ch->amp_limit)))
        return st;
    if ((st = rt_pair(c, cs, "hardware.adc.range", &ch->adc_min,
                      &ch->adc_max)) != PZ_OK)
        return st;
    if ((st = pz_case_int(c, cs, "hardware.adc.bits", &bits)) != PZ_OK)
        return st;
    ch->adc_bits = (int)bits;
    if ((st = pz_case_real(c, cs, "hardware.adc.noise_rms", &ch->noise_rms)))
        return st;
    /* reduce's C already gives ADC-input volts after the conditioning
     * (design issue: y is the sensor signal after
     * hardware.sensor_conditioning), so the chain applies no gain again */
    ch->cond_gain = 1.0;
    return rt_chain_check(c, ch);
}

static int rt_read_excitation(pz_ctx *c, const pz_case *cs, rt_job *job)
{
    const pz_ynode *list = pz_case_node(cs, "sim.excitation");
    char where[256];
    int k, st;
    long seed = 0;
    if ((st = pz_case_int(c, cs, "sim.seed", &seed)) != PZ_OK) return st;
    job->cfg.nexc = 0;
    if (list == NULL) return PZ_OK;
    if (list->n > RT_MAX_EXC)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: sim.excitation has %d items, at "
                        "most %d are taken", pz_case_where(cs, "sim.excitation",
                                                           where, sizeof where),
                        list->n, RT_MAX_EXC);
    for (k = 0; k < list->n; k++) {
        rt_excitation *e = &job->exc[k];
        char path[128];
        int kinds = rt_has(cs, "sim.excitation.%d.sine", k)
                    + rt_has(cs, "sim.excitation.%d.chirp", k)
                    + rt_has(cs, "sim.excitation.%d.noise", k);
        long ch = 1, s = -1;
        memset(e, 0, sizeof *e);
        snprintf(path, sizeof path, "sim.excitation.%d", k);
        if (kinds != 1)
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: sim.excitation item %d needs "
                            "exactly one of sine, chirp, noise (has %d)",
                            pz_case_where(cs, path, where, sizeof where),
                            k + 1, kinds);
        if ((st = rt_get_real(c, cs, "sim.excitation.%d.amplitude", k,
                              &e->amplitude)) ||
            (st = rt_get_real(c, cs, "sim.excitation.%d.t0", k, &e->t0)) ||
            (st = rt_get_real(c, cs, "sim.excitation.%d.t1", k, &e->t1)) ||
            (st = rt_get_int(c, cs, "sim.excitation.%d.channel", k, &ch)) ||
            (st = rt_get_int(c, cs, "sim.excitation.%d.seed", k, &s)))
            return st;
        e->channel = (int)ch - 1;
        if (rt_has(cs, "sim.excitation.%d.sine", k)) {
            e->kind = RT_EX_SINE;
            if ((st = rt_get_real(c, cs, "sim.excitation.%d.sine", k, &e->f)) ||
                (st = rt_get_real(c, cs, "sim.excitation.%d.phase", k,
                                  &e->phase)))
                return st;
        } else if (rt_has(cs, "sim.excitation.%d.chirp", k)) {
            e->kind = RT_EX_CHIRP;
            snprintf(path, sizeof path, "sim.excitation.%d.chirp", k);
            if ((st = rt_pair(c, cs, path, &e->f0, &e->f1)) != PZ_OK) return st;
            if (!(e->t1 > e->t0)) {
                e->t0 = 0.0;
                e->t1 = job->cfg.duration;
            }
        } else {
            e->kind = RT_EX_NOISE;
            snprintf(path, sizeof path, "sim.excitation.%d.noise", k);
            if ((st = rt_pair(c, cs, path, &e->f_lo, &e->f_hi)) != PZ_OK)
                return st;
            e->seed = (uint64_t)(s >= 0 ? s : seed + 1000 + k);
        }
        job->cfg.nexc++;
    }
    return PZ_OK;
}

static int rt_read_faults(pz_ctx *c, const pz_case *cs, rt_job *job)
{
    static const struct { const char *name; int kind; } kinds[] = {
        {"nan", RT_INJ_NAN}, {"stuck", RT_INJ_STUCK}, {"value", RT_INJ_VALUE},
        {"drop", RT_INJ_DROP}, {"overrun", RT_INJ_OVERRUN}};
    const pz_ynode *list = pz_case_node(cs, "sim.faults");
    char where[256], path[128];
    int k, st, i;
    job->cfg.ninj = 0;
    if (list == NULL) return PZ_OK;
    if (list->n > RT_MAX_INJ)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: sim.faults has %d items, at "
                        "most %d are taken", pz_case_where(cs, "sim.faults",
                                                           where, sizeof where),
                        list->n, RT_MAX_INJ);
    for (k = 0; k < list->n; k++) {
        rt_inject *in = &job->inj[k];
        const char *kind = NULL;
        long ch = 0;
        snprintf(path, sizeof path, "sim.faults.%d.kind", k);
        if ((st = pz_case_string(c, cs, path, &kind)) != PZ_OK) return st;
        in->kind = -1;
        for (i = 0; i < (int)(sizeof kinds / sizeof kinds[0]); i++)
            if (strcmp(kind, kinds[i].name) == 0) in->kind = kinds[i].kind;
        if (in->kind < 0)
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s = '%s': must be one of "
                            "nan, stuck, value, drop, overrun",
                            pz_case_where(cs, path, where, sizeof where), path,
                            kind);
        if ((st = rt_get_real(c, cs, "sim.faults.%d.t0", k, &in->t0)) ||
            (st = rt_get_real(c, cs, "sim.faults.%d.t1", k, &in->t1)) ||
            (st = rt_get_int(c, cs, "sim.faults.%d.channel", k, &ch)) ||
            (st = rt_get_real(c, cs, "sim.faults.%d.value", k, &in->value)))
            return st;
        in->channel = (int)ch - 1;          /* 0 (all) -> -1 */
        job->cfg.ninj++;
    }
    return PZ_OK;
}

static int rt_read_case(pz_ctx *c, const pz_case *cs, rt_job *job)
{
    long v;
    int st, b;
    rt_sim_cfg_default(&job->cfg);
    job->cfg.exc = job->exc;
    job->cfg.inj = job->inj;
    if ((st = pz_case_real(c, cs, "sim.duration", &job->cfg.duration)) ||
        (st = pz_case_real(c, cs, "sim.control_on", &job->cfg.control_on)) ||
        (st = pz_case_string(c, cs, "sim.model", &job->model)) ||
        (st = pz_case_string(c, cs, "sim.controller", &job->prefix)) ||
        (st = pz_case_real(c, cs, "sim.perturb", &job->perturb)) ||
        (st = pz_case_int(c, cs, "sim.substeps", &job->substeps)) ||
        (st = pz_case_bool(c, cs, "sim.plots", &b)))
        return st;
    job->plots = b;
    if ((st = pz_case_int(c, cs, "sim.seed", &v)) != PZ_OK) return st;
    job->cfg.seed = (uint64_t)v;
    if ((st = pz_case_int(c, cs, "sim.stuck_samples", &job->cfg.stuck_samples))
        || (st = pz_case_int(c, cs, "sim.max_dropped", &job->cfg.max_dropped))
        || (st = pz_case_int(c, cs, "sim.recover_samples",
                             &job->cfg.recover_samples)))
        return st;
    if (strcmp(job->model, "truth") != 0 && strcmp(job->model, "design") != 0) {
        char where[256];
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: sim.model = '%s': must be "
                        "'truth' or 'design'",
                        pz_case_where(cs, "sim.model", where, sizeof where),
                        job->model);
    }
    if (job->cfg.control_on < 2.0
        || job->cfg.duration < job->cfg.control_on + 3.0) {
        char where[256];
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: sim.control_on = %g s and "
                        "sim.duration = %g s: the metrics need 2 s before "
                        "switch-on and 3 s after it (control_on >= 2, "
                        "duration >= control_on + 3)",
                        pz_case_where(cs, "sim", where, sizeof where),
                        job->cfg.control_on, job->cfg.duration);
    }
    if ((st = rt_read_chain(c, cs, &job->cfg.chain)) != PZ_OK) return st;
    {   /* without noise of at least half an LSB a quiet (well controlled)
         * sensor reads one code for ever: stuck detection would trip on
         * the simulation's own idealization */
        const rt_chain *ch = &job->cfg.chain;
        double lsb = ch->adc_bits > 0
                         ? (ch->adc_max - ch->adc_min) / ldexp(1.0, ch->adc_bits)
                         : 0.0;
        if (job->cfg.stuck_samples > 0 && ch->noise_rms < 0.5 * lsb) {
            PZ_WARN(c, "sim.stuck_samples = %ld ignored: "
                    "hardware.adc.noise_rms = %g V is below half an ADC LSB "
                    "(%g V), so a quiet sensor would read one code and look "
                    "stuck; stuck detection is off for this run",
                    job->cfg.stuck_samples, ch->noise_rms, 0.5 * lsb);
            job->cfg.stuck_samples = 0;
        }
    }
    if ((st = rt_read_excitation(c, cs, job)) != PZ_OK) return st;
    return rt_read_faults(c, cs, job);
}

/* ---- the controller folder ---------------------------------------------- */

/* The prefix: sim.controller, else codegen's manifest data.prefix, else
 * the only subfolder <p>/ of codegen/ holding <p>.h. */
static int rt_find_prefix(pz_ctx *c, const pz_stage_in *cg, const char *want,
                          char *out, size_t size)
{
    const pz_ynode *p = pz_stage_in_data(cg, "prefix");
    DIR *d;
    struct dirent *de;
    int found = 0;
    if (want != NULL && want[0] != '\0') {
        snprintf(out, size, "%s", want);
        return PZ_OK;
    }
    if (p != NULL && p->str != NULL) {
        snprintf(out, size, "%s", p->str);
        return PZ_OK;
    }
    if ((d = opendir(cg->dir)) == NULL)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: cannot open: %s", cg->dir,
                        strerror(errno));
    while ((de = readdir(d)) != NULL) {
        char h[4096];
        struct stat sb;
        if (de->d_name[0] == '.') continue;
        if (snprintf(h, sizeof h, "%s/%s/%s.h", cg->dir, de->d_name,
                     de->d_name) >= (int)sizeof h)
            continue;
        if (stat(h, &sb) == 0) {
            if (found++ == 0 && strlen(de->d_name) < size)
                memcpy(out, de->d_name, strlen(de->d_name) + 1);
        }
    }
    closedir(d);
    if (found != 1)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: %s emitted controller folders; "
                        "set sim.controller to the prefix to run", cg->dir,
                        found == 0 ? "no" : "several");
    return PZ_OK;
}

/* ---- outputs ------------------------------------------------------------- */

static int rt_write_log(pz_ctx *c, pz_stage_writer *w, const rt_sim_log *log,
                        const rt_sim_cfg *cfg, const pz_ynode *dist,
                        const pz_ynode *outs, const pz_ynode *ins,
                        const pz_ynode *meas)
{
    char *path = pz_stage_path(c, w, "log.csv"), nb[32];
    FILE *f;
    long k;
    int i, st = PZ_OK;
    if (path == NULL) return PZ_ERR_NOMEM;
    f = fopen(path, "w");
    if (f == NULL) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot create: %s", path,
                      strerror(errno));
        goto done;
    }
    fprintf(f, "t [s]");
    for (i = 0; i < log->nw; i++) {
        snprintf(nb, sizeof nb, "w%d", i + 1);
        fprintf(f, ",%s %s", nb, rt_name_at(dist, i, "[N]"));
    }
    for (i = 0; i < log->ny; i++) {
        snprintf(nb, sizeof nb, "y%d", i + 1);
        fprintf(f, ",%s %s", nb, rt_name_at(outs, i, "[V]"));
    }
    for (i = 0; i < cfg->nu; i++)
        fprintf(f, ",u%d %s", cfg->actuator[i] + 1,
                rt_name_at(ins, cfg->actuator[i], "[V]"));
    for (i = 0; i < log->nm; i++) {
        snprintf(nb, sizeof nb, "m%d", i + 1);
        fprintf(f, ",%s %s", nb, rt_name_at(meas, i, "[m]"));
    }
    fprintf(f, ",flags\n");
    for (k = 0; k < log->n; k++) {
        fprintf(f, "%.6f", (double)k * log->T);
        for (i = 0; i < log->nw; i++)
            fprintf(f, ",%.10g", log->w[(size_t)k * (size_t)log->nw + (size_t)i]);
        for (i = 0; i < log->ny; i++)
            fprintf(f, ",%.10g", log->y[(size_t)k * (size_t)log->ny + (size_t)i]);
        for (i = 0; i < cfg->nu; i++)
            fprintf(f, ",%.10g", log->u[(size_t)k * (size_t)log->nu
                                        + (size_t)cfg->actuator[i]]);
        for (i = 0; i < log->nm; i++)
            fprintf(f, ",%.10g", log->m[(size_t)k * (size_t)log->nm + (size_t)i]);
        fprintf(f, ",%u\n", (unsigned)log->flags[k]);
    }
    if (ferror(f) | (fclose(f) != 0))
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: write failed", path);
done:
    pz_free(c, path);
    return st;
}

/* Amplitude spectrum (Hann window, amplitude-corrected: a sine of
 * amplitude a reads a at its bin) of column j over ticks [k0, k1), at
 * f = 0, df, ..., fmax. */
static double rt_spectrum_at(const double *v, int ncol, int j, long k0,
                             long k1, double T, double f)
{
    double re = 0.0, im = 0.0, wsum = 0.0;
    long k, n = k1 - k0;
    for (k = 0; k < n; k++) {
        double wk = 0.5 - 0.5 * cos(2.0 * RT_PI * (double)k / (double)n);
        double x = v[(size_t)(k0 + k) * (size_t)ncol + (size_t)j] * wk;
        double ph = 2.0 * RT_PI * f * (double)k * T;
        re += x * cos(ph);
        im -= x * sin(ph);
        wsum += wk;
    }
    return 2.0 * hypot(re, im) / wsum;
}

static int rt_write_spectrum(pz_ctx *c, pz_stage_writer *w,
                             const rt_sim_log *log, const rt_sim_cfg *cfg,
                             int fb, double fmax)
{
    char *path = pz_stage_path(c, w, "spectrum.csv");
    FILE *f;
    long kon = (long)ceil(cfg->control_on / log->T - 1e-9);
    long b0 = kon - (long)floor(2.0 / log->T + 0.5);
    long a0 = kon + (long)floor(1.0 / log->T + 0.5);
    long a1 = kon + (long)floor(3.0 / log->T + 0.5);
    double fr, df = 0.1;
    int st = PZ_OK;
    if (path == NULL) return PZ_ERR_NOMEM;
    if (a1 > log->n) a1 = log->n;
    f = fopen(path, "w");
    if (f == NULL) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot create: %s", path,
                      strerror(errno));
        goto done;
    }
    fprintf(f, "f [Hz],before [V],after [V]\n");
    for (fr = 0.0; fr <= fmax + 1e-9; fr += df)
        fprintf(f, "%.3f,%.6g,%.6g\n", fr,
                rt_spectrum_at(log->y, log->ny, fb, b0, kon, log->T, fr),
                rt_spectrum_at(log->y, log->ny, fb, a0, a1, log->T, fr));
    if (ferror(f) | (fclose(f) != 0))
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: write failed", path);
done:
    pz_free(c, path);
    return st;
}

/* gnuplot on plot.gp in the stage folder; a missing gnuplot is a warning */
static int rt_plots(pz_ctx *c, pz_stage_writer *w, const rt_sim_log *log,
                    const rt_sim_cfg *cfg, int fb, const char *fbname,
                    const char *uname, const pz_ynode *meas)
{
    char *path = pz_stage_path(c, w, "plot.gp"), nb[64];
    FILE *f;
    int i, st = PZ_OK, ucol = 2 + log->nw + log->ny, mcol = ucol + cfg->nu;
    posix_spawn_file_actions_t fa;
    pid_t pid;
    int rc, status = 0;
    char *argv[3];
    if (path == NULL) return PZ_ERR_NOMEM;
    f = fopen(path, "w");
    if (f == NULL) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot create: %s", path,
                      strerror(errno));
        goto done;
    }
    fprintf(f,
            "# plot.gp: the sim stage's plots (run 'gnuplot plot.gp' here)\n"
            "set terminal pngcairo size 1100,700 noenhanced font ',10'\n"
            "set datafile separator ','\n"
            "set grid\nset xlabel 't [s]'\n"
            "set arrow 1 from %.6g, graph 0 to %.6g, graph 1 nohead dt 2\n"
            "set output 'sensor.png'\n"
            "set title 'feedback sensor %s: control on at %.6g s'\n"
            "set ylabel '%s'\n"
            "plot 'log.csv' using 1:%d every ::1 with lines lw 1 title '%s'\n",
            cfg->control_on, cfg->control_on, fbname, cfg->control_on,
            fbname, 2 + log->nw + fb, fbname);
    fprintf(f, "set output 'control.png'\nset title 'control voltage %s "
               "(applied)'\nset ylabel '%s'\n"
               "plot 'log.csv' using 1:%d every ::1 with lines lc 2 title "
               "'%s'\n", uname, uname, ucol, uname);
    if (log->nm > 0) {
        fprintf(f, "set output 'measurements.png'\nset title 'measurement "
                   "points'\nset ylabel 'displacement [m]'\nplot ");
        for (i = 0; i < log->nm; i++)
            fprintf(f, "%s'log.csv' using 1:%d every ::1 with lines title '%s'",
                    i ? ", " : "", mcol + i,
                    rt_short(rt_name_at(meas, i, "m"), nb, sizeof nb));
        fprintf(f, "\n");
    }
    fprintf(f, "unset arrow 1\nset output 'spectrum.png'\nset logscale y\n"
               "set title 'feedback sensor %s: amplitude spectrum (Hann), "
               "2 s before vs [1, 3) s after switch-on'\nset xlabel 'f "
               "[Hz]'\nset ylabel 'amplitude [V]'\n"
               "plot 'spectrum.csv' using 1:2 every ::1 with lines title "
               "'before', '' using 1:3 every ::1 with lines title 'after'\n",
            fbname);
    if (ferror(f) | (fclose(f) != 0)) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: write failed", path);
        goto done;
    }
    argv[0] = (char *)"gnuplot";
    argv[1] = (char *)"plot.gp";
    argv[2] = NULL;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addchdir_np(&fa, pz_stage_dir(w));
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "gnuplot.log",
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    rc = posix_spawnp(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
        PZ_WARN(c, "gnuplot not found (%s): no PNG plots (apt-get install "
                "gnuplot-nox)", strerror(rc));
        goto done;
    }
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        PZ_WARN(c, "gnuplot failed on %s (see gnuplot.log there)", path);
    } else {
        char *gl = pz_stage_path(c, w, "gnuplot.log");
        struct stat sb;
        if (gl != NULL && stat(gl, &sb) == 0 && sb.st_size == 0) unlink(gl);
        pz_free(c, gl);
    }
done:
    pz_free(c, path);
    return st;
}

static int rt_set_block(pz_ctx *c, pz_ynode *root, const char *base,
                        double before, double after, double ratio)
{
    char k[256];
    int st;
    snprintf(k, sizeof k, "%s.rms_before", base);
    if ((st = pz_ymap_set_real(c, root, k, before)) != PZ_OK) return st;
    snprintf(k, sizeof k, "%s.rms_after", base);
    if ((st = pz_ymap_set_real(c, root, k, after)) != PZ_OK) return st;
    snprintf(k, sizeof k, "%s.ratio", base);
    return isfinite(ratio) ? pz_ymap_set_real(c, root, k, ratio)
                           : pz_ymap_set_at(c, root, k,
                                            pz_ynode_new_plain(c, ".inf"));
}

/* metrics.yaml, and the same mapping (without comments) into the
 * manifest's data.metrics */
static int rt_write_metrics(pz_ctx *c, pz_stage_writer *w,
                            const rt_metrics *mt, const rt_loop *L,
                            double rho, const rt_job *job, const char *prefix,
                            int fixed, const pz_ynode *outs,
                            const pz_ynode *meas, const char *uname)
{
    pz_ynode *r = pz_ynode_new_map(c);
    char *text = NULL, *path = NULL, nb[64], key[160];
    static const char head[] =
        "# sim metrics (issue 7; windows fixed before any result): RMS over\n"
        "# [t_on - 2, t_on) vs [t_on + 1, t_on + 3) s; amplitude_ratio at the\n"
        "# feedback sensor; control RMS over the after-window, peak over\n"
        "# [t_on, end); spectral radius of plant + controller (unsaturated).\n";
    size_t len = 0;
    int i, st = PZ_OK;
    FILE *f;
    if (r == NULL) return PZ_ERR_NOMEM;
#define S(x) if (st == PZ_OK) st = (x)
    S(pz_ymap_set_str(c, r, "controller.prefix", prefix));
    S(pz_ymap_set_str(c, r, "controller.arithmetic",
                      fixed ? "fixed" : "floating"));
    S(pz_ymap_set_str(c, r, "plant", job->model));
    S(pz_ymap_set_real(c, r, "perturb", job->perturb));
    S(pz_ymap_set_real(c, r, "windows.control_on", mt->t_on));
    S(pz_ymap_set_reals(c, r, "windows.before",
                        (double[]){mt->t_on - 2.0, mt->t_on}, 2));
    S(pz_ymap_set_reals(c, r, "windows.after",
                        (double[]){mt->t_on + 1.0, mt->t_on + 3.0}, 2));
    S(pz_ymap_set_str(c, r, "feedback_sensor",
                      rt_short(rt_name_at(outs, mt->fb, "y"), nb, sizeof nb)));
    S(isfinite(mt->amplitude_ratio)
          ? pz_ymap_set_real(c, r, "amplitude_ratio", mt->amplitude_ratio)
          : pz_ymap_set_at(c, r, "amplitude_ratio",
                           pz_ynode_new_plain(c, ".inf")));
    for (i = 0; st == PZ_OK && i < mt->ny; i++) {
        snprintf(key, sizeof key, "sensors.%s",
                 rt_short(rt_name_at(outs, i, "y"), nb, sizeof nb));
        st = rt_set_block(c, r, key, mt->y_before[i], mt->y_after[i],
                          mt->y_ratio[i]);
    }
    for (i = 0; st == PZ_OK && i < mt->nm; i++) {
        snprintf(key, sizeof key, "measurements.%s",
                 rt_short(rt_name_at(meas, i, "m"), nb, sizeof nb));
        st = rt_set_block(c, r, key, mt->m_before[i], mt->m_after[i],
                          mt->m_ratio[i]);
    }
    {   /* all measurement points together: sqrt(sum after^2 / sum before^2) */
        double sb = 0.0, sa = 0.0;
        for (i = 0; i < mt->nm; i++) {
            sb += mt->m_before[i] * mt->m_before[i];
            sa += mt->m_after[i] * mt->m_after[i];
        }
        if (mt->nm > 0 && sb > 0.0)
            S(pz_ymap_set_real(c, r, "measurement_ratio", sqrt(sa / sb)));
    }
    S(pz_ymap_set_str(c, r, "control.channel", uname));
    S(pz_ymap_set_real(c, r, "control.rms", mt->u_rms));
    S(pz_ymap_set_real(c, r, "control.peak", mt->u_peak));
    S(pz_ymap_set_int(c, r, "control.saturation_count", mt->sat_ticks));
    S(pz_ymap_set_int(c, r, "faults.nan", L->nan_count));
    S(pz_ymap_set_int(c, r, "faults.out_of_range", L->range_count));
    S(pz_ymap_set_int(c, r, "faults.stuck", L->stuck_count));
    S(pz_ymap_set_int(c, r, "faults.dropped", L->dropped_count));
    S(pz_ymap_set_int(c, r, "faults.dropouts", L->dropout_count));
    S(pz_ymap_set_int(c, r, "faults.overruns", L->overrun_count));
    S(pz_ymap_set_int(c, r, "faults.safe_entries", L->safe_entries));
    S(pz_ymap_set_int(c, r, "faults.safe_ticks", L->safe_ticks));
    S(pz_ymap_set_real(c, r, "spectral_radius", rho));
    S(pz_ymap_set_at(c, r, "closed_loop_stable",
                     pz_ynode_new_plain(c, rho < 1.0 ? "true" : "false")));
    S(pz_yaml_emit(c, r, &text, &len));
    if (st == PZ_OK && (path = pz_stage_path(c, w, "metrics.yaml")) == NULL)
        st = PZ_ERR_NOMEM;
    if (st == PZ_OK) {
        f = fopen(path, "w");
        if (f == NULL
            || fwrite(head, 1, sizeof head - 1, f) != sizeof head - 1
            || fwrite(text, 1, len, f) != len || fclose(f) != 0)
            st = PZ_ERROR(c, PZ_ERR_IO, "%s: write failed: %s", path,
                          strerror(errno));
    }
    if (st == PZ_OK) {
        st = pz_ymap_set_at(c, pz_stage_manifest(w), "data.metrics", r);
        r = NULL;                                  /* owned (or freed) */
    }
#undef S
    pz_ynode_free(c, r);
    pz_free(c, text);
    pz_free(c, path);
    return st;
}

/* ---- the stage ------------------------------------------------------------ */

static int rt_read_mats(pz_ctx *c, const pz_stage_in *din, pz_mat **M)
{
    static const char *names[4] = {"Ac.mtx", "Bc.mtx", "Cc.mtx", "Dc.mtx"};
    int k, st = PZ_OK;
    for (k = 0; k < 4 && st == PZ_OK; k++) {
        char *p = NULL;
        st = pz_stage_in_path(c, din, names[k], &p);
        if (st == PZ_OK) st = pz_mm_read_dense(c, p, &M[k]);
        pz_free(c, p);
    }
    return st;
}

static int rt_names_list(pz_ctx *c, const pz_stage_in *din, const char *key,
                         const pz_ynode *map, int *idx, int max, int *n,
                         const char *what)
{
    const pz_ynode *seq = pz_stage_in_data(din, key);
    int k;
    if (seq == NULL || seq->kind != PZ_Y_SEQ || seq->n < 1 || seq->n > max)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s/manifest.yaml: data.%s must be a "
                        "list of 1 to %d channel names", din->dir, key, max);
    for (k = 0; k < seq->n; k++) {
        const char *name = seq->vals[k]->str;
        idx[k] = name != NULL ? rt_channel(map, name) : -1;
        if (idx[k] < 0)
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s/manifest.yaml: data.%s: %s "
                            "'%s' is not among reduce's %s", din->dir, key,
                            what, name ? name : "?", what);
    }
    *n = seq->n;
    return PZ_OK;
}

static int rt_sim_stage_run(pz_ctx *c, const pz_case *cs, const char *outdir,
                            pz_stage_writer *w)
{
    rt_job *job = NULL;
    pz_stage_in *rin = NULL, *din = NULL, *cin = NULL;
    rt_model *m = NULL;
    rt_plant *p = NULL;
    rt_gen *g = NULL;
    rt_sim_log *log = NULL;
    rt_metrics mt;
    rt_loop L;
    rt_ctrl ops;
    pz_mat *M[4] = {NULL, NULL, NULL, NULL};
    char prefix[128], *model_dir = NULL, *cdir = NULL, fbn[64];
    const pz_ynode *outs, *ins, *dist, *meas, *Tn;
    double T = 0.0, rho = HUGE_VAL, fmax;
    int st, k, fb;
    memset(&mt, 0, sizeof mt);
    job = (rt_job *)pz_calloc(c, 1, sizeof(*job));
    if (job == NULL) return PZ_ERR_NOMEM;
    if ((st = rt_read_case(c, cs, job)) != PZ_OK) goto done;
    if ((st = pz_stage_open(c, outdir, "reduce", &rin)) != PZ_OK) goto done;
    if ((st = pz_stage_open(c, outdir, "design", &din)) != PZ_OK) goto done;
    if ((st = pz_stage_open(c, outdir, "codegen", &cin)) != PZ_OK) goto done;
    outs = pz_stage_in_data(rin, "outputs");
    ins = pz_stage_in_data(rin, "inputs");
    dist = pz_stage_in_data(rin, "disturbances");
    meas = pz_stage_in_data(rin, "measurements");
    Tn = pz_stage_in_data(din, "T");
    if ((st = pz_ynode_real(c, din->manifest, Tn, "design data.T", &T)))
        goto done;
    if ((st = rt_names_list(c, din, "sensors", outs, job->cfg.sensor,
                            RT_MAX_NY, &job->cfg.ny, "outputs")) != PZ_OK ||
        (st = rt_names_list(c, din, "actuators", ins, job->cfg.actuator,
                            RT_MAX_NU, &job->cfg.nu, "inputs")) != PZ_OK)
        goto done;
    fb = job->cfg.sensor[0];
    /* the plant */
    model_dir = strcmp(job->model, "truth") == 0
                    ? pz_asprintf(c, "%s/truth", rin->dir)
                    : pz_strdup(c, rin->dir);
    if (model_dir == NULL) { st = PZ_ERR_NOMEM; goto done; }
    if ((st = rt_model_load(c, model_dir, &m)) != PZ_OK) goto done;
    if ((st = rt_model_perturb(c, m, job->perturb)) != PZ_OK) goto done;
    if ((st = rt_plant_new(c, m, T, (int)job->substeps, &p)) != PZ_OK)
        goto done;
    job->cfg.T = T;
    /* the generated controller */
    if ((st = rt_find_prefix(c, cin, job->prefix, prefix, sizeof prefix)))
        goto done;
    if ((cdir = pz_asprintf(c, "%s/%s", cin->dir, prefix)) == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    pz_log(c, 1, "sim: compiling %s", cdir);
    if ((st = rt_gen_load(c, cdir, prefix, job->cfg.chain.amp_gain, &g)))
        goto done;
    if (rt_gen_ny(g) != job->cfg.ny || rt_gen_nu(g) != job->cfg.nu) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: the emitted controller has %d "
                      "inputs and %d outputs, the design %d and %d (stale "
                      "codegen folder?)", cdir, rt_gen_ny(g), rt_gen_nu(g),
                      job->cfg.ny, job->cfg.nu);
        goto done;
    }
    rt_gen_ops(g, &ops);
    /* run */
    pz_log(c, 1, "sim: %g s at %g Hz, control on at %g s", job->cfg.duration,
           1.0 / T, job->cfg.control_on);
    if ((st = rt_sim_run(c, &job->cfg, p, &ops, &log, &L)) != PZ_OK) goto done;
    if ((st = rt_metrics_compute(c, log, &job->cfg, fb, &mt)) != PZ_OK)
        goto done;
    if ((st = rt_read_mats(c, din, M)) != PZ_OK) goto done;
    if ((st = rt_closed_loop_radius(c, m, T, M[0], M[1], M[2], M[3],
                                    job->cfg.sensor, job->cfg.actuator,
                                    &rho)) != PZ_OK)
        goto done;
    if (!(rho < 1.0))
        PZ_WARN(c, "sim: the %s plant with the controller is unstable "
                "(closed-loop spectral radius %.9f)", job->model, rho);
    /* outputs */
    {
        char un[64];
        const char *ulabel = rt_name_at(ins, job->cfg.actuator[0], "u");
        rt_short(ulabel, un, sizeof un);
        if ((st = rt_write_log(c, w, log, &job->cfg, dist, outs, ins, meas)))
            goto done;
        if ((st = rt_write_metrics(c, w, &mt, &L, rho, job, prefix,
                                   rt_gen_fixed(g), outs, meas, un)))
            goto done;
        fmax = 0.0;
        for (k = 0; k < job->cfg.nexc; k++) {
            const rt_excitation *e = &job->exc[k];
            fmax = fmax > e->f ? fmax : e->f;
            fmax = fmax > e->f1 ? fmax : e->f1;
            fmax = fmax > e->f_hi ? fmax : e->f_hi;
        }
        fmax = fmax > 0.0 ? 2.0 * fmax : 100.0;
        if (fmax > 0.5 / T) fmax = 0.5 / T;
        if ((st = rt_write_spectrum(c, w, log, &job->cfg, fb, fmax)))
            goto done;
        if (job->plots
            && (st = rt_plots(c, w, log, &job->cfg, fb,
                              rt_short(rt_name_at(outs, fb, "y"), fbn,
                                       sizeof fbn), ulabel, meas)) < 0)
            goto done;
    }
    st = pz_ymap_set_real(c, pz_stage_manifest(w), "data.T", T);
    if (st == PZ_OK)
        st = pz_ymap_set_str(c, pz_stage_manifest(w), "data.controller",
                             prefix);
    if (st == PZ_OK)
        st = pz_ymap_set_int(c, pz_stage_manifest(w), "data.ticks", log->n);
    if (st == PZ_OK) st = c->status > 0 ? c->status : PZ_OK;
done:
    rt_metrics_free(c, &mt);
    for (k = 0; k < 4; k++) pz_mat_free(c, &M[k]);
    rt_sim_log_free(c, &log);
    rt_gen_free(c, &g);
    rt_plant_free(c, &p);
    rt_model_free(c, &m);
    pz_free(c, model_dir);
    pz_free(c, cdir);
    pz_stage_in_free(c, &rin);
    pz_stage_in_free(c, &din);
    pz_stage_in_free(c, &cin);
    pz_free(c, job);
    return st;
}

static const char rt_sim_help[] =
    "Runs the emitted controller (OUTDIR/codegen/<prefix>/, compiled with the\n"
    "system C compiler and loaded) in the target-side loop against the plant\n"
    "simulator (reduce/truth/ by default), control off until sim.control_on,\n"
    "and writes OUTDIR/sim/: log.csv, metrics.yaml, spectrum.csv and PNG\n"
    "plots.  See docs/sim.md.";

const pz_stage_def rt_sim_stage = {
    "sim",
    "closed-loop simulation of the generated controller against the truth "
    "model",
    rt_sim_help,
    1,
    rt_sim_sections,
    rt_sim_upstream,
    rt_sim_keys,
    (int)(sizeof rt_sim_keys / sizeof rt_sim_keys[0]),
    NULL,
    rt_sim_stage_run,
};
