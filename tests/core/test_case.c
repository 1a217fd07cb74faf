/* test_case.c: the case file, overrides, key registry and getters
 * (core/case.h).
 *
 * The registry below is a test table shaped like the stages' (fe, design,
 * sim; codegen deliberately not registered, to test "not checked").  The
 * sample files are in tests/data/case/; positions in the assertions are
 * counted by hand in those files (1-based line:column of the key or value
 * at fault).  Every refusal asserts the status, the words and the
 * position; the k-th allocation failure loop covers load + check + getters.
 */
#include "pz_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/case.h"

static const pz_keydef fe_keys[] = {
    {"mesh", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1, "mesh file"},
    {"materials.*.type", PZ_KEY_STRING, "", "isotropic", 0, 0, 0, 0, "kind"},
    {"materials.*.E", PZ_KEY_REAL, "Pa", NULL, 0, 0, 1, 1, "Young"},
    {"materials.*.nu", PZ_KEY_REAL, "", "0.3", -1, 0.5, 0, 0, "Poisson"},
    {"materials.*.rho", PZ_KEY_REAL, "kg/m^3", NULL, 0, HUGE_VAL, 1, 1,
     "density"},
};
static const pz_keydef design_keys[] = {
    {"design.T", PZ_KEY_REAL, "s", NULL, 0, 0, 1, 1, "sample time"},
    {"design.R", PZ_KEY_REAL, "V^-2", "1", 0, 0, 1, 0, "input weight"},
    {"design.frequencies", PZ_KEY_REALS, "Hz", "[]", 0, HUGE_VAL, 0, 0,
     "tones"},
    {"design.actuators", PZ_KEY_STRINGS, "", NULL, 0, 0, 0, 0, "channels"},
    {"design.Q", PZ_KEY_ANY, "", "identity", 0, 0, 0, 0, "state weight"},
    {"design.enabled", PZ_KEY_BOOL, "", "true", 0, 0, 0, 0, "on"},
    {"design.modes", PZ_KEY_INT, "", "3", 1, 1000, 0, 0, "modes"},
    {"design.method", PZ_KEY_STRING, "", "lq", 0, 0, 0, 0, "method"},
};
static const pz_keydef sim_keys[] = {
    {"sim.duration", PZ_KEY_REAL, "s", "10", 0, 0, 1, 0, "length"},
    {"sim.excitation", PZ_KEY_LIST, "", NULL, 0, 0, 0, 0, "tones"},
    {"sim.excitation.[]", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "one tone"},
    {"sim.excitation.[].sine", PZ_KEY_REAL, "Hz", NULL, 0, 0, 1, 1, "f"},
    {"sim.excitation.[].amplitude", PZ_KEY_REAL, "N", "1", 0, HUGE_VAL, 0, 0,
     "amplitude"},
};
#define NDEFS(t) ((int)(sizeof(t) / sizeof((t)[0])))

static pz_registry *make_registry(pz_ctx *c)
{
    pz_registry *r = NULL;
    assert_int_equal(pz_registry_new(c, &r), PZ_OK);
    assert_int_equal(pz_registry_add(c, r, "fe", fe_keys, NDEFS(fe_keys)),
                     PZ_OK);
    assert_int_equal(pz_registry_add(c, r, "design", design_keys,
                                     NDEFS(design_keys)), PZ_OK);
    assert_int_equal(pz_registry_add(c, r, "sim", sim_keys, NDEFS(sim_keys)),
                     PZ_OK);
    return r;
}

static const char *data(const char *name)
{
    static char buf[4096];
    char rel[256];
    snprintf(rel, sizeof(rel), "tests/data/case/%s", name);
    snprintf(buf, sizeof(buf), "%s", pz_test_src(rel));
    return buf;
}

/* Write text to a fresh case file in the test's tmp folder. */
static const char *tmp_case(const char *text)
{
    static char path[4200];
    snprintf(path, sizeof(path), "%s/case.yaml", pz_test_tmpdir("case"));
    pz_test_write(path, text);
    return path;
}

/* Load (with overrides) and check; returns the check's status. */
static int load_check(pz_ctx *c, const char *path, const char *const *ov,
                      int nov, pz_case **cs, pz_registry **r)
{
    int st = pz_case_load(c, path, ov, nov, cs);
    *r = NULL;
    if (st != PZ_OK) return st;
    *r = make_registry(c);
    return pz_case_check(c, *cs, *r);
}

static void case_expect(pz_ctx *c, const char *path, const char *const *ov,
                         int nov, int want, const char *words)
{
    pz_case *cs = NULL;
    pz_registry *r = NULL;
    int st = load_check(c, path, ov, nov, &cs, &r);
    assert_status_msg(c, st, want, words);
    pz_case_free(c, &cs);
    pz_registry_free(c, &r);
    pz_ctx_clear(c);
}

static void test_owner(void **state)
{
    (void)state;
    assert_string_equal(pz_section_owner("design"), "design");
    assert_string_equal(pz_section_owner("materials"), "fe");
    assert_string_equal(pz_section_owner("static"), "fe");
    assert_string_equal(pz_section_owner("damping"), "fe");
    assert_string_equal(pz_section_owner("measurements"), "fe");
    assert_string_equal(pz_section_owner("calibrate"), "reduce");
    assert_string_equal(pz_section_owner("hardware"), "codegen");
    assert_string_equal(pz_section_owner("codegen"), "codegen");
    assert_string_equal(pz_section_owner("deploy"), "sim");
    assert_string_equal(pz_section_owner("name"), "");
    assert_string_equal(pz_section_owner("description"), "");
    assert_null(pz_section_owner("desing"));
    assert_null(pz_section_owner(NULL));
}

static void test_edit_distance(void **state)
{
    (void)state;
    /* textbook values: kitten -> sitting is 3 (two substitutions, one
     * insertion) */
    assert_int_equal(pz_edit_distance("kitten", "sitting"), 3);
    assert_int_equal(pz_edit_distance("", "abc"), 3);
    assert_int_equal(pz_edit_distance("abc", ""), 3);
    assert_int_equal(pz_edit_distance("design", "design"), 0);
    assert_int_equal(pz_edit_distance("desing", "design"), 2);
    assert_int_equal(pz_edit_distance("Rr", "R"), 1);
}

static void test_good(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_case *cs = NULL;
    pz_registry *r = NULL;
    double v = 0, *f = NULL;
    long l = 0;
    int b = 0, n = 0, st;
    const char *s = NULL;
    char w[512], *p;
    st = load_check(c, data("good.yaml"), NULL, 0, &cs, &r);
    if (st != PZ_OK) fail_msg("%s", c->msg);
    /* codegen is not registered: its two sections are not checked */
    assert_non_null(strstr(c->warnings, "section 'codegen' (line 25) not "
                           "checked: the codegen stage is not built"));
    assert_non_null(strstr(c->warnings, "section 'hardware' (line 26) not "
                           "checked: the codegen stage is not built"));
    assert_int_equal(c->status, PZ_WARNING);
    assert_string_equal(cs->name, "good");
    assert_non_null(strstr(cs->dir, "tests/data/case"));
    assert_int_equal(pz_case_real(c, cs, "design.T", &v), PZ_OK);
    assert_close(v, 1.0e-3, 0, 0);
    assert_int_equal(pz_case_real(c, cs, "design.R", &v), PZ_OK);
    assert_close(v, 10, 0, 0);
    assert_int_equal(pz_case_reals(c, cs, "design.frequencies", &f, &n),
                     PZ_OK);
    assert_int_equal(n, 3);
    assert_close(f[2], 31.439, 0, 0);
    pz_free(c, f);
    assert_int_equal(pz_case_int(c, cs, "design.modes", &l), PZ_OK);
    assert_int_equal(l, 3);                                 /* default */
    assert_int_equal(pz_case_real(c, cs, "design.modes", &v), PZ_OK);
    assert_close(v, 3, 0, 0);
    assert_int_equal(pz_case_bool(c, cs, "design.enabled", &b), PZ_OK);
    assert_int_equal(b, 1);
    assert_int_equal(pz_case_string(c, cs, "design.method", &s), PZ_OK);
    assert_string_equal(s, "lq");                           /* default */
    assert_int_equal(pz_case_string(c, cs, "mesh", &s), PZ_OK);
    assert_string_equal(s, "plate.geo");
    assert_int_equal(pz_case_real(c, cs, "materials.gfrp.E", &v), PZ_OK);
    assert_close(v, 20.0e9, 0, 0);
    assert_int_equal(pz_case_real(c, cs, "materials.steel.nu", &v), PZ_OK);
    assert_close(v, 0.29, 0, 0);
    assert_int_equal(pz_case_string(c, cs, "materials.steel.type", &s),
                     PZ_OK);
    assert_string_equal(s, "isotropic");
    assert_int_equal(pz_case_real(c, cs, "sim.excitation.0.sine", &v), PZ_OK);
    assert_close(v, 9.573, 0, 0);
    assert_int_equal(pz_case_real(c, cs, "sim.excitation.1.amplitude", &v),
                     PZ_OK);
    assert_close(v, 1.0, 0, 0);                             /* default */
    assert_int_equal(pz_case_reals(c, cs, "design.frequencies", &f, &n),
                     PZ_OK);
    pz_free(c, f);
    assert_string_equal(pz_case_node(cs, "design.Q")->str, "identity");
    assert_null(pz_case_node(cs, "design.nothing"));
    pz_case_where(cs, "design.R", w, sizeof(w));
    assert_non_null(strstr(w, "good.yaml:15:6"));
    pz_case_where(cs, "design.nothing", w, sizeof(w));  /* the section */
    assert_non_null(strstr(w, "good.yaml:14:3"));
    p = pz_case_resolve(c, cs, "plate.geo");
    assert_non_null(strstr(p, "tests/data/case/plate.geo"));
    pz_free(c, p);
    p = pz_case_resolve(c, cs, "/abs/x.msh");
    assert_string_equal(p, "/abs/x.msh");
    pz_free(c, p);
    pz_case_free(c, &cs);
    pz_registry_free(c, &r);
    assert_null(cs);
    assert_null(r);
}

static void test_bad_files(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    case_expect(c, data("unknown_key.yaml"), NULL, 0, PZ_ERR_INPUT,
                 "unknown_key.yaml:4:3: unknown key 'design.Rr' in section "
                 "'design'; did you mean 'R'?");
    case_expect(c, data("unknown_section.yaml"), NULL, 0, PZ_ERR_INPUT,
                 "unknown_section.yaml:2:1: unknown section 'desing'; did "
                 "you mean 'design'?");
    case_expect(c, data("wrong_type.yaml"), NULL, 0, PZ_ERR_INPUT,
                 "wrong_type.yaml:4:6: design.R must be a number, not "
                 "'ten'");
    case_expect(c, data("out_of_range.yaml"), NULL, 0, PZ_ERR_INPUT,
                 "out_of_range.yaml:4:6: design.R = -1 is out of range: "
                 "must be > 0");
    case_expect(c, data("missing_required.yaml"), NULL, 0, PZ_ERR_INPUT,
                 "missing_required.yaml:2:1: missing required key "
                 "'design.T'");
    case_expect(c, data("duplicate_key.yaml"), NULL, 0, PZ_ERR_INPUT,
                 "duplicate_key.yaml:5:3: duplicate key 'T' (first at line "
                 "3 column 3)");
    case_expect(c, data("alias.yaml"), NULL, 0, PZ_ERR_INPUT,
                 "alias.yaml:3:6: anchors (&t) are not supported");
    case_expect(c, tmp_case("mesh: m\ndesign:\n  T: 1\n  R: *t\n"), NULL, 0,
                PZ_ERR_INPUT,
                "case.yaml:4:6: aliases (*t) are not supported");
    case_expect(c, data("tab.yaml"), NULL, 0, PZ_ERR_INPUT,
                 "tab.yaml:3:1: found character that cannot start any "
                 "token (a tab");
    case_expect(c, data("syntax.yaml"), NULL, 0, PZ_ERR_INPUT,
                 "syntax.yaml:3:1: did not find expected ',' or ']'|line 2 "
                 "column 24");
    case_expect(c, data("no_such_file.yaml"), NULL, 0, PZ_ERR_INPUT,
                 "no_such_file.yaml: cannot open");
}

/* Inline cases: each type and structure error with its position. */
static void test_types(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    case_expect(c, tmp_case("mesh: m\ndesign: {T: 1, modes: 2.5}\n"), NULL,
                 0, PZ_ERR_INPUT,
                 "case.yaml:2:23: design.modes must be an integer, not "
                 "'2.5'");
    case_expect(c, tmp_case("mesh: m\ndesign: {T: 1, modes: 0}\n"), NULL, 0,
                 PZ_ERR_INPUT,
                 "case.yaml:2:23: design.modes = 0 is out of range: must be "
                 "in [1, 1000]");
    case_expect(c, tmp_case("mesh: m\ndesign: {T: 1, enabled: maybe}\n"),
                 NULL, 0, PZ_ERR_INPUT,
                 "case.yaml:2:25: design.enabled must be true or false, not "
                 "'maybe'");
    case_expect(c, tmp_case("mesh: m\ndesign: {T: \"1\"}\n"), NULL, 0,
                 PZ_ERR_INPUT,
                 "case.yaml:2:13: design.T must be a number, not the quoted "
                 "string");
    case_expect(c, tmp_case("mesh: m\ndesign:\n  T: 1\n"
                             "  frequencies: [1, -3]\n"), NULL, 0,
                 PZ_ERR_INPUT,
                 "case.yaml:4:20: design.frequencies[1] = -3 is out of "
                 "range: must be >= 0");
    case_expect(c, tmp_case("mesh: m\ndesign:\n  T: 1\n"
                             "  frequencies: 5\n"), NULL, 0, PZ_ERR_INPUT,
                 "case.yaml:4:16: design.frequencies must be a sequence of "
                 "numbers, not a scalar");
    case_expect(c, tmp_case("mesh: m\ndesign:\n  T: 1\n"
                             "  actuators: [A1, {x: 1}]\n"), NULL, 0,
                 PZ_ERR_INPUT,
                 "case.yaml:4:19: design.actuators[1] must be a string, not "
                 "a mapping");
    case_expect(c, tmp_case("mesh: m\ndesign:\n  T:\n"), NULL, 0,
                 PZ_ERR_INPUT, "case.yaml:3:5: design.T has no value");
    case_expect(c, tmp_case("mesh: [a]\n"), NULL, 0, PZ_ERR_INPUT,
                 "case.yaml:1:7: mesh must be a string, not a sequence");
    case_expect(c, tmp_case("mesh: m\nmaterials: 5\n"), NULL, 0,
                 PZ_ERR_INPUT,
                 "case.yaml:2:12: materials must be a mapping, not a "
                 "scalar");
    case_expect(c, tmp_case("mesh: m\nmaterials:\n  steel:\n    E: 2e11\n"
                             "    nu: 0.6\n    rho: 7850\n"), NULL, 0,
                 PZ_ERR_INPUT,
                 "case.yaml:5:9: materials.steel.nu = 0.6 is out of range: "
                 "must be in [-1, 0.5]");
    case_expect(c, tmp_case("mesh: m\nmaterials:\n  steel:\n    E: 2e11\n"),
                 NULL, 0, PZ_ERR_INPUT,
                 "case.yaml:3:3: missing required key 'materials.steel.rho'");
    case_expect(c, tmp_case("mesh: m\nmaterials:\n  steel:\n    E: 2e11\n"
                             "    rho: 7850\n    Youngs: 1\n"), NULL, 0,
                 PZ_ERR_INPUT,
                 "case.yaml:6:5: unknown key 'materials.steel.Youngs' in "
                 "section 'materials'; known keys here: type, E, nu, rho");
    case_expect(c, tmp_case("mesh: m\nmaterials:\n  st.eel: {E: 1}\n"),
                 NULL, 0, PZ_ERR_INPUT,
                 "case.yaml:3:3: key 'st.eel' contains '.'");
    case_expect(c, tmp_case("mesh: m\nsim:\n  excitation:\n"
                             "    - {sin: 5}\n"), NULL, 0, PZ_ERR_INPUT,
                 "case.yaml:4:8: unknown key 'sim.excitation[0].sin' in "
                 "section 'sim'; did you mean 'sine'?");
    case_expect(c, tmp_case("mesh: m\nsim:\n  excitation:\n"
                             "    - sine: 5\n    - amplitude: 2\n"), NULL, 0,
                 PZ_ERR_INPUT,
                 "case.yaml:5:7: missing required key "
                 "'sim.excitation[1].sine'");
    case_expect(c, tmp_case("mesh: m\nsim:\n  excitation: {sine: 1}\n"),
                 NULL, 0, PZ_ERR_INPUT,
                 "case.yaml:3:15: sim.excitation must be a sequence, not a "
                 "mapping");
    case_expect(c, tmp_case("design: {T: 1}\n"), NULL, 0, PZ_ERR_INPUT,
                 "case.yaml: missing required section 'mesh'");
    case_expect(c, tmp_case("name: {a: 1}\nmesh: m\n"), NULL, 0,
                 PZ_ERR_INPUT,
                 "case.yaml:1:7: name must be a scalar, not a mapping");
    case_expect(c, tmp_case("- mesh\n"), NULL, 0, PZ_ERR_INPUT,
                 "case.yaml:1:1: a case file is a mapping of sections, not a "
                 "sequence");
}

static void test_unchecked_sections(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_case *cs = NULL;
    pz_registry *r = NULL;
    /* deploy belongs to sim (registered, declares nothing there); codegen
     * is not built; their content is not looked at */
    int st = load_check(c, tmp_case("mesh: m\ncodegen: {anything: [1]}\n"
                                    "deploy: {x: 1}\nreduce: 5\n"),
                        NULL, 0, &cs, &r);
    assert_int_equal(st, PZ_OK);
    assert_non_null(strstr(c->warnings, "section 'codegen' (line 2) not "
                           "checked: the codegen stage is not built"));
    assert_non_null(strstr(c->warnings, "section 'reduce' (line 4) not "
                           "checked: the reduce stage is not built"));
    assert_non_null(strstr(c->warnings, "section 'deploy' (line 3) not "
                           "checked: the sim stage declares no keys in it"));
    pz_case_free(c, &cs);
    pz_registry_free(c, &r);
}

static void test_overrides(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_case *cs = NULL;
    pz_registry *r = NULL;
    const char *ov[] = {"design.R=5", "design.frequencies=[1, 2.5]",
                        "sim.excitation.0.sine=7", "materials.new.E=1",
                        "materials.new.rho=2", "description=x=y"};
    double v = 0, *f = NULL;
    int n = 0, st;
    char w[512];
    st = load_check(c, data("good.yaml"), ov, 6, &cs, &r);
    if (st != PZ_OK) fail_msg("%s", c->msg);
    assert_int_equal(cs->noverrides, 6);
    assert_string_equal(cs->overrides[0], "design.R=5");
    assert_string_equal(cs->origins[0], "--set design.R=5");
    assert_int_equal(pz_case_real(c, cs, "design.R", &v), PZ_OK);
    assert_close(v, 5, 0, 0);
    assert_string_equal(pz_case_where(cs, "design.R", w, sizeof(w)),
                        "--set design.R=5");
    assert_int_equal(pz_case_reals(c, cs, "design.frequencies", &f, &n),
                     PZ_OK);
    assert_int_equal(n, 2);
    assert_close(f[1], 2.5, 0, 0);
    pz_free(c, f);
    assert_int_equal(pz_case_real(c, cs, "sim.excitation.0.sine", &v), PZ_OK);
    assert_close(v, 7, 0, 0);
    assert_int_equal(pz_case_real(c, cs, "materials.new.rho", &v), PZ_OK);
    assert_close(v, 2, 0, 0);
    assert_int_equal(pz_case_node(cs, "materials")->n, 3);
    assert_ptr_equal(pz_case_node(cs, "materials.new")->origin,
                     cs->origins[3]);
    assert_string_equal(pz_case_node(cs, "description")->str, "x=y");
    /* the key stays where the file had it */
    assert_string_equal(pz_case_node(cs, "design")->keys[1]->str, "R");
    pz_case_free(c, &cs);
    pz_registry_free(c, &r);
}

static void test_override_errors(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    const char *good = data("good.yaml");
    const char *o1[] = {"design.R=-1"};
    const char *o2[] = {"design.R"};
    const char *o3[] = {"=5"};
    const char *o4[] = {"design..R=1"};
    const char *o5[] = {"mesh.x=1"};
    const char *o6[] = {"design.R=[1,"};
    const char *o7[] = {"design.Rr=1"};
    const char *o8[] = {"sim.excitation.5.sine=1"};
    const char *o9[] = {"design.R={a: 1}"};
    const char *o10[] = {"design.new.deep=3"};
    case_expect(c, good, o1, 1, PZ_ERR_INPUT,
                 "--set design.R=-1: design.R = -1 is out of range: must be "
                 "> 0");
    case_expect(c, good, o2, 1, PZ_ERR_INPUT,
                 "--set design.R: no '=' (write --set section.key=value)");
    case_expect(c, good, o3, 1, PZ_ERR_INPUT, "--set =5: empty key");
    case_expect(c, good, o4, 1, PZ_ERR_INPUT,
                 "--set design..R=1: empty component in key 'design..R'");
    case_expect(c, good, o5, 1, PZ_ERR_INPUT,
                 "--set mesh.x=1: 'mesh' is not a mapping (|good.yaml:5:7)");
    case_expect(c, good, o6, 1, PZ_ERR_INPUT,
                 "--set design.R=[1,: |(at the end of the value)");
    case_expect(c, good, o7, 1, PZ_ERR_INPUT,
                 "--set design.Rr=1: unknown key 'design.Rr' in section "
                 "'design'; did you mean 'R'?");
    case_expect(c, good, o8, 1, PZ_ERR_INPUT,
                 "--set sim.excitation.5.sine=1: 'sim.excitation' has no "
                 "item 5 (|good.yaml:23:5)");
    case_expect(c, good, o9, 1, PZ_ERR_INPUT,
                 "--set design.R={a: 1}: design.R must be a number, not a "
                 "mapping");
    case_expect(c, good, o10, 1, PZ_ERR_INPUT,
                 "--set design.new.deep=3: unknown key 'design.new'");
}

static void test_getter_errors(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_case *cs = NULL;
    pz_registry *r = NULL;
    double v;
    long l;
    const char *s;
    int st = pz_case_load(c, tmp_case("mesh: m\nsim: {duration: 2}\n"), NULL,
                          0, &cs);
    assert_int_equal(st, PZ_OK);
    st = pz_case_real(c, cs, "design.T", &v);
    assert_status_msg(c, st, PZ_ERR_INTERNAL, "call pz_case_check first");
    pz_ctx_clear(c);
    r = make_registry(c);
    assert_int_equal(pz_case_check(c, cs, r), PZ_OK);
    st = pz_case_real(c, cs, "design.T", &v);
    assert_status_msg(c, st, PZ_ERR_INPUT,
                      "case.yaml: missing required key 'design.T'");
    pz_ctx_clear(c);
    st = pz_case_real(c, cs, "design.unknown", &v);
    assert_status_msg(c, st, PZ_ERR_INTERNAL,
                      "'design.unknown' is not a declared key");
    pz_ctx_clear(c);
    st = pz_case_int(c, cs, "design.T", &l);
    assert_status_msg(c, st, PZ_ERR_INTERNAL, "declared with another type");
    pz_ctx_clear(c);
    st = pz_case_string(c, cs, "design.actuators", &s);
    assert_status_msg(c, st, PZ_ERR_INTERNAL, "declared with another type");
    pz_ctx_clear(c);
    {
        double *x = NULL;
        int n = -1;
        st = pz_case_reals(c, cs, "design.frequencies", &x, &n);
        assert_int_equal(st, PZ_OK);                 /* default "[]" */
        assert_int_equal(n, 0);
        pz_free(c, x);
    }
    assert_int_equal(pz_case_real(c, cs, "sim.duration", &v), PZ_OK);
    assert_close(v, 2, 0, 0);
    assert_int_equal(pz_case_real(c, cs, "design.R", &v), PZ_OK);
    assert_close(v, 1, 0, 0);                        /* default "1" */
    pz_case_free(c, &cs);
    pz_registry_free(c, &r);
}

static void test_registry(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    pz_registry *r = make_registry(c);
    const pz_keydef *d;
    const char *stage = NULL;
    int k, st;
    static const pz_keydef bad_dflt[] = {
        {"design.x", PZ_KEY_REAL, "", "-1", 0, 0, 1, 0, ""}};
    static const pz_keydef bad_type_dflt[] = {
        {"design.y", PZ_KEY_INT, "", "1.5", 0, 0, 0, 0, ""}};
    static const pz_keydef bad_sec[] = {
        {"nosuch.x", PZ_KEY_REAL, "", NULL, 0, 0, 0, 0, ""}};
    static const pz_keydef bad_req[] = {
        {"materials.*", PZ_KEY_MAP, "", NULL, 0, 0, 0, 1, ""}};
    static const pz_keydef bad_range[] = {
        {"design.z", PZ_KEY_REAL, "", NULL, 2, 1, 0, 0, ""}};
    static const pz_keydef bad_path[] = {
        {"design..z", PZ_KEY_REAL, "", NULL, 0, 0, 0, 0, ""}};
    static const pz_keydef specific[] = {
        {"materials.special.E", PZ_KEY_REAL, "Pa", "1", 0, 0, 0, 0, ""}};
    d = pz_registry_find(r, "materials.gfrp.E");
    assert_non_null(d);
    assert_string_equal(d->path, "materials.*.E");
    assert_null(pz_registry_find(r, "materials.gfrp"));
    assert_null(pz_registry_find(r, "materials.gfrp.E.x"));
    d = pz_registry_find(r, "sim.excitation.3.sine");
    assert_string_equal(d->path, "sim.excitation.[].sine");
    assert_null(pz_registry_find(r, "sim.excitation.x.sine"));
    for (k = 0; pz_registry_get(r, k, &stage) != NULL; k++) {}
    assert_int_equal(k, NDEFS(fe_keys) + NDEFS(design_keys) +
                            NDEFS(sim_keys));
    d = pz_registry_get(r, NDEFS(fe_keys), &stage);
    assert_string_equal(stage, "design");
    assert_string_equal(d->path, "design.T");
    assert_true(pz_registry_has_stage(r, "sim"));
    assert_false(pz_registry_has_stage(r, "codegen"));
    st = pz_registry_add(c, r, "fe", fe_keys, 1);
    assert_status_msg(c, st, PZ_ERR_INTERNAL, "stage 'fe' registered twice");
    pz_ctx_clear(c);
    st = pz_registry_add(c, r, "x1", bad_dflt, 1);
    assert_status_msg(c, st, PZ_ERR_INTERNAL,
                      "key 'design.x': bad default '-1'|out of range");
    pz_ctx_clear(c);
    st = pz_registry_add(c, r, "x2", bad_type_dflt, 1);
    assert_status_msg(c, st, PZ_ERR_INTERNAL, "bad default '1.5'");
    pz_ctx_clear(c);
    st = pz_registry_add(c, r, "x3", bad_sec, 1);
    assert_status_msg(c, st, PZ_ERR_INTERNAL,
                      "key 'nosuch.x' is in no known section");
    pz_ctx_clear(c);
    st = pz_registry_add(c, r, "x4", bad_req, 1);
    assert_status_msg(c, st, PZ_ERR_INTERNAL, "a wildcard cannot be required");
    pz_ctx_clear(c);
    st = pz_registry_add(c, r, "x5", bad_range, 1);
    assert_status_msg(c, st, PZ_ERR_INTERNAL, "min > max");
    pz_ctx_clear(c);
    st = pz_registry_add(c, r, "x6", bad_path, 1);
    assert_status_msg(c, st, PZ_ERR_INTERNAL, "malformed key path");
    pz_ctx_clear(c);
    /* the most specific pattern wins, whatever the order */
    assert_int_equal(pz_registry_add(c, r, "x7", specific, 1), PZ_OK);
    assert_string_equal(pz_registry_find(r, "materials.special.E")->path,
                        "materials.special.E");
    assert_string_equal(pz_registry_find(r, "materials.other.E")->path,
                        "materials.*.E");
    pz_registry_free(c, &r);
}

/* Deterministic mutations of good.yaml: load + check either succeeds or
 * fails with PZ_ERR_INPUT and a message naming the file; never a crash,
 * a leak or another status.  Accepted cases answer every getter of the
 * registry with PZ_OK or PZ_ERR_INPUT. */
static void test_mutations(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const char alphabet[] = ":-[]{},#' \n01.eE*xR";
    char text[4096], buf[4096], path[4200];
    unsigned long seed = 777;
    size_t n;
    int iter, accepted = 0;
    FILE *f = fopen(data("good.yaml"), "rb");
    assert_non_null(f);
    n = fread(text, 1, sizeof(text) - 1, f);
    fclose(f);
    text[n] = '\0';
    snprintf(path, sizeof(path), "%s/m.yaml", pz_test_tmpdir("mutations"));
    for (iter = 0; iter < 1500; iter++) {
        pz_case *cs = NULL;
        pz_registry *r = NULL;
        int e, st, k;
        memcpy(buf, text, n + 1);
        for (e = 0; e < 3; e++) {
            seed = seed * 6364136223846793005ul + 1442695040888963407ul;
            buf[(seed >> 33) % n] =
                alphabet[(seed >> 17) % (sizeof(alphabet) - 1)];
        }
        pz_test_write(path, buf);
        st = load_check(c, path, NULL, 0, &cs, &r);
        if (st == PZ_OK) {
            const pz_keydef *d;
            accepted++;
            for (k = 0; (d = pz_registry_get(r, k, NULL)) != NULL; k++) {
                char p[256];
                double v, *x = NULL;
                long l;
                int b, nx;
                const char *sv;
                if (strchr(d->path, '*') || strstr(d->path, "[]")) continue;
                snprintf(p, sizeof(p), "%s", d->path);
                switch (d->type) {
                case PZ_KEY_REAL: st = pz_case_real(c, cs, p, &v); break;
                case PZ_KEY_INT: st = pz_case_int(c, cs, p, &l); break;
                case PZ_KEY_BOOL: st = pz_case_bool(c, cs, p, &b); break;
                case PZ_KEY_STRING: st = pz_case_string(c, cs, p, &sv); break;
                case PZ_KEY_REALS:
                    st = pz_case_reals(c, cs, p, &x, &nx);
                    pz_free(c, x);
                    break;
                default: st = PZ_OK;
                }
                if (st != PZ_OK && st != PZ_ERR_INPUT)
                    fail_msg("getter %s: %d %s", p, st, c->msg);
                pz_ctx_clear(c);
            }
        } else {
            if (st != PZ_ERR_INPUT || strstr(c->msg, "m.yaml") == NULL)
                fail_msg("status %d: %s\n%s", st, c->msg, buf);
        }
        pz_ctx_clear(c);
        pz_case_free(c, &cs);
        pz_registry_free(c, &r);
    }
    assert_true(accepted > 50);
}

/* ---- allocation failure loop: load (with overrides) + check + getters */

static int run_case(pz_ctx *c, void *data_)
{
    const char *path = (const char *)data_;
    const char *ov[] = {"design.R=5", "design.new_map.x=[1, 2]",
                        "materials.alu.E=7e10", "materials.alu.rho=2700"};
    pz_case *cs = NULL;
    pz_registry *r = NULL;
    double v, *f = NULL;
    int n, st;
    char *p = NULL;
    st = pz_case_load(c, path, ov, 4, &cs);
    if (st != PZ_OK) goto done;
    /* drop the override that check would refuse: keep the tree walk long */
    st = pz_registry_new(c, &r);
    if (st == PZ_OK) st = pz_registry_add(c, r, "fe", fe_keys, NDEFS(fe_keys));
    if (st == PZ_OK)
        st = pz_registry_add(c, r, "design", design_keys, NDEFS(design_keys));
    if (st == PZ_OK)
        st = pz_registry_add(c, r, "sim", sim_keys, NDEFS(sim_keys));
    if (st != PZ_OK) goto done;
    st = pz_case_check(c, cs, r);
    if (st != PZ_ERR_INPUT) {         /* design.new_map is unknown */
        if (st == PZ_OK) st = PZ_ERR_INTERNAL;
        goto done;
    }
    pz_ctx_clear(c);
    cs->reg = r;
    if ((st = pz_case_real(c, cs, "design.R", &v)) != PZ_OK) goto done;
    if ((st = pz_case_reals(c, cs, "design.frequencies", &f, &n)) != PZ_OK)
        goto done;
    p = pz_case_resolve(c, cs, "plate.geo");
    if (p == NULL) st = PZ_ERR_NOMEM;
done:
    pz_free(c, p);
    pz_free(c, f);
    pz_case_free(c, &cs);
    pz_registry_free(c, &r);
    return st;
}

static int run_case_ok(pz_ctx *c, void *data_)
{
    const char *ov[] = {"design.R=5", "sim.excitation.1.amplitude=3"};
    pz_case *cs = NULL;
    pz_registry *r = NULL;
    double v;
    int st = pz_case_load(c, (const char *)data_, ov, 2, &cs);
    if (st == PZ_OK) st = pz_registry_new(c, &r);
    if (st == PZ_OK) st = pz_registry_add(c, r, "fe", fe_keys, NDEFS(fe_keys));
    if (st == PZ_OK)
        st = pz_registry_add(c, r, "design", design_keys, NDEFS(design_keys));
    if (st == PZ_OK)
        st = pz_registry_add(c, r, "sim", sim_keys, NDEFS(sim_keys));
    if (st == PZ_OK) st = pz_case_check(c, cs, r);
    if (st == PZ_OK) st = pz_case_real(c, cs, "sim.excitation.1.amplitude", &v);
    if (st == PZ_OK && v != 3) st = PZ_ERR_INTERNAL;
    pz_case_free(c, &cs);
    pz_registry_free(c, &r);
    return st;
}

static void test_alloc_loop(void **state)
{
    static char path[4096];
    (void)state;
    snprintf(path, sizeof(path), "%s", data("good.yaml"));
    assert_true(pz_test_alloc_loop(run_case, path) > 50);
    assert_true(pz_test_alloc_loop(run_case_ok, path) > 50);
}

/* Two stages may declare the same key (hardware.* for codegen and sim),
 * but only identically: a different default is an internal error. */
static void test_shared_keys(void **state)
{
    pz_ctx *c = (pz_ctx *)*state;
    static const pz_keydef a[] = {
        {"hardware.adc.bits", PZ_KEY_INT, "", "16", 1, 32, 0, 0, "bits"}};
    static const pz_keydef same[] = {
        {"hardware.adc.bits", PZ_KEY_INT, "", "16", 1, 32, 0, 0, "ADC bits"}};
    static const pz_keydef other[] = {
        {"hardware.adc.bits", PZ_KEY_INT, "", "12", 1, 32, 0, 0, "bits"}};
    pz_registry *r = NULL;
    assert_int_equal(pz_registry_new(c, &r), PZ_OK);
    assert_int_equal(pz_registry_add(c, r, "codegen", a, 1), PZ_OK);
    assert_int_equal(pz_registry_add(c, r, "sim", same, 1), PZ_OK);
    assert_ptr_equal(pz_registry_find(r, "hardware.adc.bits"), &a[0]);
    assert_status_msg(c, pz_registry_add(c, r, "deploy", other, 1),
                      PZ_ERR_INTERNAL, "hardware.adc.bits|deploy");
    pz_ctx_clear(c);
    pz_registry_free(c, &r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_owner),
        cmocka_unit_test_setup_teardown(test_shared_keys, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test(test_edit_distance),
        cmocka_unit_test_setup_teardown(test_good, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_bad_files, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_types, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_unchecked_sections,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_overrides, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_override_errors,
                                        pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_getter_errors, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_registry, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test_setup_teardown(test_mutations, pz_test_ctx_setup,
                                        pz_test_ctx_teardown),
        cmocka_unit_test(test_alloc_loop),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
