/* stage.c: the fe stage and the static command -- case file to model,
 * mesh (gmsh for a .geo), assembly, artifacts (see fe/stage.h).
 *
 * The case keys are declared in fe_keys (core's registry checks types,
 * ranges and unknown keys); what the registry cannot judge (constants a
 * material type needs, names that refer to other entries, exactly one top
 * reference) is checked here, with the case location of the value.
 * Failure modes: PZ_ERR_INPUT naming the case key or mesh item; PZ_ERR_IO
 * when gmsh cannot be run or a file cannot be written; PZ_ERR_NOMEM;
 * PZ_ERR_NUMERIC from the solves.
 */
#include "fe/stage.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/mm.h"
#include "core/stage.h"
#include "core/yaml.h"

extern char **environ;

static const double DEG = 3.14159265358979323846 / 180.0;

/* Case errors are reported as from the stage ("fe: case.yaml:3:5: ..."). */
#define SERR(c, ...) \
    pz_error_at((c), PZ_ERR_INPUT, "fe", __FILE__, __LINE__, __VA_ARGS__)

/* ---- the keys -------------------------------------------------------- */

const pz_keydef fe_keys[] = {
    {"mesh", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1,
     "mesh file, relative to the case: a Gmsh .msh (4.1 or 2.2 ASCII) or a"
     " .geo that fe meshes with gmsh"},
    {"geometry", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0,
     "numbers passed to gmsh as -setnumber NAME VALUE (a .geo mesh)"},
    {"geometry.*", PZ_KEY_REAL, "", NULL, 0, 0, 0, 0,
     "one .geo parameter (DefineConstant in the .geo; SI units)"},
    {"materials.*", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "one material"},
    {"materials.*.type", PZ_KEY_STRING, "", "isotropic", 0, 0, 0, 0,
     "isotropic | orthotropic | piezo"},
    {"materials.*.E", PZ_KEY_REAL, "Pa", NULL, 0, HUGE_VAL, 1, 0,
     "isotropic: Young's modulus"},
    {"materials.*.nu", PZ_KEY_REAL, "", NULL, -1, 0.5, 1, 0,
     "isotropic: Poisson ratio, -1 < nu < 0.5"},
    {"materials.*.rho", PZ_KEY_REAL, "kg/m^3", NULL, 0, HUGE_VAL, 1, 1,
     "density"},
    {"materials.*.E1", PZ_KEY_REAL, "Pa", NULL, 0, HUGE_VAL, 1, 0,
     "orthotropic: modulus along the ply 1-direction"},
    {"materials.*.E2", PZ_KEY_REAL, "Pa", NULL, 0, HUGE_VAL, 1, 0,
     "orthotropic: modulus across"},
    {"materials.*.nu12", PZ_KEY_REAL, "", NULL, -1, 1e3, 0, 0,
     "orthotropic: major Poisson ratio (nu12^2 < E1/E2)"},
    {"materials.*.G12", PZ_KEY_REAL, "Pa", NULL, 0, HUGE_VAL, 1, 0,
     "orthotropic: in-plane shear modulus"},
    {"materials.*.G13", PZ_KEY_REAL, "Pa", NULL, 0, HUGE_VAL, 1, 0,
     "orthotropic: transverse shear modulus 1-3 (default G12)"},
    {"materials.*.G23", PZ_KEY_REAL, "Pa", NULL, 0, HUGE_VAL, 1, 0,
     "orthotropic: transverse shear modulus 2-3 (default G12)"},
    {"materials.*.s11E", PZ_KEY_REAL, "m^2/N", NULL, 0, HUGE_VAL, 1, 0,
     "piezo: compliance s11 at constant field"},
    {"materials.*.s12E", PZ_KEY_REAL, "m^2/N", NULL, -HUGE_VAL, HUGE_VAL, 0,
     0, "piezo: compliance s12 at constant field (negative)"},
    {"materials.*.d31", PZ_KEY_REAL, "m/V", NULL, -HUGE_VAL, HUGE_VAL, 0, 0,
     "piezo: charge constant d31 (= d32)"},
    {"materials.*.eps33T", PZ_KEY_REAL, "F/m", NULL, 0, HUGE_VAL, 1, 0,
     "piezo: permittivity at constant stress"},
    {"materials.*.source", PZ_KEY_STRING, "", "", 0, 0, 0, 0,
     "where the constants come from (free text)"},
    {"sections.*", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "one shell section"},
    {"sections.*.group", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1,
     "mesh surface group of its elements"},
    {"sections.*.layers", PZ_KEY_LIST, "", NULL, 0, 0, 0, 1,
     "plies, bottom to top"},
    {"sections.*.layers.[]", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "one ply"},
    {"sections.*.layers.[].material", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1,
     "material name"},
    {"sections.*.layers.[].thickness", PZ_KEY_REAL, "m", NULL, 0, HUGE_VAL,
     1, 1, "ply thickness"},
    {"sections.*.layers.[].angle", PZ_KEY_REAL, "deg", "0", -360, 360, 0, 0,
     "ply 1-direction from the reference direction, counter-clockwise seen"
     " from the top"},
    {"sections.*.offset", PZ_KEY_REAL, "m", "0", -HUGE_VAL, HUGE_VAL, 0, 0,
     "mesh surface above the middle of the ply stack"},
    {"sections.*.top", PZ_KEY_MAP, "", NULL, 0, 0, 0, 1,
     "which side is the top: one of point, away_from, direction, axis"},
    {"sections.*.top.point", PZ_KEY_REALS, "m", NULL, 0, 0, 0, 0,
     "the top faces this point"},
    {"sections.*.top.away_from", PZ_KEY_REALS, "m", NULL, 0, 0, 0, 0,
     "the top faces away from this point"},
    {"sections.*.top.direction", PZ_KEY_REALS, "", NULL, 0, 0, 0, 0,
     "the top normal has a positive component along this vector"},
    {"sections.*.top.axis", PZ_KEY_REALS, "", NULL, 0, 0, 0, 0,
     "axis direction (shells of revolution); with axis_point and side"},
    {"sections.*.top.axis_point", PZ_KEY_REALS, "m", "[0, 0, 0]", 0, 0, 0,
     0, "a point of the axis"},
    {"sections.*.top.side", PZ_KEY_STRING, "", "outward", 0, 0, 0, 0,
     "with axis: outward (top away from the axis) | inward"},
    {"sections.*.ref", PZ_KEY_REALS, "", NULL, 0, 0, 0, 0,
     "material reference direction (projected on each element); default:"
     " the axis, else x; required for orthotropic plies without an axis"},
    {"patches.*", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "one piezo patch"},
    {"patches.*.group", PZ_KEY_STRING, "", NULL, 0, 0, 0, 0,
     "mesh surface group (default: the patch name)"},
    {"patches.*.material", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1,
     "a piezo material"},
    {"patches.*.thickness", PZ_KEY_REAL, "m", NULL, 0, HUGE_VAL, 1, 1,
     "patch thickness"},
    {"patches.*.side", PZ_KEY_STRING, "", "top", 0, 0, 0, 0,
     "top | bottom face of the section"},
    {"patches.*.poling", PZ_KEY_STRING, "", "outward", 0, 0, 0, 0,
     "outward (away from the shell) | inward"},
    {"channels.*", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "one channel"},
    {"channels.*.role", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1,
     "actuator | sensor"},
    {"channels.*.patches", PZ_KEY_STRINGS, "", NULL, 0, 0, 0, 1,
     "patches wired in parallel"},
    {"channels.*.output", PZ_KEY_STRING, "", "voltage", 0, 0, 0, 0,
     "sensors: voltage (open circuit) | charge (short circuit)"},
    {"supports.free", PZ_KEY_BOOL, "", "false", 0, 0, 0, 0,
     "true: the structure is free (rigid-body modes expected)"},
    {"supports.*", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "one support"},
    {"supports.*.group", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1,
     "mesh group whose nodes are supported"},
    {"supports.*.fix", PZ_KEY_STRINGS, "", "[]", 0, 0, 0, 0,
     "fixed DOFs: ux uy uz rx ry rz (global axes) or all"},
    {"supports.*.spring", PZ_KEY_REALS, "N/m, N m/rad", NULL, 0, HUGE_VAL, 0,
     0, "six springs to ground per node: kx ky kz krx kry krz"},
    {"shaker", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "the disturbance force"},
    {"shaker.point", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1,
     "mesh point group (one shell node)"},
    {"shaker.direction", PZ_KEY_REALS, "", NULL, 0, 0, 0, 1,
     "force direction (normalized)"},
    {"shaker.name", PZ_KEY_STRING, "", "shaker", 0, 0, 0, 0,
     "signal name (w1)"},
    {"measurements.*", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0,
     "one measurement point (a row of Cm)"},
    {"measurements.*.point", PZ_KEY_STRING, "", NULL, 0, 0, 0, 0,
     "mesh point group (default: the measurement name)"},
    {"measurements.*.direction", PZ_KEY_REALS, "", NULL, 0, 0, 0, 1,
     "displacement direction measured"},
    {"damping.alpha", PZ_KEY_REAL, "1/s", NULL, 0, HUGE_VAL, 0, 0,
     "Rayleigh mass factor: Dd = alpha M + beta K"},
    {"damping.beta", PZ_KEY_REAL, "s", NULL, 0, HUGE_VAL, 0, 0,
     "Rayleigh stiffness factor"},
    {"static.loads", PZ_KEY_LIST, "", NULL, 0, 0, 0, 0,
     "piezoshell static: the loads"},
    {"static.loads.[]", PZ_KEY_MAP, "", NULL, 0, 0, 0, 0, "one load"},
    {"static.loads.[].type", PZ_KEY_STRING, "", NULL, 0, 0, 0, 1,
     "area (q per area on a group) | line (q per length on a group of"
     " lines) | point (force at a point) | patch (voltage on a patch) |"
     " gravity (self weight, M g)"},
    {"static.loads.[].group", PZ_KEY_STRING, "", NULL, 0, 0, 0, 0,
     "area: surface group (default all); line: line group; point: point"
     " group"},
    {"static.loads.[].q", PZ_KEY_REAL, "N/m^2 or N/m", NULL, -HUGE_VAL,
     HUGE_VAL, 0, 0, "area: load per area, line: per length, along"
     " direction"},
    {"static.loads.[].direction", PZ_KEY_REALS, "", NULL, 0, 0, 0, 0,
     "area, line: direction; gravity: the g vector [m/s^2]"},
    {"static.loads.[].force", PZ_KEY_REALS, "N", NULL, 0, 0, 0, 0,
     "point: force vector"},
    {"static.loads.[].patch", PZ_KEY_STRING, "", NULL, 0, 0, 0, 0,
     "patch: its name"},
    {"static.loads.[].voltage", PZ_KEY_REAL, "V", NULL, -HUGE_VAL, HUGE_VAL,
     0, 0, "patch: outer minus inner electrode"},
    {"static.report", PZ_KEY_STRINGS, "", "[]", 0, 0, 0, 0,
     "point groups whose displacements are reported"},
};
const int fe_nkeys = (int)(sizeof(fe_keys) / sizeof(fe_keys[0]));

/* ---- reading the case ------------------------------------------------ */

static char *keep(pz_ctx *c, fe_case_model *cm, char *s)
{
    if (s == NULL) return NULL;
    if (cm->nstrings == cm->capstrings) {
        int nc = cm->capstrings ? 2 * cm->capstrings : 32;
        char **ns = (char **)pz_realloc(c, cm->strings, (size_t)nc,
                                        sizeof(char *));
        if (ns == NULL) { pz_free(c, s); return NULL; }
        cm->strings = ns;
        cm->capstrings = nc;
    }
    cm->strings[cm->nstrings++] = s;
    return s;
}

/* "case.yaml:L:C: path" for messages (new string kept in cm). */
static const char *where_of(pz_ctx *c, fe_case_model *cm, const pz_case *cs,
                            const char *path)
{
    char buf[512];
    pz_case_where(cs, path, buf, sizeof(buf));
    return keep(c, cm, pz_asprintf(c, "%s: %s", buf, path));
}

static int bad(pz_ctx *c, const pz_case *cs, const char *path,
               const char *what)
{
    char buf[512];
    pz_case_where(cs, path, buf, sizeof(buf));
    return SERR(c, "%s: %s: %s", buf, path, what);
}

static int need_real(pz_ctx *c, const pz_case *cs, const char *path,
                     const char *why, double *v)
{
    if (pz_case_node(cs, path) == NULL) {
        char parent[600];
        const char *dot;
        snprintf(parent, sizeof(parent), "%s", path);
        dot = strrchr(parent, '.');
        if (dot) parent[dot - parent] = '\0';
        return bad(c, cs, parent, why);
    }
    return pz_case_real(c, cs, path, v);
}

static int vec3(pz_ctx *c, const pz_case *cs, const char *path, double v[3])
{
    double *x = NULL;
    int n = 0, st = pz_case_reals(c, cs, path, &x, &n);
    if (st) return st;
    if (n != 3) st = bad(c, cs, path, "needs three components [x, y, z]");
    else memcpy(v, x, 3 * sizeof(double));
    if (!st && !(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > 0))
        st = bad(c, cs, path, "must not be the zero vector");
    pz_free(c, x);
    return st;
}

static int name_ok(pz_ctx *c, const pz_case *cs, const char *sec,
                   const char *name)
{
    char p[512];
    if (strchr(name, '.') == NULL && name[0] != '\0') return PZ_OK;
    snprintf(p, sizeof(p), "%s", sec);
    return bad(c, cs, p, "names must not contain '.'");
}

static int read_material(pz_ctx *c, const pz_case *cs, fe_case_model *cm,
                         int k, const char *name)
{
    char p[600], w[600];
    const char *type;
    const char *what;
    double E = 0, nu = 0, rho = 0, E1 = 0, E2 = 0, n12 = 0, G12 = 0, G13,
           G23, s11 = 0, s12 = 0, d31 = 0, e33 = 0;
    int st;
    snprintf(w, sizeof(w), "materials.%s", name);
    what = where_of(c, cm, cs, w);
    if (what == NULL) return PZ_ERR_NOMEM;
#define R(key, var, why)                                              \
    do {                                                              \
        snprintf(p, sizeof(p), "materials.%s." key, name);            \
        st = need_real(c, cs, p, why, &(var));                        \
        if (st) return st;                                            \
    } while (0)
    snprintf(p, sizeof(p), "materials.%s.type", name);
    st = pz_case_string(c, cs, p, &type);
    if (st) return st;
    R("rho", rho, "rho is required");
    if (strcmp(type, "isotropic") == 0) {
        R("E", E, "an isotropic material needs E");
        R("nu", nu, "an isotropic material needs nu");
        return fe_material_isotropic(c, what, E, nu, rho, &cm->mat[k]);
    }
    if (strcmp(type, "orthotropic") == 0) {
        R("E1", E1, "an orthotropic material needs E1");
        R("E2", E2, "an orthotropic material needs E2");
        R("nu12", n12, "an orthotropic material needs nu12");
        R("G12", G12, "an orthotropic material needs G12");
        G13 = G23 = G12;
        snprintf(p, sizeof(p), "materials.%s.G13", name);
        if (pz_case_node(cs, p)) R("G13", G13, "");
        snprintf(p, sizeof(p), "materials.%s.G23", name);
        if (pz_case_node(cs, p)) R("G23", G23, "");
        return fe_material_orthotropic(c, what, E1, E2, n12, G12, G13, G23,
                                       rho, &cm->mat[k]);
    }
    if (strcmp(type, "piezo") == 0) {
        R("s11E", s11, "a piezo material needs s11E");
        R("s12E", s12, "a piezo material needs s12E");
        R("d31", d31, "a piezo material needs d31");
        R("eps33T", e33, "a piezo material needs eps33T");
        return fe_material_piezo(c, what, s11, s12, d31, e33, rho,
                                 &cm->mat[k]);
    }
#undef R
    snprintf(p, sizeof(p), "materials.%s.type", name);
    return bad(c, cs, p, "must be isotropic, orthotropic or piezo");
}

static int find_name(const fe_case_model *cm, const char *name)
{
    int k;
    for (k = 0; k < cm->nmat; k++)
        if (strcmp(cm->mat_name[k], name) == 0) return k;
    return -1;
}

static int read_section(pz_ctx *c, const pz_case *cs, fe_case_model *cm,
                        int k, const char *name)
{
    char p[600];
    fe_section_def *s = &cm->sec[k];
    const pz_ynode *lay, *top;
    int st, j, nkind = 0, ortho = 0;
    snprintf(p, sizeof(p), "sections.%s", name);
    s->name = where_of(c, cm, cs, p);
    if (s->name == NULL) return PZ_ERR_NOMEM;
    snprintf(p, sizeof(p), "sections.%s.group", name);
    st = pz_case_string(c, cs, p, &s->group);
    if (st) return st;
    snprintf(p, sizeof(p), "sections.%s.layers", name);
    lay = pz_case_node(cs, p);
    if (lay == NULL || lay->kind != PZ_Y_SEQ || lay->n == 0)
        return bad(c, cs, p, "needs at least one layer");
    s->nply = lay->n;
    cm->ply[k] = (fe_ply *)pz_calloc(c, (size_t)lay->n, sizeof(fe_ply));
    if (cm->ply[k] == NULL) return PZ_ERR_NOMEM;
    s->ply = cm->ply[k];
    for (j = 0; j < lay->n; j++) {
        const char *mname;
        int mi;
        double ang = 0;
        snprintf(p, sizeof(p), "sections.%s.layers.%d.material", name, j);
        st = pz_case_string(c, cs, p, &mname);
        if (st) return st;
        mi = find_name(cm, mname);
        if (mi < 0) return bad(c, cs, p, "names no material of the case");
        if (cm->mat[mi].type == FE_MAT_ORTHOTROPIC) ortho = 1;
        cm->ply[k][j].mat = &cm->mat[mi];
        snprintf(p, sizeof(p), "sections.%s.layers.%d.thickness", name, j);
        st = pz_case_real(c, cs, p, &cm->ply[k][j].thickness);
        if (st) return st;
        snprintf(p, sizeof(p), "sections.%s.layers.%d.angle", name, j);
        st = pz_case_real(c, cs, p, &ang);
        if (st) return st;
        cm->ply[k][j].angle = ang * DEG;
    }
    snprintf(p, sizeof(p), "sections.%s.offset", name);
    st = pz_case_real(c, cs, p, &s->offset);
    if (st) return st;
    snprintf(p, sizeof(p), "sections.%s.top", name);
    top = pz_case_node(cs, p);
    if (top == NULL) return bad(c, cs, p, "is required");
    snprintf(p, sizeof(p), "sections.%s.top.point", name);
    if (pz_case_node(cs, p)) {
        nkind++;
        s->top_kind = FE_TOP_TOWARD_POINT;
        if ((st = vec3(c, cs, p, s->top_point)) != 0) return st;
    }
    snprintf(p, sizeof(p), "sections.%s.top.away_from", name);
    if (pz_case_node(cs, p)) {
        nkind++;
        s->top_kind = FE_TOP_AWAY_FROM_POINT;
        if ((st = vec3(c, cs, p, s->top_point)) != 0) return st;
    }
    snprintf(p, sizeof(p), "sections.%s.top.direction", name);
    if (pz_case_node(cs, p)) {
        nkind++;
        s->top_kind = FE_TOP_DIRECTION;
        if ((st = vec3(c, cs, p, s->top_dir)) != 0) return st;
    }
    snprintf(p, sizeof(p), "sections.%s.top.axis", name);
    if (pz_case_node(cs, p)) {
        const char *side;
        double *ap = NULL;
        int na = 0;
        nkind++;
        if ((st = vec3(c, cs, p, s->top_dir)) != 0) return st;
        snprintf(p, sizeof(p), "sections.%s.top.axis_point", name);
        st = pz_case_reals(c, cs, p, &ap, &na);
        if (!st && na != 3) st = bad(c, cs, p, "needs three components");
        if (!st) memcpy(s->top_point, ap, sizeof(s->top_point));
        pz_free(c, ap);
        if (st) return st;
        snprintf(p, sizeof(p), "sections.%s.top.side", name);
        st = pz_case_string(c, cs, p, &side);
        if (st) return st;
        if (strcmp(side, "outward") == 0) s->top_kind = FE_TOP_AWAY_FROM_AXIS;
        else if (strcmp(side, "inward") == 0) s->top_kind = FE_TOP_TOWARD_AXIS;
        else return bad(c, cs, p, "must be outward or inward");
    }
    if (nkind != 1) {
        snprintf(p, sizeof(p), "sections.%s.top", name);
        return bad(c, cs, p, "give exactly one of point, away_from, "
                   "direction, axis");
    }
    snprintf(p, sizeof(p), "sections.%s.ref", name);
    if (pz_case_node(cs, p)) {
        s->has_ref = 1;
        if ((st = vec3(c, cs, p, s->ref)) != 0) return st;
    } else if (ortho && s->top_kind != FE_TOP_AWAY_FROM_AXIS &&
               s->top_kind != FE_TOP_TOWARD_AXIS) {
        snprintf(p, sizeof(p), "sections.%s", name);
        return bad(c, cs, p, "orthotropic plies need a reference direction "
                   "(ref) or an axis");
    } else if (s->top_kind == FE_TOP_AWAY_FROM_AXIS ||
               s->top_kind == FE_TOP_TOWARD_AXIS) {
        s->has_ref = ortho;
        memcpy(s->ref, s->top_dir, sizeof(s->ref));
    }
    return PZ_OK;
}

static const pz_ynode *section_map(const pz_case *cs, const char *sec)
{
    const pz_ynode *n = pz_case_node(cs, sec);
    return n != NULL && n->kind == PZ_Y_MAP ? n : NULL;
}

int fe_case_model_read(pz_ctx *c, const pz_case *cs, fe_case_model **out)
{
    fe_case_model *cm;
    const pz_ynode *n;
    const char *mesh;
    char p[600];
    int st = PZ_OK, k, j, nsup = 0;
    *out = NULL;
    cm = (fe_case_model *)pz_calloc(c, 1, sizeof(fe_case_model));
    if (cm == NULL) return PZ_ERR_NOMEM;
    st = pz_case_string(c, cs, "mesh", &mesh);
    if (st) goto done;
    cm->mesh_path = pz_case_resolve(c, cs, mesh);
    if (cm->mesh_path == NULL) { st = PZ_ERR_NOMEM; goto done; }
    /* materials */
    n = section_map(cs, "materials");
    if (n == NULL || n->n == 0) {
        st = bad(c, cs, "materials", "the case defines no materials");
        goto done;
    }
    cm->nmat = n->n;
    cm->mat_name = (char **)pz_calloc(c, (size_t)n->n, sizeof(char *));
    cm->mat = (fe_material *)pz_calloc(c, (size_t)n->n, sizeof(fe_material));
    if (!cm->mat_name || !cm->mat) { st = PZ_ERR_NOMEM; goto done; }
    for (k = 0; k < n->n && !st; k++) {
        cm->mat_name[k] = n->keys[k]->str;
        st = name_ok(c, cs, "materials", n->keys[k]->str);
        if (!st) st = read_material(c, cs, cm, k, n->keys[k]->str);
    }
    if (st) goto done;
    /* sections */
    n = section_map(cs, "sections");
    if (n == NULL || n->n == 0) {
        st = bad(c, cs, "sections", "the case defines no sections");
        goto done;
    }
    cm->model.nsection = n->n;
    cm->sec = (fe_section_def *)pz_calloc(c, (size_t)n->n,
                                          sizeof(fe_section_def));
    cm->ply = (fe_ply **)pz_calloc(c, (size_t)n->n, sizeof(fe_ply *));
    if (!cm->sec || !cm->ply) { st = PZ_ERR_NOMEM; goto done; }
    cm->model.section = cm->sec;
    for (k = 0; k < n->n && !st; k++) {
        st = name_ok(c, cs, "sections", n->keys[k]->str);
        if (!st) st = read_section(c, cs, cm, k, n->keys[k]->str);
    }
    if (st) goto done;
    /* patches */
    n = section_map(cs, "patches");
    cm->model.npatch = n ? n->n : 0;
    cm->patch = (fe_patch_def *)pz_calloc(c, (size_t)cm->model.npatch + 1,
                                          sizeof(fe_patch_def));
    if (cm->patch == NULL) { st = PZ_ERR_NOMEM; goto done; }
    cm->model.patch = cm->patch;
    for (k = 0; k < cm->model.npatch && !st; k++) {
        const char *nm = n->keys[k]->str, *mname, *side, *pol;
        fe_patch_def *pd = &cm->patch[k];
        int mi;
        st = name_ok(c, cs, "patches", nm);
        if (st) break;
        pd->name = nm;
        pd->group = nm;
        snprintf(p, sizeof(p), "patches.%s.group", nm);
        if (pz_case_node(cs, p) && (st = pz_case_string(c, cs, p,
                                                        &pd->group)) != 0)
            break;
        snprintf(p, sizeof(p), "patches.%s.material", nm);
        if ((st = pz_case_string(c, cs, p, &mname)) != 0) break;
        mi = find_name(cm, mname);
        if (mi < 0) { st = bad(c, cs, p, "names no material of the case"); break; }
        if (cm->mat[mi].type != FE_MAT_PIEZO) {
            st = bad(c, cs, p, "a patch needs a piezo material");
            break;
        }
        pd->mat = &cm->mat[mi];
        snprintf(p, sizeof(p), "patches.%s.thickness", nm);
        if ((st = pz_case_real(c, cs, p, &pd->thickness)) != 0) break;
        snprintf(p, sizeof(p), "patches.%s.side", nm);
        if ((st = pz_case_string(c, cs, p, &side)) != 0) break;
        if (strcmp(side, "top") == 0) pd->side = FE_SIDE_TOP;
        else if (strcmp(side, "bottom") == 0) pd->side = FE_SIDE_BOTTOM;
        else { st = bad(c, cs, p, "must be top or bottom"); break; }
        snprintf(p, sizeof(p), "patches.%s.poling", nm);
        if ((st = pz_case_string(c, cs, p, &pol)) != 0) break;
        if (strcmp(pol, "outward") == 0) pd->poling = FE_POLING_OUTWARD;
        else if (strcmp(pol, "inward") == 0) pd->poling = FE_POLING_INWARD;
        else { st = bad(c, cs, p, "must be outward or inward"); break; }
    }
    if (st) goto done;
    /* channels */
    n = section_map(cs, "channels");
    cm->model.nchannel = n ? n->n : 0;
    cm->chan = (fe_channel_def *)pz_calloc(c, (size_t)cm->model.nchannel + 1,
                                           sizeof(fe_channel_def));
    cm->chan_patch = (int **)pz_calloc(c, (size_t)cm->model.nchannel + 1,
                                       sizeof(int *));
    if (!cm->chan || !cm->chan_patch) { st = PZ_ERR_NOMEM; goto done; }
    cm->model.channel = cm->chan;
    for (k = 0; k < cm->model.nchannel && !st; k++) {
        const char *nm = n->keys[k]->str, *role, *outp;
        const pz_ynode *pl;
        fe_channel_def *ch = &cm->chan[k];
        st = name_ok(c, cs, "channels", nm);
        if (st) break;
        ch->name = nm;
        snprintf(p, sizeof(p), "channels.%s.role", nm);
        if ((st = pz_case_string(c, cs, p, &role)) != 0) break;
        if (strcmp(role, "actuator") == 0) ch->role = FE_ACTUATOR;
        else if (strcmp(role, "sensor") == 0) ch->role = FE_SENSOR;
        else { st = bad(c, cs, p, "must be actuator or sensor"); break; }
        snprintf(p, sizeof(p), "channels.%s.output", nm);
        if ((st = pz_case_string(c, cs, p, &outp)) != 0) break;
        if (strcmp(outp, "voltage") == 0) ch->output = FE_OUT_VOLTAGE;
        else if (strcmp(outp, "charge") == 0) ch->output = FE_OUT_CHARGE;
        else { st = bad(c, cs, p, "must be voltage or charge"); break; }
        snprintf(p, sizeof(p), "channels.%s.patches", nm);
        pl = pz_case_node(cs, p);
        if (pl == NULL || pl->kind != PZ_Y_SEQ || pl->n == 0) {
            st = bad(c, cs, p, "needs at least one patch");
            break;
        }
        cm->chan_patch[k] = (int *)pz_calloc(c, (size_t)pl->n, sizeof(int));
        if (cm->chan_patch[k] == NULL) { st = PZ_ERR_NOMEM; break; }
        ch->patch = cm->chan_patch[k];
        ch->npatch = pl->n;
        for (j = 0; j < pl->n; j++) {
            int q, found = -1;
            for (q = 0; q < cm->model.npatch; q++)
                if (pl->vals[j]->str &&
                    strcmp(cm->patch[q].name, pl->vals[j]->str) == 0)
                    found = q;
            if (found < 0) {
                char pp[640];
                snprintf(pp, sizeof(pp), "%s.%d", p, j);
                st = bad(c, cs, pp, "names no patch of the case");
                break;
            }
            cm->chan_patch[k][j] = found;
        }
    }
    if (st) goto done;
    /* supports */
    n = section_map(cs, "supports");
    if (n != NULL && pz_ymap_get(n, "free") != NULL) {
        st = pz_case_bool(c, cs, "supports.free", &cm->free);
        if (st) goto done;
    }
    cm->sup = (fe_support_def *)pz_calloc(c, (size_t)(n ? n->n : 0) + 1,
                                          sizeof(fe_support_def));
    if (cm->sup == NULL) { st = PZ_ERR_NOMEM; goto done; }
    cm->model.support = cm->sup;
    for (k = 0; n && k < n->n && !st; k++) {
        const char *nm = n->keys[k]->str;
        fe_support_def *sp = &cm->sup[nsup];
        const pz_ynode *fx;
        if (strcmp(nm, "free") == 0) continue;
        if ((st = name_ok(c, cs, "supports", nm)) != 0) break;
        snprintf(p, sizeof(p), "supports.%s", nm);
        sp->name = where_of(c, cm, cs, p);
        if (sp->name == NULL) { st = PZ_ERR_NOMEM; break; }
        snprintf(p, sizeof(p), "supports.%s.group", nm);
        if ((st = pz_case_string(c, cs, p, &sp->group)) != 0) break;
        snprintf(p, sizeof(p), "supports.%s.fix", nm);
        fx = pz_case_node(cs, p);
        for (j = 0; fx && fx->kind == PZ_Y_SEQ && j < fx->n; j++) {
            static const char *const comp[6] = {"ux", "uy", "uz",
                                                "rx", "ry", "rz"};
            const char *s = fx->vals[j]->str ? fx->vals[j]->str : "";
            int q, hit = 0;
            if (strcmp(s, "all") == 0) { sp->fix = 63; continue; }
            for (q = 0; q < 6; q++)
                if (strcmp(s, comp[q]) == 0) { sp->fix |= 1u << q; hit = 1; }
            if (!hit) {
                char pp[640];
                snprintf(pp, sizeof(pp), "%s.%d", p, j);
                st = bad(c, cs, pp, "must be ux, uy, uz, rx, ry, rz or all");
                break;
            }
        }
        if (st) break;
        snprintf(p, sizeof(p), "supports.%s.spring", nm);
        if (pz_case_node(cs, p)) {
            double *v = NULL;
            int nv = 0;
            st = pz_case_reals(c, cs, p, &v, &nv);
            if (!st && nv != 6) st = bad(c, cs, p, "needs six values");
            if (!st) memcpy(sp->spring, v, sizeof(sp->spring));
            pz_free(c, v);
            if (st) break;
        }
        if (sp->fix == 0 && sp->spring[0] + sp->spring[1] + sp->spring[2] +
                                    sp->spring[3] + sp->spring[4] +
                                    sp->spring[5] == 0) {
            snprintf(p, sizeof(p), "supports.%s", nm);
            st = bad(c, cs, p, "fixes nothing and has no springs");
            break;
        }
        nsup++;
    }
    if (st) goto done;
    cm->model.nsupport = nsup;
    /* shaker */
    cm->shaker = (fe_point_def *)pz_calloc(c, 1, sizeof(fe_point_def));
    if (cm->shaker == NULL) { st = PZ_ERR_NOMEM; goto done; }
    cm->model.shaker = cm->shaker;
    if (section_map(cs, "shaker") != NULL) {
        cm->model.nshaker = 1;
        st = pz_case_string(c, cs, "shaker.point", &cm->shaker->group);
        if (!st) st = pz_case_string(c, cs, "shaker.name", &cm->shaker->name);
        if (!st) st = vec3(c, cs, "shaker.direction", cm->shaker->dir);
        if (st) goto done;
    }
    /* measurement points */
    n = section_map(cs, "measurements");
    cm->model.nmeas = n ? n->n : 0;
    cm->meas = (fe_point_def *)pz_calloc(c, (size_t)cm->model.nmeas + 1,
                                         sizeof(fe_point_def));
    if (cm->meas == NULL) { st = PZ_ERR_NOMEM; goto done; }
    cm->model.meas = cm->meas;
    for (k = 0; k < cm->model.nmeas && !st; k++) {
        const char *nm = n->keys[k]->str;
        if ((st = name_ok(c, cs, "measurements", nm)) != 0) break;
        cm->meas[k].name = nm;
        cm->meas[k].group = nm;
        snprintf(p, sizeof(p), "measurements.%s.point", nm);
        if (pz_case_node(cs, p) &&
            (st = pz_case_string(c, cs, p, &cm->meas[k].group)) != 0)
            break;
        snprintf(p, sizeof(p), "measurements.%s.direction", nm);
        st = vec3(c, cs, p, cm->meas[k].dir);
    }
    if (st) goto done;
    /* Rayleigh damping */
    if (pz_case_node(cs, "damping.alpha") || pz_case_node(cs, "damping.beta")) {
        cm->model.rayleigh = 1;
        if (pz_case_node(cs, "damping.alpha"))
            st = pz_case_real(c, cs, "damping.alpha", &cm->model.alpha);
        if (!st && pz_case_node(cs, "damping.beta"))
            st = pz_case_real(c, cs, "damping.beta", &cm->model.beta);
        if (st) goto done;
    }
    *out = cm;
    cm = NULL;
done:
    fe_case_model_free(c, &cm);
    return st;
}

void fe_case_model_free(pz_ctx *c, fe_case_model **pcm)
{
    fe_case_model *cm;
    int k;
    if (pcm == NULL || *pcm == NULL) return;
    cm = *pcm;
    pz_free(c, cm->mesh_path);
    pz_free(c, cm->mat_name);
    pz_free(c, cm->mat);
    if (cm->ply)
        for (k = 0; k < cm->model.nsection; k++) pz_free(c, cm->ply[k]);
    pz_free(c, cm->ply);
    pz_free(c, cm->sec);
    pz_free(c, cm->patch);
    if (cm->chan_patch)
        for (k = 0; k < cm->model.nchannel; k++) pz_free(c, cm->chan_patch[k]);
    pz_free(c, cm->chan_patch);
    pz_free(c, cm->chan);
    pz_free(c, cm->sup);
    pz_free(c, cm->shaker);
    pz_free(c, cm->meas);
    for (k = 0; k < cm->nstrings; k++) pz_free(c, cm->strings[k]);
    pz_free(c, cm->strings);
    pz_free(c, cm);
    *pcm = NULL;
}

/* ---- the mesh -------------------------------------------------------- */

static int ends_with(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && strcmp(s + a - b, suf) == 0;
}

int fe_case_mesh(pz_ctx *c, const pz_case *cs, const fe_case_model *cm,
                 const char *dir, fe_mesh **mesh)
{
    const pz_ynode *geo = section_map(cs, "geometry");
    char **argv = NULL, *out = NULL, *log = NULL;
    int st = PZ_OK, na = 0, k, status = 0, err;
    pid_t pid;
    posix_spawn_file_actions_t fa;
    *mesh = NULL;
    if (access(cm->mesh_path, R_OK) != 0) {
        char buf[512];
        pz_case_where(cs, "mesh", buf, sizeof(buf));
        return SERR(c, "%s: mesh: cannot read %s: %s", buf, cm->mesh_path,
                    strerror(errno));
    }
    if (!ends_with(cm->mesh_path, ".geo"))
        return fe_mesh_read(c, cm->mesh_path, mesh);
    out = pz_asprintf(c, "%s/mesh.msh", dir);
    log = pz_asprintf(c, "%s/gmsh.log", dir);
    argv = (char **)pz_calloc(c, 16 + 3 * (size_t)(geo ? geo->n : 0),
                              sizeof(char *));
    if (!out || !log || !argv) { st = PZ_ERR_NOMEM; goto done; }
    argv[na++] = (char *)"gmsh";
    argv[na++] = (char *)"-2";
    argv[na++] = cm->mesh_path;
    argv[na++] = (char *)"-format";
    argv[na++] = (char *)"msh41";
    argv[na++] = (char *)"-nt";
    argv[na++] = (char *)"1";
    argv[na++] = (char *)"-o";
    argv[na++] = out;
    for (k = 0; geo && k < geo->n; k++) {
        char p[600];
        double v;
        snprintf(p, sizeof(p), "geometry.%s", geo->keys[k]->str);
        st = pz_case_real(c, cs, p, &v);
        if (st) goto done;
        argv[na++] = (char *)"-setnumber";
        argv[na++] = geo->keys[k]->str;
        argv[na] = pz_asprintf(c, "%.17g", v);
        if (argv[na++] == NULL) { st = PZ_ERR_NOMEM; goto done; }
    }
    argv[na] = NULL;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log, O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    err = posix_spawnp(&pid, "gmsh", &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (err != 0) {
        st = PZ_ERROR(c, PZ_ERR_IO, "cannot run gmsh to mesh %s: %s "
                      "(install gmsh, or give a .msh)", cm->mesh_path,
                      strerror(err));
        goto done;
    }
    while (waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) {
            st = PZ_ERROR(c, PZ_ERR_IO, "waitpid(gmsh): %s", strerror(errno));
            goto done;
        }
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 ||
        access(out, R_OK) != 0) {
        /* the folder goes away with the failed stage: quote gmsh's first
         * error line */
        char *text = NULL, first[400] = "no error line in its log";
        size_t tl = 0;
        int rst = pz_read_file(c, log, &text, &tl);
        if (rst == PZ_OK) {
            const char *e = strstr(text, "Error");
            if (e != NULL) {
                size_t n = strcspn(e, "\n");
                if (n >= sizeof(first)) n = sizeof(first) - 1;
                memcpy(first, e, n);
                first[n] = '\0';
            }
        }
        pz_free(c, text);
        if (rst != PZ_OK) {           /* no log: report gmsh, not that */
            c->status = PZ_OK;
            c->msg[0] = '\0';
        }
        st = SERR(c, "%s: gmsh failed (exit %d): %s", cm->mesh_path,
                  WIFEXITED(status) ? WEXITSTATUS(status) : -1, first);
        goto done;
    }
    st = fe_mesh_read(c, out, mesh);
    /* gmsh's log holds wall-clock times and dates: kept, it would make the
     * stage's bytes (and so every downstream input record) differ between
     * two runs of the same case.  It only serves to quote errors. */
    if (st == PZ_OK) unlink(log);
done:
    if (argv)
        for (k = 9; k < na; k += 3)
            if (k + 2 < na) pz_free(c, argv[k + 2]);
    pz_free(c, argv);
    pz_free(c, out);
    pz_free(c, log);
    return st;
}

/* ---- writing --------------------------------------------------------- */

int fe_write_vtu(pz_ctx *c, const char *path, const fe_mesh *mesh,
                 const fe_model *md, const fe_system *sys)
{
    FILE *f = fopen(path, "w");
    int e, k, nc = 0, ncv = 0, *ptop = NULL, *pbot = NULL;
    int st = PZ_OK;
    if (f == NULL)
        return PZ_ERROR(c, PZ_ERR_IO, "cannot write %s: %s", path,
                        strerror(errno));
    ptop = (int *)pz_malloc(c, (size_t)mesh->nelem + 1, sizeof(int));
    pbot = (int *)pz_malloc(c, (size_t)mesh->nelem + 1, sizeof(int));
    if (!ptop || !pbot) { st = PZ_ERR_NOMEM; goto done; }
    for (e = 0; e < mesh->nelem; e++) {
        ptop[e] = pbot[e] = -1;
        if (sys->elem_section[e] >= 0) {
            nc++;
            ncv += mesh->eptr[e + 1] - mesh->eptr[e];
        }
    }
    for (k = 0; k < md->npatch; k++) {
        const fe_group *g = fe_mesh_group(mesh, md->patch[k].group);
        int j;
        for (j = 0; g && j < g->nelem; j++)
            (md->patch[k].side == FE_SIDE_BOTTOM ? pbot : ptop)[g->elem[j]] = k;
    }
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" "
            "version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n"
            "<Piece NumberOfPoints=\"%d\" NumberOfCells=\"%d\">\n<Points>\n"
            "<DataArray type=\"Float64\" NumberOfComponents=\"3\" "
            "format=\"ascii\">\n", mesh->nnode, nc);
    for (k = 0; k < mesh->nnode; k++)
        fprintf(f, "%.17g %.17g %.17g\n", mesh->xyz[3 * k],
                mesh->xyz[3 * k + 1], mesh->xyz[3 * k + 2]);
    fprintf(f, "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" "
            "Name=\"connectivity\" format=\"ascii\">\n");
    for (e = 0; e < mesh->nelem; e++) {
        if (sys->elem_section[e] < 0) continue;
        for (k = mesh->eptr[e]; k < mesh->eptr[e + 1]; k++)
            fprintf(f, "%d ", mesh->enode[k]);
        fputc('\n', f);
    }
    fprintf(f, "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" "
            "format=\"ascii\">\n");
    ncv = 0;
    for (e = 0; e < mesh->nelem; e++) {
        if (sys->elem_section[e] < 0) continue;
        ncv += mesh->eptr[e + 1] - mesh->eptr[e];
        fprintf(f, "%d\n", ncv);
    }
    fprintf(f, "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" "
            "format=\"ascii\">\n");
    for (e = 0; e < mesh->nelem; e++)
        if (sys->elem_section[e] >= 0)
            fprintf(f, "%d\n", mesh->etype[e] == FE_QUAD4 ? 9 : 5);
    fprintf(f, "</DataArray>\n</Cells>\n<CellData Scalars=\"section\">\n");
    {
        const char *names[4] = {"section", "patch_top", "patch_bottom",
                                "element_tag"};
        int a;
        for (a = 0; a < 4; a++) {
            fprintf(f, "<DataArray type=\"Int64\" Name=\"%s\" "
                    "format=\"ascii\">\n", names[a]);
            for (e = 0; e < mesh->nelem; e++) {
                if (sys->elem_section[e] < 0) continue;
                fprintf(f, "%lld\n",
                        a == 0 ? (long long)sys->elem_section[e]
                        : a == 1 ? (long long)ptop[e]
                        : a == 2 ? (long long)pbot[e]
                                 : (long long)mesh->etag[e]);
            }
            fprintf(f, "</DataArray>\n");
        }
    }
    fprintf(f, "</CellData>\n<PointData Scalars=\"node_tag\">\n<DataArray "
            "type=\"Int64\" Name=\"node_tag\" format=\"ascii\">\n");
    for (k = 0; k < mesh->nnode; k++)
        fprintf(f, "%lld\n", (long long)mesh->ntag[k]);
    fprintf(f, "</DataArray>\n</PointData>\n</Piece>\n</UnstructuredGrid>\n"
            "</VTKFile>\n");
done:
    if (fclose(f) != 0 && st == PZ_OK)
        st = PZ_ERROR(c, PZ_ERR_IO, "cannot write %s", path);
    pz_free(c, ptop);
    pz_free(c, pbot);
    return st;
}

int fe_record_mesh(pz_ctx *c, const pz_case *cs, const char *outdir,
                   pz_record *rec)
{
    const char *mesh;
    char *path;
    int st;
    (void)outdir;
    if (pz_case_node(cs, "mesh") == NULL) return PZ_OK;
    st = pz_case_string(c, cs, "mesh", &mesh);
    if (st) return st;
    path = pz_case_resolve(c, cs, mesh);
    if (path == NULL) return PZ_ERR_NOMEM;
    if (access(path, R_OK) == 0) st = pz_record_file(c, rec, path);
    pz_free(c, path);
    return st;
}

/* Signal map {key1: "name [unit]", ...} at data.<what>. */
static int names_map(pz_ctx *c, pz_ynode *man, const char *what,
                     const char *pfx, int n, const char *const *names,
                     const char *const *units)
{
    pz_ynode *m = pz_ynode_new_map(c);
    int k, st = m ? PZ_OK : PZ_ERR_NOMEM;
    char key[64], path[128];
    for (k = 0; k < n && !st; k++) {
        char *v = pz_asprintf(c, "%s [%s]", names[k], units[k]);
        pz_ynode *s;
        if (v == NULL) { st = PZ_ERR_NOMEM; break; }
        s = pz_ynode_new_str(c, v);
        pz_free(c, v);
        if (s == NULL) { st = PZ_ERR_NOMEM; break; }
        snprintf(key, sizeof(key), "%s%d", pfx, k + 1);
        st = pz_ymap_set(c, m, key, s);
    }
    if (st) { pz_ynode_free(c, m); return st; }
    snprintf(path, sizeof(path), "data.%s", what);
    return pz_ymap_set_at(c, man, path, m);
}

static int fe_run(pz_ctx *c, const pz_case *cs, const char *outdir,
                  pz_stage_writer *w)
{
    fe_case_model *cm = NULL;
    fe_mesh *mesh = NULL;
    fe_system *S = NULL;
    pz_mat *dm = NULL;
    pz_ynode *man;
    const char **nm = NULL, **un = NULL;
    char *p = NULL;
    int st, k, cnt, nmax;
    (void)outdir;
    st = fe_case_model_read(c, cs, &cm);
    if (!st) st = fe_case_mesh(c, cs, cm, pz_stage_dir(w), &mesh);
    if (!st) st = fe_assemble(c, mesh, &cm->model, &S);
    if (!st && !cm->free) st = fe_system_check_supported(c, S);
    if (st) goto done;
    pz_log(c, 2, "fe: %d DOFs, %ld shell elements, mass %.6g kg", S->n,
           S->nelem, S->mass);
    st = pz_stage_write_sparse(c, w, "K.mtx", S->K, "piezoshell fe: stiffness K "
                      "[N/m, N, N m] after supports, rows/cols: dofmap.mtx");
    if (!st) st = pz_stage_write_sparse(c, w, "M.mtx", S->M, "piezoshell fe: "
                               "consistent mass M [kg, kg m, kg m^2]");
    if (!st && S->Dd) st = pz_stage_write_sparse(c, w, "Dd.mtx", S->Dd, "piezoshell "
                                        "fe: Rayleigh damping alpha M + beta K");
    if (!st) st = pz_stage_write_sparse(c, w, "Bu.mtx", S->Bu, "piezoshell fe: "
                               "generalized force per actuator volt [N/V]");
    if (!st) st = pz_stage_write_sparse(c, w, "Cy.mtx", S->Cy, "piezoshell fe: "
                               "sensor output per displacement [V/m or C/m]");
    if (!st) st = pz_stage_write_sparse(c, w, "Bu_patch.mtx", S->Bu_patch,
                               "piezoshell fe: force per volt of each patch");
    if (!st) st = pz_stage_write_sparse(c, w, "Cy_patch.mtx", S->Cy_patch,
                               "piezoshell fe: open-circuit volts per "
                               "displacement of each patch [V/m]");
    if (!st && S->nshaker)
        st = pz_stage_write_sparse(c, w, "Ew.mtx", S->Ew, "piezoshell fe: shaker "
                          "force distribution [N/N]");
    if (!st && S->nmeas)
        st = pz_stage_write_sparse(c, w, "Cm.mtx", S->Cm, "piezoshell fe: "
                          "displacement at measurement points [m/m]");
    if (st) goto done;
    st = pz_mat_new(c, S->n, 2, &dm);
    if (st) goto done;
    for (k = 0; k < S->n; k++) {
        PZ_AT(dm, k, 0) = (double)S->dof_tag[k];
        PZ_AT(dm, k, 1) = (double)S->dof_comp[k];
    }
    st = pz_stage_write_dense(c, w, "dofmap.mtx", dm, "piezoshell fe: DOF "
                              "-> (node tag, component 1-6: ux uy uz rx ry "
                              "rz)");
    p = pz_stage_path(c, w, "mesh.vtu");
    if (!st && p == NULL) st = PZ_ERR_NOMEM;
    if (!st) st = fe_write_vtu(c, p, mesh, &cm->model, S);
    PZ_FREE(c, &p);
    if (st) goto done;
    /* manifest data */
    man = pz_stage_manifest(w);
    st = pz_ymap_set_int(c, man, "data.ndof", S->n);
    if (!st) st = pz_ymap_set_int(c, man, "data.nnode", mesh->nnode);
    if (!st) st = pz_ymap_set_int(c, man, "data.nelem", S->nelem);
    if (!st) st = pz_ymap_set_at(c, man, "data.free",
                                 pz_ynode_new_plain(c, cm->free ? "true"
                                                                : "false"));
    if (!st) st = pz_ymap_set_real(c, man, "data.mass_kg", S->mass);
    if (!st) st = pz_ymap_set_real(c, man, "data.area_m2", S->area);
    if (st) goto done;
    nmax = cm->model.nchannel + cm->model.npatch + cm->model.nmeas + 2;
    nm = (const char **)pz_calloc(c, (size_t)nmax, sizeof(char *));
    un = (const char **)pz_calloc(c, (size_t)nmax, sizeof(char *));
    if (!nm || !un) { st = PZ_ERR_NOMEM; goto done; }
    for (k = cnt = 0; k < cm->model.nchannel; k++)
        if (cm->chan[k].role == FE_ACTUATOR) {
            nm[cnt] = cm->chan[k].name;
            un[cnt++] = "V";
        }
    st = names_map(c, man, "inputs", "u", cnt, nm, un);
    for (k = cnt = 0; !st && k < cm->model.nshaker; k++) {
        nm[cnt] = cm->shaker[k].name;
        un[cnt++] = "N";
    }
    if (!st) st = names_map(c, man, "disturbances", "w", cnt, nm, un);
    for (k = cnt = 0; !st && k < cm->model.nchannel; k++)
        if (cm->chan[k].role == FE_SENSOR) {
            nm[cnt] = cm->chan[k].name;
            un[cnt++] = cm->chan[k].output == FE_OUT_CHARGE ? "C" : "V";
        }
    if (!st) st = names_map(c, man, "outputs", "y", cnt, nm, un);
    for (k = cnt = 0; !st && k < cm->model.nmeas; k++) {
        nm[cnt] = cm->meas[k].name;
        un[cnt++] = "m";
    }
    if (!st) st = names_map(c, man, "measurements", "m", cnt, nm, un);
    for (k = cnt = 0; !st && k < cm->model.npatch; k++) {
        nm[cnt] = cm->patch[k].name;
        un[cnt++] = "V";
    }
    if (!st) st = names_map(c, man, "patches", "p", cnt, nm, un);
    for (k = 0; !st && k < cm->model.nchannel; k++) {
        const fe_channel_def *ch = &cm->chan[k];
        char path[600];
        double cap = 0;
        pz_ynode *seq = pz_ynode_new_seq(c);
        int j;
        if (seq == NULL) { st = PZ_ERR_NOMEM; break; }
        for (j = 0; j < ch->npatch && !st; j++) {
            cap += S->cap[ch->patch[j]];
            st = pz_yseq_push(c, seq, pz_ynode_new_str(c,
                              cm->patch[ch->patch[j]].name));
        }
        snprintf(path, sizeof(path), "data.channels.%s.patches", ch->name);
        if (!st) st = pz_ymap_set_at(c, man, path, seq);
        else pz_ynode_free(c, seq);
        snprintf(path, sizeof(path), "data.channels.%s.role", ch->name);
        if (!st) st = pz_ymap_set_str(c, man, path, ch->role == FE_ACTUATOR
                                                        ? "actuator"
                                                        : "sensor");
        snprintf(path, sizeof(path), "data.channels.%s.capacitance_F",
                 ch->name);
        if (!st) st = pz_ymap_set_real(c, man, path, cap);
    }
done:
    pz_free(c, nm);
    pz_free(c, un);
    pz_mat_free(c, &dm);
    fe_system_free(c, &S);
    fe_mesh_free(c, &mesh);
    fe_case_model_free(c, &cm);
    return st;
}

static const char *const fe_sections[] = {
    "mesh", "geometry", "materials", "sections", "patches", "channels",
    "supports", "shaker", "measurements", "damping", NULL};

const pz_stage_def fe_stage = {
    "fe",
    "shell finite elements with piezo patches: M K Dd Bu Ew Cy (eq. 1.1-1.2)",
    "Reads the case's mesh (a .msh, or a .geo meshed with gmsh and the\n"
    "geometry numbers), materials, sections, patches, channels, supports,\n"
    "shaker, measurements and damping; writes OUTDIR/fe/: M K [Dd] Bu Ew Cy\n"
    "Bu_patch Cy_patch Cm dofmap .mtx, mesh.vtu.  See docs/fe.md.",
    1,
    fe_sections,
    NULL,
    fe_keys,
    (int)(sizeof(fe_keys) / sizeof(fe_keys[0])),
    fe_record_mesh,
    fe_run,
};

/* ---- piezoshell static ----------------------------------------------- */

static int fe_static_run(pz_ctx *c, const pz_case *cs, const char *outdir,
                         pz_stage_writer *w)
{
    fe_case_model *cm = NULL;
    fe_mesh *mesh = NULL;
    fe_system *S = NULL;
    double *f = NULL, *u = NULL;
    const pz_ynode *loads, *rep;
    pz_ynode *report = NULL;
    char *dir = NULL, p[600];
    int st, k;
    (void)w;
    dir = pz_asprintf(c, "%s/static", outdir);
    if (dir == NULL) return PZ_ERR_NOMEM;
    st = fe_case_model_read(c, cs, &cm);
    if (!st) st = pz_mkdirs(c, dir);
    if (!st) st = fe_case_mesh(c, cs, cm, dir, &mesh);
    if (!st) st = fe_assemble(c, mesh, &cm->model, &S);
    if (st) goto done;
    f = (double *)pz_calloc(c, (size_t)S->n + 1, sizeof(double));
    u = (double *)pz_calloc(c, (size_t)S->n + 1, sizeof(double));
    if (!f || !u) { st = PZ_ERR_NOMEM; goto done; }
    loads = pz_case_node(cs, "static.loads");
    if (loads == NULL || loads->kind != PZ_Y_SEQ || loads->n == 0) {
        st = bad(c, cs, "static", "static.loads names no load");
        goto done;
    }
    for (k = 0; k < loads->n && !st; k++) {
        const char *type, *grp = NULL;
        snprintf(p, sizeof(p), "static.loads.%d.type", k);
        if ((st = pz_case_string(c, cs, p, &type)) != 0) break;
        snprintf(p, sizeof(p), "static.loads.%d.group", k);
        if (pz_case_node(cs, p) && (st = pz_case_string(c, cs, p, &grp)) != 0)
            break;
        if (strcmp(type, "area") == 0) {
            double q, d[3];
            snprintf(p, sizeof(p), "static.loads.%d.q", k);
            if ((st = need_real(c, cs, p, "an area load needs q", &q)) != 0)
                break;
            snprintf(p, sizeof(p), "static.loads.%d.direction", k);
            if ((st = vec3(c, cs, p, d)) != 0) break;
            st = fe_load_area(c, mesh, &cm->model, S, grp, q, d, f);
        } else if (strcmp(type, "line") == 0) {
            double q, d[3];
            snprintf(p, sizeof(p), "static.loads.%d.q", k);
            if ((st = need_real(c, cs, p, "a line load needs q", &q)) != 0)
                break;
            snprintf(p, sizeof(p), "static.loads.%d.direction", k);
            if ((st = vec3(c, cs, p, d)) != 0) break;
            snprintf(p, sizeof(p), "static.loads.%d.group", k);
            if (grp == NULL) {
                st = bad(c, cs, p, "a line load needs a group of lines");
                break;
            }
            st = fe_load_line(c, mesh, S, grp, q, d, f);
        } else if (strcmp(type, "point") == 0) {
            double F[3];
            const fe_group *g = grp ? fe_mesh_group(mesh, grp) : NULL;
            snprintf(p, sizeof(p), "static.loads.%d.group", k);
            if (g == NULL || g->nnode != 1) {
                st = bad(c, cs, p, "a point load needs a point group of one "
                         "node");
                break;
            }
            snprintf(p, sizeof(p), "static.loads.%d.force", k);
            if ((st = vec3(c, cs, p, F)) != 0) break;
            st = fe_load_point(c, S, g->node[0], F, f);
        } else if (strcmp(type, "patch") == 0) {
            const char *pn;
            double V;
            int q, hit = -1;
            snprintf(p, sizeof(p), "static.loads.%d.patch", k);
            if (pz_case_node(cs, p) == NULL) {
                st = bad(c, cs, p, "a patch load needs patch");
                break;
            }
            if ((st = pz_case_string(c, cs, p, &pn)) != 0) break;
            for (q = 0; q < cm->model.npatch; q++)
                if (strcmp(cm->patch[q].name, pn) == 0) hit = q;
            if (hit < 0) { st = bad(c, cs, p, "names no patch"); break; }
            snprintf(p, sizeof(p), "static.loads.%d.voltage", k);
            if ((st = need_real(c, cs, p, "a patch load needs voltage", &V)))
                break;
            st = fe_load_patch_voltage(c, S, hit, V, f);
        } else if (strcmp(type, "gravity") == 0) {
            double g[3], *ug = NULL;
            int j;
            snprintf(p, sizeof(p), "static.loads.%d.direction", k);
            if ((st = vec3(c, cs, p, g)) != 0) break;
            ug = (double *)pz_calloc(c, (size_t)S->n + 1, sizeof(double));
            if (ug == NULL) { st = PZ_ERR_NOMEM; break; }
            for (j = 0; j < S->n; j++)                /* rigid g field */
                if (S->dof_comp[j] <= 3) ug[j] = g[S->dof_comp[j] - 1];
            pz_sparse_gaxpy(S->M, ug, f);             /* f += M g */
            pz_free(c, ug);
        } else {
            snprintf(p, sizeof(p), "static.loads.%d.type", k);
            st = bad(c, cs, p, "must be area, line, point, patch or "
                     "gravity");
        }
    }
    if (!st) st = fe_static_solve(c, S, f, u);
    if (st) goto done;
    rep = pz_case_node(cs, "static.report");
    report = pz_ynode_new_map(c);
    if (report == NULL) { st = PZ_ERR_NOMEM; goto done; }
    st = pz_ymap_set_int(c, report, "ndof", S->n);
    for (k = 0; !st && rep && rep->kind == PZ_Y_SEQ && k < rep->n; k++) {
        const fe_group *g = rep->vals[k]->str
                                ? fe_mesh_group(mesh, rep->vals[k]->str)
                                : NULL;
        int j;
        if (g == NULL) {
            snprintf(p, sizeof(p), "static.report.%d", k);
            st = bad(c, cs, p, "names no group of the mesh");
            break;
        }
        for (j = 0; !st && j < g->nnode; j++) {
            int nd = g->node[j], q;
            double v[6];
            char key[700];
            for (q = 0; q < 6; q++) v[q] = fe_system_value(S, u, nd, q);
            pz_log(c, 1, "%s node %lld: u = [%.6e, %.6e, %.6e] m, "
                   "r = [%.6e, %.6e, %.6e] rad", g->name,
                   (long long)mesh->ntag[nd], v[0], v[1], v[2], v[3], v[4],
                   v[5]);
            snprintf(key, sizeof(key), "points.%s.node_%lld.u", g->name,
                     (long long)mesh->ntag[nd]);
            st = pz_ymap_set_reals(c, report, key, v, 3);
            snprintf(key, sizeof(key), "points.%s.node_%lld.r", g->name,
                     (long long)mesh->ntag[nd]);
            if (!st) st = pz_ymap_set_reals(c, report, key, v + 3, 3);
        }
    }
    if (!st) {
        char *text = NULL, *path = NULL;
        size_t len = 0;
        st = pz_yaml_emit(c, report, &text, &len);
        if (!st) path = pz_asprintf(c, "%s/report.yaml", dir);
        if (!st && path == NULL) st = PZ_ERR_NOMEM;
        if (!st) st = pz_write_file(c, path, text, len);
        pz_free(c, text);
        pz_free(c, path);
    }
done:
    pz_ynode_free(c, report);
    pz_free(c, f);
    pz_free(c, u);
    pz_free(c, dir);
    fe_system_free(c, &S);
    fe_mesh_free(c, &mesh);
    fe_case_model_free(c, &cm);
    return st;
}

static const char *const fe_static_sections[] = {
    "mesh", "geometry", "materials", "sections", "patches", "channels",
    "supports", "static", NULL};

const pz_stage_def fe_static_command = {
    "static",
    "static load case K u = f (verification of the shell element)",
    "Solves K u = f for the case's static.loads (area, line, point, patch\n"
    "voltage, gravity) and reports the displacements of the static.report\n"
    "groups in OUTDIR/static/report.yaml (and on the log).  See docs/fe.md.",
    0,
    fe_static_sections,
    NULL,
    NULL,           /* its keys (static.*) are in fe_stage's table */
    0,
    NULL,
    fe_static_run,
};
