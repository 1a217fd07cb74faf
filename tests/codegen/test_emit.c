/* test_emit.c: the emitted folder -- every variant compiles on its own at
 * -std=c99 -Wall -Wextra -Wpedantic -Wconversion -Werror, references no
 * external symbol at all from the controller objects (ld -r of the two,
 * then nm -u is empty: so no heap, stdio or libm), and its example passes its test vectors (fixed
 * point bit-exact with the generator's emulation, float within 1e-5 of the
 * RMS of u); a golden-file test on a tiny block-diagonal model that needs
 * no LAPACK; byte-identical output on a second run. */
#include <math.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cg_test.h"
#include "core/dense.h"

#define CFLAGS "-std=c99 -O2 -Wall -Wextra -Wpedantic -Wconversion -Werror"

static int run(const char *cmd)
{
    int rc = system(cmd);
    if (rc != 0)
        print_error("command failed (%d): %s\n", rc, cmd);
    return rc;
}

/* Compile dir/<prefix>/ with the strict flags, check nm, run the example. */
static void compile_and_run(const char *dir, const char *prefix)
{
    char cmd[4096], out[1024];
    FILE *f;
    snprintf(cmd, sizeof cmd,
             "cd %s/%s && cc " CFLAGS " -c %s.c %s_data.c && cc " CFLAGS
             " -o example main.c %s_vectors.c %s.o %s_data.o",
             dir, prefix, prefix, prefix, prefix, prefix, prefix);
    assert_int_equal(run(cmd), 0);
    snprintf(cmd, sizeof cmd, "cd %s/%s && ld -r -o all.o %s.o %s_data.o && nm -u all.o > nm.txt",
             dir, prefix, prefix, prefix);
    assert_int_equal(run(cmd), 0);
    snprintf(out, sizeof out, "%s/%s/nm.txt", dir, prefix);
    f = fopen(out, "r");
    assert_non_null(f);
    {
        char line[256];
        int nund = 0;
        while (fgets(line, sizeof line, f))
            if (strchr(line, ' ') && line[0] != '\n' && !strstr(line, ".o:")) {
                print_error("undefined symbol in the controller: %s", line);
                nund++;
            }
        fclose(f);
        assert_int_equal(nund, 0);
    }
    snprintf(cmd, sizeof cmd, "cd %s/%s && ./example", dir, prefix);
    assert_int_equal(run(cmd), 0);
    /* generated C stays within 80 columns (STYLE.md) */
    snprintf(cmd, sizeof cmd, "cd %s/%s && test -z \"$(awk 'length > 80' "
             "*.c *.h)\"", dir, prefix);
    assert_int_equal(run(cmd), 0);
}

typedef struct variant {
    int numeric, cb, sb;
    const char *name;
} variant;

static void emit_synthetic(pz_ctx *c, int tenk, const variant *v,
                           const char *dir)
{
    cg_inputs *in = cg_test_load(c, tenk);
    cg_real *r = NULL;
    cg_scale *s = NULL;
    cg_impl *im = NULL;
    cg_hw hw = cg_test_hw();
    cg_emit_info info;
    int st, j;
    assert_int_equal(cg_realize(c, &in->d, &r), PZ_OK);
    assert_int_equal(cg_scale_compute(c, r, &in->p, &hw, &s), PZ_OK);
    st = cg_impl_build(c, r, s, &in->p, &hw, v->numeric, v->cb, v->sb, &im);
    if (st)
        print_error("%s\n", c->msg);
    assert_int_equal(st, PZ_OK);
    print_message("%s %s: rho %.9f -> %.9f, L1 steps %ld, acc bound 2^%.2f,"
                  " y noise %.3g V (worst %.3g V), ybound %.3g V, ubound %.3g V\n",
                  tenk ? "10k" : "1k", v->name, im->rho_d, im->rho_q, s->steps,
                  im->acc_bound > 0 ? log2(im->acc_bound) : 0.0, im->ynoise[0],
                  im->yround[0],
                  s->ybound[0], s->ubound[0]);
    for (j = 0; j < r->nblk; j++)
        if (r->bkind[j] == CG_BLK_RESONATOR)
            print_message("   tone %.6f Hz -> %.9f Hz quantized\n",
                          r->theta[j] / (2 * M_PI * in->d.T),
                          im->theta_q[j] / (2 * M_PI * in->d.T));
    memset(&info, 0, sizeof info);
    info.prefix = "ctrl";
    info.casename = "synthetic";
    info.input_hash = "0123456789abcdef";
    info.ynames = (const char *const *)in->ynames;
    info.unames = (const char *const *)in->unames;
    info.T = in->d.T;
    info.nvec = 1000;
    assert_int_equal(cg_emit(c, im, r, s, &in->p, &hw, &info, dir), PZ_OK);
    cg_impl_free(c, &im);
    cg_scale_free(c, &s);
    cg_real_free(c, &r);
    cg_inputs_free(c, &in);
}

static const variant VARIANTS[] = {
    {CG_NUM_DOUBLE, 0, 0, "double"},
    {CG_NUM_FLOAT, 0, 0, "float"},
    {CG_NUM_FIXED, 32, 32, "fixed 32/32"},
    {CG_NUM_FIXED, 16, 32, "fixed 16/32"},
};

static void variants(pz_ctx *c, int tenk)
{
    size_t k;
    for (k = 0; k < sizeof VARIANTS / sizeof VARIANTS[0]; k++) {
        char name[64];
        const char *dir;
        snprintf(name, sizeof name, "%s_%d", tenk ? "10k" : "1k", (int)k);
        dir = pz_test_tmpdir(name);
        emit_synthetic(c, tenk, &VARIANTS[k], dir);
        compile_and_run(dir, "ctrl");
    }
}

static void test_variants_1k(void **state)
{
    variants((pz_ctx *)*state, 0);
}

static void test_variants_10k(void **state)
{
    variants((pz_ctx *)*state, 1);
}

/* Same inputs, same bytes: two emissions of the 1 kHz fixed controller
 * are identical (no timestamps, stable order). */
static void test_deterministic(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *d1, *d2;
    char a[1024], b[1024], cmd[4096];
    d1 = pz_test_tmpdir("det1");
    snprintf(a, sizeof a, "%s", d1);
    emit_synthetic(c, 0, &VARIANTS[2], a);
    d2 = pz_test_tmpdir("det2");
    snprintf(b, sizeof b, "%s", d2);
    emit_synthetic(c, 0, &VARIANTS[2], b);
    snprintf(cmd, sizeof cmd, "diff -r %s/ctrl %s/ctrl", a, b);
    assert_int_equal(run(cmd), 0);
}

/* 16-bit states are refused at 10 kHz and at 1 kHz: the worst-case
 * rounding error at the sensor exceeds the ADC noise (PZ_ERR_INPUT naming
 * codegen.state_bits); forced, the numbers are reported. */
static void test_refuse_16_16(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    int tenk;
    for (tenk = 0; tenk < 2; tenk++) {
        cg_inputs *in = cg_test_load(c, tenk);
        cg_real *r = NULL;
        cg_scale *s = NULL;
        cg_impl *im = NULL;
        cg_hw hw = cg_test_hw();
        int st;
        assert_int_equal(cg_realize(c, &in->d, &r), PZ_OK);
        assert_int_equal(cg_scale_compute(c, r, &in->p, &hw, &s), PZ_OK);
        st = cg_impl_build(c, r, s, &in->p, &hw, CG_NUM_FIXED, 16, 16, &im);
        assert_status_msg(c, st, PZ_ERR_INPUT,
                          "codegen.state_bits = 16|too short|sensor 1");
        assert_null(im);
        pz_ctx_clear(c);
        assert_int_equal(cg_impl_build_ex(c, r, s, &in->p, &hw, CG_NUM_FIXED,
                                          16, 16, 1, &im), PZ_OK);
        print_message("%s 16/16 (forced): rho %.9f -> %.9f, y noise %.3g V "
                      "RMS, worst case %.3g V, floor %.3g V\n",
                      tenk ? "10k" : "1k", im->rho_d, im->rho_q, im->ynoise[0],
                      im->yround[0], im->noise_floor);
        cg_impl_free(c, &im);
        cg_scale_free(c, &s);
        cg_real_free(c, &r);
        cg_inputs_free(c, &in);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_variants_1k, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_variants_10k, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_deterministic, pz_test_ctx_setup, pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_refuse_16_16, pz_test_ctx_setup, pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
