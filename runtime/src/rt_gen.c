/* rt_gen.c: compile and load the emitted controller (see runtime/rt_gen.h).
 *
 * The compiler runs through posix_spawnp (no shell: paths with spaces or
 * quotes are safe), its stderr into <build>/cc.log, whose first error line
 * goes into the message when it fails.
 */
#include "runtime/rt_gen.h"

#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/stage.h"

extern char **environ;

/* The shim, compiled together with the emitted sources.  C99, host only. */
static const char rt_shim_src[] =
    "/* rt_shim.c: written by piezoshell's sim stage (runtime/src/rt_gen.c):\n"
    " * fixed-name entry points over the generated API, unit conversion\n"
    " * between double fractions of full scale and the signal type only. */\n"
    "#include <math.h>\n#include <stddef.h>\n#include <stdint.h>\n"
    "#include RT_HDR\n#include RT_VHDR\n"
    "#define RT_CAT_(a, b) a##b\n#define RT_CAT(a, b) RT_CAT_(a, b)\n"
    "#define P(x) RT_CAT(RT_PFX, x)\n#define U(x) RT_CAT(RT_PFX_UC, x)\n"
    "typedef P(_state) rt_st;\ntypedef P(_sig) rt_sig;\n"
    "int rt_shim_fixed(void) { return (rt_sig)0.5 == (rt_sig)0; }\n"
    "double rt_shim_one(void) { return (double)U(_ONE); }\n"
    "static rt_sig to_sig(double v)\n{\n"
    "    if (rt_shim_fixed()) {\n"
    "        double one = (double)U(_ONE), q = floor(v * one + 0.5);\n"
    "        if (q > one) q = one;\n        if (q < -one) q = -one;\n"
    "        if (q != q) q = 0;\n        return (rt_sig)q;\n    }\n"
    "    return (rt_sig)v;\n}\n"
    "static double to_frac(rt_sig v) { return (double)v / (double)U(_ONE); }\n"
    "size_t rt_shim_state_size(void) { return sizeof(rt_st); }\n"
    "int rt_shim_ny(void) { return U(_NY); }\n"
    "int rt_shim_nu(void) { return U(_NU); }\n"
    "double rt_shim_y_fs(void) { return U(_Y_FULLSCALE_MV) / 1000.0; }\n"
    "double rt_shim_u_fs(void) { return U(_U_FULLSCALE_MV) / 1000.0; }\n"
    "long rt_shim_nvec(void) { return U(_NVEC); }\n"
    "uint32_t rt_shim_st_sat_x(void) { return U(_ST_SAT_X); }\n"
    "void rt_shim_init(void *s) { P(_init)((rt_st *)s); }\n"
    "void rt_shim_reset(void *s) { P(_reset)((rt_st *)s); }\n"
    "uint32_t rt_shim_status(const void *s)\n"
    "{ return P(_status)((const rt_st *)s); }\n"
    "void rt_shim_output(void *s, const double *y, double *u)\n{\n"
    "    rt_sig ys[U(_NY)], us[U(_NU)];\n    int j;\n"
    "    for (j = 0; j < U(_NY); j++) ys[j] = to_sig(y[j]);\n"
    "    P(_output)((rt_st *)s, ys, us);\n"
    "    for (j = 0; j < U(_NU); j++) u[j] = to_frac(us[j]);\n}\n"
    "void rt_shim_update(void *s, const double *y, const double *ua)\n{\n"
    "    rt_sig ys[U(_NY)], uas[U(_NU)];\n    int j;\n"
    "    for (j = 0; j < U(_NY); j++) ys[j] = to_sig(y[j]);\n"
    "    for (j = 0; j < U(_NU); j++) uas[j] = to_sig(ua[j]);\n"
    "    P(_update)((rt_st *)s, ys, uas);\n}\n"
    "void rt_shim_vec(long k, double *y, double *uapp, double *u)\n{\n"
    "    int j;\n"
    "    for (j = 0; j < U(_NY); j++) y[j] = to_frac(P(_vec_y)[k][j]);\n"
    "    for (j = 0; j < U(_NU); j++) {\n"
    "        uapp[j] = to_frac(P(_vec_uapp)[k][j]);\n"
    "        u[j] = to_frac(P(_vec_u)[k][j]);\n    }\n}\n";

struct rt_gen {
    char *dir;                 /* build folder (removed by rt_gen_free)     */
    void *dl;
    void *state;
    int ny, nu, fixed;
    size_t state_size;
    double y_fs, u_fs, amp_gain;
    long nvec;
    uint32_t sat_x;            /* <PREFIX>_ST_SAT_X                         */
    double yf[RT_MAX_NY], uf[RT_MAX_NU];
    void (*init)(void *);
    void (*reset)(void *);
    void (*output)(void *, const double *, double *);
    void (*update)(void *, const double *, const double *);
    uint32_t (*status)(const void *);
    void (*vec)(long, double *, double *, double *);
};

static int rt_file_exists(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0 && S_ISREG(sb.st_mode);
}

/* First line of path containing "error", or the first line. */
static void rt_first_error(const char *path, char *buf, size_t size)
{
    FILE *f = fopen(path, "r");
    char line[512];
    buf[0] = '\0';
    if (f == NULL) return;
    while (fgets(line, sizeof line, f) != NULL) {
        line[strcspn(line, "\n")] = '\0';
        if (buf[0] == '\0') snprintf(buf, size, "%s", line);
        if (strstr(line, "error") != NULL) {
            snprintf(buf, size, "%s", line);
            break;
        }
    }
    fclose(f);
}

static int rt_compile(pz_ctx *c, const char *build, char *const argv[])
{
    posix_spawn_file_actions_t fa;
    char log[4200], first[600];
    pid_t pid;
    int rc, status = 0;
    snprintf(log, sizeof log, "%s/cc.log", build);
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 2, log, O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_adddup2(&fa, 2, 1);
    rc = posix_spawnp(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0)
        return PZ_ERROR(c, PZ_ERR_IO, "cannot run the C compiler '%s': %s "
                        "(set CC)", argv[0], strerror(rc));
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR)
            return PZ_ERROR(c, PZ_ERR_IO, "waitpid on the C compiler: %s",
                            strerror(errno));
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        rt_first_error(log, first, sizeof first);
        return PZ_ERROR(c, PZ_ERR_INPUT, "the emitted controller does not "
                        "compile with %s: %s", argv[0], first);
    }
    return PZ_OK;
}

void rt_gen_free(pz_ctx *c, rt_gen **gp)
{
    rt_gen *g;
    if (gp == NULL || *gp == NULL) return;
    g = *gp;
    if (g->dl != NULL) dlclose(g->dl);
    if (g->dir != NULL) {
        pz_ctx tmp;                        /* cleanup errors do not count */
        pz_ctx_init(&tmp);
        pz_rmtree(&tmp, g->dir);
        pz_free(c, g->dir);
    }
    pz_free(c, g->state);
    pz_free(c, g);
    *gp = NULL;
}

#define RT_SYM(field, name)                                               \
    do {                                                                  \
        *(void **)(&g->field) = dlsym(g->dl, name);                       \
        if (g->field == NULL) {                                           \
            st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: no symbol %s", so, name); \
            goto done;                                                    \
        }                                                                 \
    } while (0)

int rt_gen_load(pz_ctx *c, const char *srcdir, const char *prefix,
                double amp_gain, rt_gen **gp)
{
    rt_gen *g = NULL;
    char tmpl[4096], so[4200], shim[4200], hdr[4200], vhdr[4200];
    char src[3][4200], dpfx[300], dpfxu[300], dhdr[4300], dvhdr[4300],
        inc[4300];
    const char *tmpdir = getenv("TMPDIR"), *cc = getenv("CC");
    const char *suffix[3] = {".c", "_data.c", "_vectors.c"};
    char *argv[20];
    size_t i;
    int st = PZ_OK, k, a;
    FILE *f;
    *gp = NULL;
    if (prefix == NULL || prefix[0] == '\0' || strlen(prefix) > 64)
        return PZ_ERROR(c, PZ_ERR_INPUT, "sim.controller: bad prefix '%s'",
                        prefix ? prefix : "");
    for (i = 0; prefix[i] != '\0'; i++)
        if (!((prefix[i] >= 'a' && prefix[i] <= 'z') || prefix[i] == '_'
              || (i > 0 && prefix[i] >= '0' && prefix[i] <= '9')))
            return PZ_ERROR(c, PZ_ERR_INPUT, "sim.controller: '%s' is not a "
                            "lower-case C identifier", prefix);
    if (!(amp_gain > 0.0))
        return PZ_ERROR(c, PZ_ERR_INPUT, "hardware.amplifier.gain = %g: must "
                        "be > 0", amp_gain);
    snprintf(hdr, sizeof hdr, "%s/%s.h", srcdir, prefix);
    snprintf(vhdr, sizeof vhdr, "%s/%s_vectors.h", srcdir, prefix);
    for (k = 0; k < 3; k++)
        snprintf(src[k], sizeof src[k], "%s/%s%s", srcdir, prefix, suffix[k]);
    if (!rt_file_exists(hdr))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: missing (the emitted "
                        "controller folder, codegen/<prefix>/)", hdr);
    if (!rt_file_exists(vhdr))
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: missing", vhdr);
    for (k = 0; k < 3; k++)
        if (!rt_file_exists(src[k]))
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: missing", src[k]);

    g = (rt_gen *)pz_calloc(c, 1, sizeof(*g));
    if (g == NULL) return PZ_ERR_NOMEM;
    g->amp_gain = amp_gain;
    snprintf(tmpl, sizeof tmpl, "%s/piezoshell-sim-XXXXXX",
             tmpdir != NULL && tmpdir[0] != '\0' ? tmpdir : "/tmp");
    if (mkdtemp(tmpl) == NULL) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot create a build folder: %s",
                      tmpl, strerror(errno));
        goto done;
    }
    if ((g->dir = pz_strdup(c, tmpl)) == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    snprintf(shim, sizeof shim, "%s/rt_shim.c", g->dir);
    snprintf(so, sizeof so, "%s/lib%s.so", g->dir, prefix);
    if ((f = fopen(shim, "w")) == NULL
        || fwrite(rt_shim_src, 1, sizeof rt_shim_src - 1, f)
               != sizeof rt_shim_src - 1
        || fclose(f) != 0) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot write: %s", shim,
                      strerror(errno));
        goto done;
    }
    snprintf(dpfx, sizeof dpfx, "-DRT_PFX=%s", prefix);
    snprintf(dpfxu, sizeof dpfxu, "-DRT_PFX_UC=");
    for (i = 0; prefix[i] != '\0'; i++) {
        char ch = prefix[i];
        size_t l = strlen(dpfxu);
        dpfxu[l] = (char)(ch >= 'a' && ch <= 'z' ? ch - 'a' + 'A' : ch);
        dpfxu[l + 1] = '\0';
    }
    snprintf(dhdr, sizeof dhdr, "-DRT_HDR=\"%s.h\"", prefix);
    snprintf(dvhdr, sizeof dvhdr, "-DRT_VHDR=\"%s_vectors.h\"", prefix);
    snprintf(inc, sizeof inc, "-I%s", srcdir);
    a = 0;
    argv[a++] = (char *)(cc != NULL && cc[0] != '\0' ? cc : "cc");
    argv[a++] = (char *)"-std=c99";
    argv[a++] = (char *)"-O2";
    argv[a++] = (char *)"-fPIC";
    argv[a++] = (char *)"-shared";
    argv[a++] = inc;
    argv[a++] = dpfx;
    argv[a++] = dpfxu;
    argv[a++] = dhdr;
    argv[a++] = dvhdr;
    argv[a++] = (char *)"-o";
    argv[a++] = so;
    argv[a++] = shim;
    for (k = 0; k < 3; k++) argv[a++] = src[k];
    argv[a++] = (char *)"-lm";
    argv[a] = NULL;
    if ((st = rt_compile(c, g->dir, argv)) != PZ_OK) goto done;
    g->dl = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (g->dl == NULL) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: dlopen failed: %s", so, dlerror());
        goto done;
    }
    {   /* the generated API itself must be in the object */
        static const char *api[] = {"_init", "_reset", "_output", "_update",
                                    "_status"};
        char name[100];
        for (k = 0; k < 5; k++) {
            snprintf(name, sizeof name, "%s%s", prefix, api[k]);
            if (dlsym(g->dl, name) == NULL) {
                st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: the emitted code defines "
                              "no %s", srcdir, name);
                goto done;
            }
        }
    }
    {
        size_t (*fsize)(void);
        int (*fint)(void);
        double (*fdbl)(void);
        long (*flong)(void);
        *(void **)(&fsize) = dlsym(g->dl, "rt_shim_state_size");
        if (fsize == NULL) {
            st = PZ_ERROR(c, PZ_ERR_INTERNAL, "%s: shim missing", so);
            goto done;
        }
        g->state_size = fsize();
        *(void **)(&fint) = dlsym(g->dl, "rt_shim_ny");
        g->ny = fint();
        *(void **)(&fint) = dlsym(g->dl, "rt_shim_nu");
        g->nu = fint();
        *(void **)(&fint) = dlsym(g->dl, "rt_shim_fixed");
        g->fixed = fint();
        *(void **)(&fdbl) = dlsym(g->dl, "rt_shim_y_fs");
        g->y_fs = fdbl();
        *(void **)(&fdbl) = dlsym(g->dl, "rt_shim_u_fs");
        g->u_fs = fdbl();
        *(void **)(&flong) = dlsym(g->dl, "rt_shim_nvec");
        g->nvec = flong();
        {
            uint32_t (*fu)(void);
            *(void **)(&fu) = dlsym(g->dl, "rt_shim_st_sat_x");
            g->sat_x = fu();
        }
    }
    RT_SYM(init, "rt_shim_init");
    RT_SYM(reset, "rt_shim_reset");
    RT_SYM(output, "rt_shim_output");
    RT_SYM(update, "rt_shim_update");
    RT_SYM(status, "rt_shim_status");
    RT_SYM(vec, "rt_shim_vec");
    if (g->ny < 1 || g->ny > RT_MAX_NY || g->nu < 1 || g->nu > RT_MAX_NU
        || !(g->y_fs > 0.0) || !(g->u_fs > 0.0)) {
        st = PZ_ERROR(c, PZ_ERR_INPUT, "%s: %d inputs, %d outputs, full "
                      "scales %g V and %g V: outside what the loop takes",
                      hdr, g->ny, g->nu, g->y_fs, g->u_fs);
        goto done;
    }
    g->state = pz_calloc(c, 1, g->state_size + 16);
    if (g->state == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    g->init(g->state);
done:
    if (st != PZ_OK)
        rt_gen_free(c, &g);
    else
        *gp = g;
    return st;
}

int rt_gen_ny(const rt_gen *g) { return g->ny; }
int rt_gen_nu(const rt_gen *g) { return g->nu; }
int rt_gen_nx_bytes(const rt_gen *g) { return (int)g->state_size; }
double rt_gen_y_fs(const rt_gen *g) { return g->y_fs; }
double rt_gen_u_fs(const rt_gen *g) { return g->u_fs; }
int rt_gen_fixed(const rt_gen *g) { return g->fixed; }
long rt_gen_nvec(const rt_gen *g) { return g->nvec; }

void rt_gen_vec(const rt_gen *g, long k, double *y, double *uapp, double *u)
{
    g->vec(k, y, uapp, u);
}

void rt_gen_reset(rt_gen *g) { g->reset(g->state); }

void rt_gen_output_frac(rt_gen *g, const double *y, double *u)
{
    g->output(g->state, y, u);
}

void rt_gen_update_frac(rt_gen *g, const double *y, const double *uapp)
{
    g->update(g->state, y, uapp);
}

uint32_t rt_gen_status(const rt_gen *g) { return g->status(g->state); }

/* ---- the loop adapter: volts <-> fractions of full scale --------------- */

static void rt_gen_ops_reset(void *s) { rt_gen_reset((rt_gen *)s); }

static void rt_gen_ops_output(void *s, const double *y, double *u)
{
    rt_gen *g = (rt_gen *)s;
    int j;
    for (j = 0; j < g->ny; j++) g->yf[j] = y[j] / g->y_fs;
    g->output(g->state, g->yf, g->uf);
    for (j = 0; j < g->nu; j++) u[j] = g->uf[j] * g->u_fs * g->amp_gain;
}

static void rt_gen_ops_update(void *s, const double *y, const double *ua)
{
    rt_gen *g = (rt_gen *)s;
    int j;
    for (j = 0; j < g->ny; j++) g->yf[j] = y[j] / g->y_fs;
    for (j = 0; j < g->nu; j++) g->uf[j] = ua[j] / (g->amp_gain * g->u_fs);
    g->update(g->state, g->yf, g->uf);
}

static uint32_t rt_gen_ops_status(const void *s)
{
    /* the sticky saturation bits are the loop's business (RT_F_SAT);
     * report only the generated code's fault and state-overflow bits */
    return rt_gen_status((const rt_gen *)s) & ~3u;
}

void rt_gen_ops(rt_gen *g, rt_ctrl *ops)
{
    ops->s = g;
    ops->ny = g->ny;
    ops->nu = g->nu;
    ops->reset = rt_gen_ops_reset;
    ops->output = rt_gen_ops_output;
    ops->update = rt_gen_ops_update;
    ops->status = rt_gen_ops_status;
    /* a saturated state store: the state is invalid, the loop resets it */
    ops->reset_mask = g->sat_x;
}
