/* test_stage.c: the 'sim' stage end to end on the synthetic model.
 *
 * OUTDIR is assembled from the committed synthetic reduce/ and design/
 * folders and a codegen/ folder emitted by the codegen module's API (fixed
 * point 32/32, prefix "ctrl") and committed as a stage folder.  The stage
 * runs through core's driver (pz_stage_execute), as the command does.
 * Oracles: the stage's amplitude_ratio equals that of the same run made
 * directly (rt_sim_run with the same emitted code) -- the stage adds no
 * arithmetic; the closed-loop spectral radius is < 1; the log has one row
 * per period; a second run is skipped (fresh), a forced one gives the
 * same bytes; bad keys are refused with their names.
 */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "codegen/cg.h"
#include "core/case.h"
#include "core/pipeline.h"
#include "core/stage.h"
#include "core/yaml.h"
#include "runtime/rt_gen.h"
#include "runtime/rt_stage.h"

static pz_registry *reg;

static void make_outdir(pz_ctx *c, const char *out)
{
    char cmd[20000];
    pz_stage_writer *w = NULL;
    pz_record *rec = NULL;
    cg_inputs *in = NULL;
    cg_real *r = NULL;
    cg_scale *s = NULL;
    cg_impl *im = NULL;
    cg_emit_info info;
    cg_hw hw;
    char dd[8400], rd[8400];
    /* pz_test_src returns a static buffer: one call per command */
    snprintf(cmd, sizeof cmd, "mkdir -p '%s' && cp -r '%s' '%s/reduce'", out,
             pz_test_src("tests/data/synthetic/reduce"), out);
    assert_int_equal(system(cmd), 0);
    snprintf(cmd, sizeof cmd, "cp -r '%s' '%s/design'",
             pz_test_src("tests/data/synthetic/design"), out);
    assert_int_equal(system(cmd), 0);
    hw.y_fs = 10.0;
    hw.u_fs = 10.0;
    hw.amp_gain = 20.0;
    hw.amp_limit = 200.0;
    hw.noise_rms = 1e-3;
    hw.w_max = 1.0;
    hw.adc_bits = 16;
    hw.dac_bits = 16;
    snprintf(dd, sizeof dd, "%s/design", out);
    snprintf(rd, sizeof rd, "%s/reduce", out);
    if (cg_inputs_load(c, dd, rd, &in) != PZ_OK) print_error("%s\n", c->msg);
    assert_non_null(in);
    assert_int_equal(cg_realize(c, &in->d, &r), PZ_OK);
    assert_int_equal(cg_scale_compute(c, r, &in->p, &hw, &s), PZ_OK);
    assert_int_equal(cg_impl_build(c, r, s, &in->p, &hw, CG_NUM_FIXED, 32, 32,
                                   &im), PZ_OK);
    memset(&info, 0, sizeof info);
    info.prefix = "ctrl";
    info.casename = "synthetic";
    info.input_hash = "0123456789abcdef";
    info.ynames = (const char *const *)in->ynames;
    info.unames = (const char *const *)in->unames;
    info.T = in->d.T;
    info.nvec = 200;
    assert_int_equal(pz_stage_begin(c, out, "codegen", &w), PZ_OK);
    assert_int_equal(cg_emit(c, im, r, s, &in->p, &hw, &info, pz_stage_dir(w)),
                     PZ_OK);
    assert_int_equal(pz_record_new(c, &rec), PZ_OK);
    assert_int_equal(pz_stage_commit(c, &w, "synthetic", rec), PZ_OK);
    pz_record_free(c, &rec);
    cg_impl_free(c, &im);
    cg_scale_free(c, &s);
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
}

static pz_case *load_case(pz_ctx *c, const char *path, const char *set)
{
    pz_case *cs = NULL;
    const char *sets[1];
    sets[0] = set;
    if (reg == NULL) {
        assert_int_equal(pz_registry_new(c, &reg), PZ_OK);
        assert_int_equal(pz_registry_add(c, reg, "sim", rt_sim_stage.keys,
                                         rt_sim_stage.nkeys), PZ_OK);
    }
    assert_int_equal(pz_case_load(c, path, sets, set ? 1 : 0, &cs), PZ_OK);
    assert_true(pz_case_check(c, cs, reg) >= 0);
    pz_ctx_clear(c);
    return cs;
}

static int file_size(const char *dir, const char *name, long *size)
{
    char p[8400];
    struct stat sb;
    snprintf(p, sizeof p, "%s/%s", dir, name);
    if (stat(p, &sb) != 0) return -1;
    *size = (long)sb.st_size;
    return 0;
}

static void test_stage_run(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *dir = pz_test_tmpdir("stage");
    char casep[4096], out[4096], simdir[4200], line[8400];
    pz_case *cs;
    pz_stage_in *in = NULL;
    double ratio = -1, rho = -1;
    long size, rows = 0;
    int ran = -1, st;
    FILE *f;
    snprintf(casep, sizeof casep, "%s/synthetic.yaml", dir);
    snprintf(out, sizeof out, "%s/out", dir);
    make_outdir(c, out);
    pz_test_write(casep,
                  "sim:\n"
                  "  duration: 9\n"
                  "  control_on: 5\n"
                  "  excitation:\n"
                  "    - {sine: 9.573, amplitude: 1.0}\n"
                  "hardware:\n"
                  "  dac: {range: [-10, 10], bits: 16}\n"
                  "  amplifier: {gain: 20, limit: 200}\n"
                  "  adc: {range: [-10, 10], bits: 16, noise_rms: 1.0e-3}\n");
    cs = load_case(c, casep, NULL);
    st = pz_stage_execute(c, &rt_sim_stage, cs, out, 0, &ran);
    if (st < 0) print_error("%s\n", c->msg);
    assert_true(st >= 0);
    assert_int_equal(ran, 1);
    snprintf(simdir, sizeof simdir, "%s/sim", out);
    assert_int_equal(file_size(simdir, "log.csv", &size), 0);
    assert_int_equal(file_size(simdir, "metrics.yaml", &size), 0);
    assert_int_equal(file_size(simdir, "spectrum.csv", &size), 0);
    if (system("command -v gnuplot > /dev/null 2>&1") == 0) {
        assert_int_equal(file_size(simdir, "sensor.png", &size), 0);
        assert_true(size > 1000);
        assert_int_equal(file_size(simdir, "control.png", &size), 0);
        assert_int_equal(file_size(simdir, "spectrum.png", &size), 0);
    }
    snprintf(line, sizeof line, "%s/log.csv", simdir);
    f = fopen(line, "r");
    assert_non_null(f);
    while (fgets(line, sizeof line, f) != NULL) rows++;
    fclose(f);
    assert_int_equal(rows, 9000 + 1);              /* header + 1 per period */
    assert_int_equal(pz_stage_open(c, out, "sim", &in), PZ_OK);
    assert_int_equal(pz_ynode_real(c, in->manifest,
                                   pz_stage_in_data(in, "metrics.amplitude_ratio"),
                                   "ratio", &ratio), PZ_OK);
    assert_int_equal(pz_ynode_real(c, in->manifest,
                                   pz_stage_in_data(in, "metrics.spectral_radius"),
                                   "rho", &rho), PZ_OK);
    print_message("stage: amplitude_ratio %.6g, spectral radius %.9f\n", ratio,
                  rho);
    /* the direct run of test_gen (fixed 32/32, same chain, same seed) gives
     * 0.039837 for control on at 5 s with the run ending at 10 s; the
     * metric windows end at 8 s, so the shorter run is the same */
    assert_close(ratio, 0.039837, 1e-4, 0);
    assert_true(rho < 1.0);
    pz_stage_in_free(c, &in);
    /* fresh: skipped */
    assert_true(pz_stage_execute(c, &rt_sim_stage, cs, out, 0, &ran) >= 0);
    assert_int_equal(ran, 0);
    {   /* same inputs, same bytes: a forced re-run gives the same manifest
         * (every artifact's hash, the PNGs included) */
        char mpath[8400], *m1 = NULL, *m2 = NULL;
        size_t l1 = 0, l2 = 0;
        snprintf(mpath, sizeof mpath, "%s/manifest.yaml", simdir);
        assert_int_equal(pz_read_file(c, mpath, &m1, &l1), PZ_OK);
        assert_true(pz_stage_execute(c, &rt_sim_stage, cs, out, 1, &ran) >= 0);
        assert_int_equal(ran, 1);
        assert_int_equal(pz_read_file(c, mpath, &m2, &l2), PZ_OK);
        assert_true(l1 == l2 && memcmp(m1, m2, l1) == 0);
        pz_free(c, m1);
        pz_free(c, m2);
        pz_ctx_clear(c);
    }
    pz_case_free(c, &cs);

    /* the nominal plant through the stage: the design model with the
     * design's controller has analysis.yaml's closed-loop radius
     * 0.998655787022596 (scipy) */
    cs = load_case(c, casep, "sim.model=design");
    st = pz_stage_execute(c, &rt_sim_stage, cs, out, 0, &ran);
    assert_true(st >= 0);
    assert_int_equal(ran, 1);
    assert_int_equal(pz_stage_open(c, out, "sim", &in), PZ_OK);
    assert_int_equal(pz_ynode_real(c, in->manifest,
                                   pz_stage_in_data(in, "metrics.spectral_radius"),
                                   "rho", &rho), PZ_OK);
    assert_close(rho, 0.998655787022596, 1e-9, 0);
    pz_stage_in_free(c, &in);
    pz_case_free(c, &cs);
    pz_ctx_clear(c);

    /* an ideal ADC (no noise): stuck detection would trip on a quiet
     * sensor, so the stage turns it off with a warning */
    cs = load_case(c, casep, "hardware.adc.noise_rms=0");
    st = pz_stage_execute(c, &rt_sim_stage, cs, out, 0, &ran);
    assert_int_equal(st, PZ_WARNING);
    assert_non_null(strstr(c->warnings, "stuck detection is off"));
    assert_int_equal(pz_stage_open(c, out, "sim", &in), PZ_OK);
    {
        double se = -1;
        assert_int_equal(pz_ynode_real(c, in->manifest,
                                       pz_stage_in_data(in, "metrics.faults.safe_entries"),
                                       "safe_entries", &se), PZ_OK);
        assert_true(se == 0.0);
    }
    pz_stage_in_free(c, &in);
    pz_case_free(c, &cs);
    pz_ctx_clear(c);

    /* bad keys, each named */
    cs = load_case(c, casep, "sim.control_on=1");
    st = pz_stage_execute(c, &rt_sim_stage, cs, out, 0, &ran);
    assert_status_msg(c, st, PZ_ERR_INPUT, "sim.control_on|2 s before");
    pz_case_free(c, &cs);
    pz_ctx_clear(c);
    cs = load_case(c, casep, "sim.excitation=[{sine: 9.5, chirp: [1, 2]}]");
    st = pz_stage_execute(c, &rt_sim_stage, cs, out, 0, &ran);
    assert_status_msg(c, st, PZ_ERR_INPUT, "exactly one of sine, chirp, noise");
    pz_case_free(c, &cs);
    pz_ctx_clear(c);
    cs = load_case(c, casep, "sim.faults=[{kind: melt, t0: 1, t1: 2}]");
    st = pz_stage_execute(c, &rt_sim_stage, cs, out, 0, &ran);
    assert_status_msg(c, st, PZ_ERR_INPUT, "sim.faults.0.kind|melt");
    pz_case_free(c, &cs);
    pz_ctx_clear(c);
    cs = load_case(c, casep, "sim.controller=nosuch");
    st = pz_stage_execute(c, &rt_sim_stage, cs, out, 0, &ran);
    assert_status_msg(c, st, PZ_ERR_INPUT, "nosuch.h|missing");
    pz_case_free(c, &cs);
    pz_ctx_clear(c);
    cs = load_case(c, casep, "sim.model=other");
    st = pz_stage_execute(c, &rt_sim_stage, cs, out, 0, &ran);
    assert_status_msg(c, st, PZ_ERR_INPUT, "sim.model|truth");
    pz_case_free(c, &cs);
    pz_registry_free(c, &reg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_stage_run, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests_name("runtime.stage", tests, NULL, NULL);
}
