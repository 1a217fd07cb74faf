/* test_stage.c: the 'codegen' stage through the pipeline driver
 * (pz_stage_execute): writes OUTDIR/codegen/<prefix>/ and its manifest from
 * copies of the synthetic reduce/ and design/; refuses bad keys and too
 * short word lengths with PZ_ERR_INPUT naming the key and its place. */
#include <unistd.h>

#include "cg_test.h"
#include "codegen/stage.h"
#include "core/case.h"
#include "core/stage.h"

static const char *CASE =
    "hardware:\n"
    "  dac: {range: [-10, 10], bits: 16}\n"
    "  amplifier: {gain: 20, limit: 200}\n"
    "  sensor_conditioning: {gain: 1.0}\n"
    "  adc: {range: [-10, 10], bits: 16, noise_rms: 1.0e-3}\n"
    "  disturbance: {amplitude_max: 1.0}\n"
    "codegen: {numeric: fixed, coef_bits: 16, state_bits: 32, prefix: pz1}\n";

/* A fresh OUTDIR with reduce/ and design/ copied, and the case file. */
static const char *setup_outdir(const char *name, char *casepath, size_t n)
{
    static char dir[1024];
    char cmd[4096], red[1024], des[1024];
    snprintf(dir, sizeof dir, "%s", pz_test_tmpdir(name));
    /* pz_test_src returns a static buffer: copy each result */
    snprintf(red, sizeof red, "%s", pz_test_src("tests/data/synthetic/reduce"));
    snprintf(des, sizeof des, "%s", pz_test_src("tests/data/synthetic/design"));
    snprintf(cmd, sizeof cmd, "cp -r %s %s %s/", red, des, dir);
    assert_int_equal(system(cmd), 0);
    snprintf(casepath, n, "%s/case.yaml", dir);
    pz_test_write(casepath, CASE);
    return dir;
}

static int run_stage(pz_ctx *c, const char *casepath, const char *outdir,
                     const char *const *ov, int nov)
{
    pz_registry *reg = NULL;
    pz_case *cs = NULL;
    int st, ran = 0;
    assert_int_equal(pz_registry_new(c, &reg), PZ_OK);
    assert_int_equal(pz_registry_add(c, reg, "codegen", cg_keys, cg_nkeys), PZ_OK);
    st = pz_case_load(c, casepath, ov, nov, &cs);
    if (!st)
        st = pz_case_check(c, cs, reg);
    if (st >= 0) {
        pz_ctx_clear(c);
        st = pz_stage_execute(c, &cg_stage, cs, outdir, 1, &ran);
    }
    pz_case_free(c, &cs);
    pz_registry_free(c, &reg);
    return st;
}

static void test_stage_writes_folder(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    char casepath[1100], path[1200], cmd[2600];
    const char *out = setup_outdir("stage_ok", casepath, sizeof casepath);
    pz_stage_in *in = NULL;
    const pz_ynode *n;
    int st = run_stage(c, casepath, out, NULL, 0);
    if (st)
        print_error("%s\n", c->msg);
    assert_int_equal(st, PZ_OK);
    assert_int_equal(pz_stage_open(c, out, "codegen", &in), PZ_OK);
    n = pz_stage_in_data(in, "prefix");
    assert_non_null(n);
    assert_string_equal(n->str, "pz1");
    n = pz_stage_in_data(in, "equivalence_error");
    assert_non_null(n);
    assert_true(atof(n->str) < 1e-10);
    assert_non_null(pz_stage_in_data(in, "blocks"));
    snprintf(path, sizeof path, "%s/codegen/pz1/pz1.h", out);
    assert_int_equal(access(path, R_OK), 0);
    snprintf(cmd, sizeof cmd, "make -s -C %s/codegen/pz1 check > /dev/null", out);
    assert_int_equal(system(cmd), 0);
    pz_stage_in_free(c, &in);
}

static void test_stage_refusals(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    char casepath[1100];
    const char *out = setup_outdir("stage_bad", casepath, sizeof casepath);
    const char *ov1[] = {"codegen.state_bits=16"};
    const char *ov2[] = {"codegen.numeric=half"};
    const char *ov3[] = {"hardware.dac.range=[0, 10]"};
    const char *ov4[] = {"codegen.coef_bits=24"};
    const char *ov5[] = {"codegen.prefix=Bad-Name"};
    int st;
    st = run_stage(c, casepath, out, ov1, 1);
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "--set codegen.state_bits=16|codegen.state_bits = 16 is too short");
    assert_int_equal(pz_exit_code(st), 2);
    pz_ctx_clear(c);
    st = run_stage(c, casepath, out, ov2, 1);
    assert_status_msg(c, st, PZ_ERR_INPUT, "codegen.numeric = 'half'");
    pz_ctx_clear(c);
    st = run_stage(c, casepath, out, ov3, 1);
    assert_status_msg(c, st, PZ_ERR_INPUT, "hardware.dac.range|symmetric");
    pz_ctx_clear(c);
    st = run_stage(c, casepath, out, ov4, 1);
    assert_status_msg(c, st, PZ_ERR_INPUT, "codegen.coef_bits = 24|16 or 32");
    pz_ctx_clear(c);
    st = run_stage(c, casepath, out, ov5, 1);
    assert_status_msg(c, st, PZ_ERR_INPUT, "codegen.prefix = 'Bad-Name'");
    assert_int_equal(pz_exit_code(st), 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_stage_writes_folder, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_stage_refusals, pz_test_ctx_setup, pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
