/* test_funnel.c: the design stage's acceptance on the funnel (issue 5,
 * "What it must show"): fe and reduce run once on meshes/funnel/funnel.yaml
 * with the built command (PZ_BINARY_DIR/bin/piezoshell) into a temporary
 * folder, then the design stage with --set overrides of the design section:
 *  - the paper's two designs (additional dynamics at f1: order 8,
 *    Q = I(8x8); at f1, f2, f3: order 12, Q = I(12x12); R = 10), each with
 *    the rotation-block and the companion internal model: exit 0, the
 *    manifest's order, a stabilizing gain (LQ and plant-plus-controller
 *    spectral radius < 1), residual and condition estimate reported;
 *  - the internal model works: analysis.yaml's closed/open-loop ratio of
 *    the disturbance-to-sensor response at each design tone below 1e-6 for
 *    the rotation designs;
 *  - sampling at 1 kHz and 10 kHz with rotation blocks: relative DARE
 *    residual at most 1e-10.
 * design.truth_check=warn throughout: whether the gain spills over on the
 * 25-mode truth model is not what this test is about (test_truth.c and the
 * funnel README cover it).  Skipped (77) when the command is not built. */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/yaml.h"

static char g_bin[1024];
static char g_case[1024];
static char g_out[1024];
static char g_log[1024];

typedef struct {
    const char *name;     /* names the design in assert messages */
    const char *im;       /* internal_model */
    const char *freqs;    /* design.frequencies */
    int ntones;
    const char *T;        /* design.T */
    double Tval;
    long nx_ctrl;         /* n = 6 plant states + 2 per tone (one output) */
} design_case;

/* the paper's designs (f1 = 9.573, f2 = 23.333, f3 = 31.439 Hz, the
 * funnel's calibrated modes 1, 2, 4) and the 10 kHz rotation designs */
static const design_case designs[] = {
    {"order 8 rotation 1 kHz", "rotation", "[9.573]", 1, "1.0e-3", 1e-3, 8},
    {"order 8 companion 1 kHz", "companion", "[9.573]", 1, "1.0e-3", 1e-3,
     8},
    {"order 12 rotation 1 kHz", "rotation", "[9.573, 23.333, 31.439]", 3,
     "1.0e-3", 1e-3, 12},
    {"order 12 companion 1 kHz", "companion", "[9.573, 23.333, 31.439]", 3,
     "1.0e-3", 1e-3, 12},
    {"order 8 rotation 10 kHz", "rotation", "[9.573]", 1, "1.0e-4", 1e-4, 8},
    {"order 12 rotation 10 kHz", "rotation", "[9.573, 23.333, 31.439]", 3,
     "1.0e-4", 1e-4, 12},
};
static const double tones[3] = {9.573, 23.333, 31.439};

static int run_cmd(const char *cmd)
{
    int st = system(cmd);
    if (st == -1 || !WIFEXITED(st)) return -1;
    return WEXITSTATUS(st);
}

static void print_log(void)
{
    FILE *f = fopen(g_log, "r");
    char line[1024];
    if (f == NULL) return;
    while (fgets(line, sizeof(line), f) != NULL) print_error("  %s", line);
    fclose(f);
}

/* fe and reduce once, for every test of the group */
static int group_setup(void **state)
{
    const char *bin = getenv("PZ_BINARY_DIR");
    const char *dir;
    char cmd[10000];
    int rc;
    (void)state;
    if (bin == NULL) return -1;
    snprintf(g_bin, sizeof(g_bin), "%s/bin/piezoshell", bin);
    if (access(g_bin, X_OK) != 0) exit(77);
    snprintf(g_case, sizeof(g_case), "%s",
             pz_test_src("meshes/funnel/funnel.yaml"));
    dir = pz_test_tmpdir("funnel");
    snprintf(g_out, sizeof(g_out), "%s/out", dir);
    snprintf(g_log, sizeof(g_log), "%s/log.txt", dir);
    snprintf(cmd, sizeof(cmd),
             "'%s' -q fe '%s' -o '%s' >'%s' 2>&1 && "
             "'%s' -q reduce '%s' -o '%s' >>'%s' 2>&1",
             g_bin, g_case, g_out, g_log, g_bin, g_case, g_out, g_log);
    rc = run_cmd(cmd);
    if (rc != 0) {
        print_error("funnel fe/reduce: exit %d\n", rc);
        print_log();
        return -1;
    }
    return 0;
}

static double num(const pz_ynode *root, const char *dotted, const char *who)
{
    const pz_ynode *n = pz_ynode_at(root, dotted);
    char *end = NULL;
    double v;
    if (n == NULL || n->kind != PZ_Y_SCALAR) {
        print_error("%s: %s missing\n", who, dotted);
        fail();
    }
    v = strtod(n->str, &end);
    if (end == n->str || *end != '\0' || !isfinite(v)) {
        print_error("%s: %s = '%s' is not a finite number\n", who, dotted,
                    n->str);
        fail();
    }
    return v;
}

static void check(int ok, const char *who, const char *what, double v)
{
    if (!ok) {
        print_error("%s: %s (value %.6g)\n", who, what, v);
        fail();
    }
}

/* run the design stage for d, then check its manifest and analysis */
static void run_design(pz_ctx *c, const design_case *d)
{
    char cmd[10000], path[1200];
    pz_ydoc *man = NULL, *ana = NULL;
    const pz_ynode *data, *n, *att;
    double v;
    int rc, i, j, rot = strcmp(d->im, "rotation") == 0;
    snprintf(cmd, sizeof(cmd),
             "'%s' -q design '%s' -o '%s' --force "
             "--set design.internal_model=%s --set 'design.frequencies=%s' "
             "--set design.T=%s --set design.Q=identity --set design.R=10 "
             "--set design.truth_check=warn >'%s' 2>&1",
             g_bin, g_case, g_out, d->im, d->freqs, d->T, g_log);
    rc = run_cmd(cmd);
    if (rc != 0) {
        print_error("%s: piezoshell design exit %d\n", d->name, rc);
        print_log();
    }
    assert_int_equal(rc, 0);
    snprintf(path, sizeof(path), "%s/design/manifest.yaml", g_out);
    assert_int_equal(pz_yaml_load_file(c, path, &man), PZ_OK);
    data = pz_ymap_get(man->root, "data");
    assert_non_null(data);
    /* the design asked for */
    n = pz_ymap_get(data, "internal_model");
    check(n != NULL && strcmp(n->str, d->im) == 0, d->name,
          "data.internal_model differs", 0);
    v = num(data, "T", d->name);
    check(v == d->Tval, d->name, "data.T differs", v);
    n = pz_ymap_get(data, "frequencies");
    check(n != NULL && n->n == d->ntones, d->name,
          "data.frequencies count", n ? n->n : -1);
    /* order: 6 plant states + 2 per tone */
    v = num(data, "nx_plant", d->name);
    check(v == 6, d->name, "data.nx_plant != 6", v);
    v = num(data, "nx_ctrl", d->name);
    check(v == (double)d->nx_ctrl, d->name, "data.nx_ctrl != design order",
          v);
    /* the paper's weights */
    n = pz_ynode_at(data, "lq.Q");
    check(n != NULL && strcmp(n->str, "identity") == 0, d->name,
          "lq.Q is not identity", 0);
    v = num(data, "lq.R", d->name);
    check(v == 10, d->name, "lq.R != 10", v);
    /* stabilizing, residual and condition reported */
    v = num(data, "lq.spectral_radius", d->name);
    check(v > 0 && v < 1, d->name, "lq.spectral_radius not < 1", v);
    v = num(data, "closed_loop.spectral_radius", d->name);
    check(v > 0 && v < 1, d->name, "closed_loop.spectral_radius not < 1", v);
    v = num(data, "lq.residual", d->name);
    check(v >= 0, d->name, "lq.residual negative", v);
    /* issue 5: relative residual at most 1e-10 with rotation blocks at 1
     * and 10 kHz */
    if (rot) check(v <= 1e-10, d->name, "lq.residual > 1e-10", v);
    v = num(data, "lq.cond", d->name);
    check(v >= 1, d->name, "lq.cond < 1", v);
    v = num(data, "kalman.residual", d->name);
    check(v >= 0 && v <= 1e-10, d->name, "kalman.residual > 1e-10", v);
    v = num(data, "kalman.spectral_radius", d->name);
    check(v > 0 && v < 1, d->name, "kalman.spectral_radius not < 1", v);
    /* the internal model: disturbance -> sensor at each tone, closed loop
     * (with the estimator) below 1e-6 of open loop */
    if (rot) {
        snprintf(path, sizeof(path), "%s/design/analysis.yaml", g_out);
        assert_int_equal(pz_yaml_load_file(c, path, &ana), PZ_OK);
        att = pz_ymap_get(ana->root, "attenuation");
        check(att != NULL && att->kind == PZ_Y_SEQ, d->name,
              "analysis.yaml has no attenuation list", 0);
        for (i = 0; i < d->ntones; i++) {
            int found = 0;
            for (j = 0; j < att->n; j++) {
                const pz_ynode *e = att->vals[j];
                double f = num(e, "freq_hz", d->name), ol, cl;
                char what[128];
                if (fabs(f - tones[i]) > 1e-9) continue;
                found++;
                ol = num(e, "open_loop", d->name);
                cl = num(e, "closed_loop", d->name);
                snprintf(what, sizeof(what),
                         "closed/open loop at %.3f Hz not < 1e-6", tones[i]);
                check(ol > 0 && cl / ol < 1e-6, d->name, what, cl / ol);
                check(num(e, "ratio", d->name) < 1e-6, d->name, what,
                      num(e, "ratio", d->name));
            }
            check(found > 0, d->name, "a tone is missing from attenuation",
                  tones[i]);
        }
        pz_ydoc_free(c, &ana);
    }
    pz_ydoc_free(c, &man);
}

static void test_funnel_paper(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    size_t i;
    for (i = 0; i < 4; i++) run_design(c, &designs[i]);
}

static void test_funnel_rates(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    size_t i;
    for (i = 4; i < sizeof(designs) / sizeof(designs[0]); i++)
        run_design(c, &designs[i]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_funnel_paper, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_funnel_rates, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
    };
    return cmocka_run_group_tests(tests, group_setup, NULL);
}
