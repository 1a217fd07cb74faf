/* bench_fe.c: assembly benchmark of the fe module (not a test).
 *
 * Part 1, cones: times fe_assemble (element kernel + pattern + scatter +
 * supports + compression of K and M) on structured conical shells of the
 * funnel's size (r 0.33 -> 0.55 m, 0.4 m long, 4 mm GFRP quadrilaterals,
 * clamped narrow rim) refined up to the DOF count given, and the element
 * kernel alone over the same elements.
 * Part 2, the funnel (--funnel SRC MAXDOF): the case meshes/funnel/
 * funnel.yaml (laminated sections: GFRP wall, 24 + 6 PZT patches as offset
 * layers, channels, mounts) meshed by gmsh from funnel.geo at a sequence of
 * element sizes (geometry.lc, passed with -setnumber like the fe stage
 * does: 0.03 ... 0.0042, 1.9e4 ... 5.1e5 DOFs), then, until MAXDOF, the
 * finest mesh split by gmsh (-refine: each quad into four; rows "split
 * N x"); gmsh's meshing or splitting (and reading the .msh) is timed apart
 * and kept out of the assembly rate.
 * Times: CPU time of this process (CLOCK_PROCESS_CPUTIME_ID; the machine
 * is shared, so this is the primary number) and wall time; gmsh's CPU
 * from getrusage(RUSAGE_CHILDREN).  Peak memory: what the context counted
 * (every fe and CHOLMOD allocation) from the start of the assembly, the
 * mesh included; and the process's maximum resident set.
 * Usage: bench_fe [max_dof] [--funnel SRC_DIR max_dof] [--lc LC1,LC2,..]
 * [--msh FILE] (max_dof 0: no cones; --lc: the funnel's element sizes
 * instead of the default sequence; --msh: assemble the funnel case on a
 * ready mesh of funnel.geo instead, no gmsh); markdown tables on stdout.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "core/case.h"
#include "fe/mesh.h"
#include "fe/model.h"
#include "fe/shell.h"
#include "fe/stage.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* CPU time of this process (the machine is shared: the primary rate) */
static double cpu(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double child_cpu(void)
{
    struct rusage ru;
    getrusage(RUSAGE_CHILDREN, &ru);
    return (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec
           + (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
}

static double maxrss_mb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)ru.ru_maxrss / 1024.0;
}

/* a cone of nt (around) x nl (along) quads */
static int cone(pz_ctx *c, int nt, int nl, fe_mesh **m)
{
    int nn = nt * (nl + 1), ne = nt * nl + nt, i, j, e = 0, p = 0, st;
    double *xyz = malloc(3 * (size_t)nn * sizeof(double));
    int *type = malloc((size_t)ne * sizeof(int));
    int *nodes = malloc(4 * (size_t)ne * sizeof(int));
    int *list = malloc((size_t)ne * sizeof(int));
    const double pi = 3.14159265358979323846;
    if (!xyz || !type || !nodes || !list) return PZ_ERR_NOMEM;
    for (i = 0; i < nt; i++)
        for (j = 0; j <= nl; j++) {
            double a = 2 * pi * i / nt, s = (double)j / nl;
            double r = 0.33 + 0.22 * s;
            double *x = xyz + 3 * (i * (nl + 1) + j);
            x[0] = r * cos(a); x[1] = r * sin(a); x[2] = 0.4 * s;
        }
    for (i = 0; i < nt; i++)
        for (j = 0; j < nl; j++) {
            int i2 = (i + 1) % nt;
            type[e++] = FE_QUAD4;
            nodes[p++] = i * (nl + 1) + j; nodes[p++] = i2 * (nl + 1) + j;
            nodes[p++] = i2 * (nl + 1) + j + 1; nodes[p++] = i * (nl + 1) + j + 1;
        }
    for (i = 0; i < nt; i++) { type[e++] = FE_POINT; nodes[p++] = i * (nl + 1); }
    st = fe_mesh_build(c, nn, xyz, e, type, nodes, m);
    for (i = 0; i < nt * nl; i++) list[i] = i;
    if (!st) st = fe_mesh_group_add(c, *m, "shell", 2, nt * nl, list);
    for (i = 0; i < nt; i++) list[i] = nt * nl + i;
    if (!st) st = fe_mesh_group_add(c, *m, "rim", 0, nt, list);
    free(xyz); free(type); free(nodes); free(list);
    return st;
}

static int bench_cones(double maxdof)
{
    int nt;
    printf("### Structured cones (one GFRP ply, quadrilaterals)\n\n");
    printf("| DOF | elements | assembly CPU [s] | assembly wall [s] | "
           "elements/s CPU (assembly) | elements/s wall (assembly) | "
           "elements/s CPU (kernel only) | nnz(K) | peak memory [MB] |\n");
    printf("|---|---|---|---|---|---|---|---|---|\n");
    for (nt = 64; ; nt = (int)(nt * 1.41)) {
        int nl = nt / 4;
        pz_ctx c;
        fe_mesh *m = NULL;
        fe_system *S = NULL;
        fe_material mat;
        fe_ply ply;
        fe_section_def sec;
        fe_support_def sup;
        fe_model md;
        double t0, t1, c0, c1, k0, k1;
        long e, ne = (long)nt * nl;
        if (6.0 * nt * (nl + 1) > maxdof * 1.05) break;
        pz_ctx_init(&c);
        pz_suitesparse_install(&c);
        if (cone(&c, nt, nl, &m) != PZ_OK) return 1;
        fe_material_isotropic(&c, "gfrp", 20e9, 0.3, 1900, &mat);
        ply.mat = &mat; ply.thickness = 4e-3; ply.angle = 0;
        memset(&sec, 0, sizeof(sec));
        sec.name = "wall"; sec.group = "shell"; sec.nply = 1; sec.ply = &ply;
        sec.top_kind = FE_TOP_AWAY_FROM_AXIS; sec.top_dir[2] = 1;
        memset(&sup, 0, sizeof(sup));
        sup.name = "rim"; sup.group = "rim"; sup.fix = 63;
        memset(&md, 0, sizeof(md));
        md.nsection = 1; md.section = &sec; md.nsupport = 1; md.support = &sup;
        c.peak_bytes = c.live_bytes;
        t0 = now();
        c0 = cpu();
        if (fe_assemble(&c, m, &md, &S) != PZ_OK) {
            fprintf(stderr, "%s\n", c.msg);
            return 1;
        }
        c1 = cpu();
        t1 = now();
        /* the kernel alone over the same elements */
        k0 = cpu();
        for (e = 0; e < ne; e++) {
            fe_shell_in in;
            fe_shell_out out;
            fe_layer lay = {&mat, -2e-3, 2e-3, 0, -1, 0};
            int a, b;
            memset(&in, 0, sizeof(in));
            in.type = FE_QUAD4;
            for (a = 0; a < 4; a++)
                for (b = 0; b < 3; b++)
                    in.x[a][b] = m->xyz[3 * m->enode[4 * e + a] + b];
            in.top[0] = in.x[0][0]; in.top[1] = in.x[0][1];
            in.ref[2] = 1; in.ref_any = 1;
            in.nlayer = 1; in.layer = &lay; in.drill = FE_DRILL_DEFAULT;
            fe_shell_element(&c, &in, &out);
        }
        k1 = cpu();
        printf("| %d | %ld | %.3f | %.3f | %.3g | %.3g | %.3g | %lld | %.0f |\n",
               S->n, ne, c1 - c0, t1 - t0, (double)ne / (c1 - c0),
               (double)ne / (t1 - t0), (double)ne / (k1 - k0),
               (long long)S->K->p[S->n], (double)c.peak_bytes / 1048576.0);
        fflush(stdout);
        fe_system_free(&c, &S);
        fe_mesh_free(&c, &m);
    }
    printf("\n");
    return 0;
}

/* The funnel case at element size lc: mesh with gmsh (timed apart), then
 * assemble.  Returns the DOF count (0 on failure). */
static int bench_funnel_one(const char *src, double lc, const char *msh,
                            const char *label, double mesh_wall,
                            double mesh_cpu, const char *tmp)
{
    pz_ctx c;
    pz_registry *reg = NULL;
    pz_case *cs = NULL;
    fe_case_model *cm = NULL;
    fe_mesh *mesh = NULL;
    fe_system *S = NULL;
    char path[4096], ov[4200];
    const char *ovs[1];
    double g0, g1, gc0, gc1, t0, t1, c0, c1;
    int st, n = 0;
    long i, nq = 0, nt3 = 0;
    pz_ctx_init(&c);
    pz_suitesparse_install(&c);
    snprintf(path, sizeof path, "%s/meshes/funnel/funnel.yaml", src);
    if (msh != NULL) snprintf(ov, sizeof ov, "mesh=%s", msh);
    else snprintf(ov, sizeof ov, "geometry.lc=%.6g", lc);
    ovs[0] = ov;
    st = pz_registry_new(&c, &reg);
    if (!st) st = pz_registry_add(&c, reg, "fe", fe_keys, fe_nkeys);
    if (!st) st = pz_case_load(&c, path, ovs, 1, &cs);
    if (!st) st = pz_case_check(&c, cs, reg) < 0 ? c.status : PZ_OK;
    if (!st) st = fe_case_model_read(&c, cs, &cm);
    g0 = now();
    gc0 = child_cpu();
    if (!st) st = fe_case_mesh(&c, cs, cm, tmp, &mesh);
    gc1 = child_cpu();
    g1 = now();
    if (!st) {
        c.peak_bytes = c.live_bytes;
        t0 = now();
        c0 = cpu();
        st = fe_assemble(&c, mesh, &cm->model, &S);
        c1 = cpu();
        t1 = now();
    }
    if (st) {
        fprintf(stderr, "bench_fe: funnel lc %g: %s\n", lc, c.msg);
    } else {
        for (i = 0; i < mesh->nelem; i++) {
            nq += mesh->etype[i] == FE_QUAD4;
            nt3 += mesh->etype[i] == FE_TRI3;
        }
        n = S->n;
        if (label != NULL) printf("| %s ", label);
        else if (msh != NULL) printf("| %s ", msh);
        else printf("| %.4g ", lc);
        if (label != NULL) {        /* meshed by the caller */
            g1 += mesh_wall;
            gc1 += mesh_cpu;
        }
        printf("| %d | %ld | %ld / %ld | %.1f (%.1f CPU) | %.3f | "
               "%.3f | %.3g | %.3g | %lld | %.0f | %.0f |\n",
               S->n, S->nelem, nq, nt3, g1 - g0, gc1 - gc0, c1 - c0,
               t1 - t0, (double)S->nelem / (c1 - c0),
               (double)S->nelem / (t1 - t0), (long long)S->K->p[S->n],
               (double)c.peak_bytes / 1048576.0, maxrss_mb());
        fflush(stdout);
    }
    fe_system_free(&c, &S);
    fe_mesh_free(&c, &mesh);
    fe_case_model_free(&c, &cm);
    pz_case_free(&c, &cs);
    pz_registry_free(&c, &reg);
    return n;
}

static int bench_funnel(const char *src, double maxdof, const char *lclist,
                        const char *msh)
{
    /* the default lc = 0.03 gives 19138 DOFs, 0.0042 5.1e5 (DOFs ~
     * lc^-1.85: the patches and mounts have their own sizes; meshing
     * 0.0042 takes gmsh 135 s of CPU, mostly the Blossom recombination, so
     * the finer sizes are made by splitting): refined until the first mesh
     * of at least maxdof, or the sizes of --lc */
    double lcs[16] = {0.03, 0.02, 0.014, 0.01, 0.007, 0.0042};
    size_t nlc = 6, k;
    char tmp[] = "/tmp/bench_fe_XXXXXX", path[4200];
    int n = 0, nref = 0;
    double gwall = 0, gcpu = 0;
    if (lclist != NULL) {
        const char *p = lclist;
        char *end;
        for (nlc = 0; nlc < 16 && *p; p = *end ? end + 1 : end) {
            lcs[nlc++] = strtod(p, &end);
            if (end == p) return 1;
        }
    }
    if (mkdtemp(tmp) == NULL) { perror("mkdtemp"); return 1; }
    printf("### The funnel (meshes/funnel/funnel.yaml meshed by gmsh at "
           "geometry.lc)\n\n");
    printf("| lc [m] | DOF | shell elements | quads / triangles | gmsh + read "
           "wall [s] (gmsh CPU) | assembly CPU [s] | assembly wall [s] | "
           "elements/s CPU | elements/s wall | nnz(K) | peak memory [MB] | "
           "max RSS [MB] |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    if (msh != NULL) nlc = 1;
    for (k = 0; k < nlc; k++) {
        n = bench_funnel_one(src, lcs[k], msh, NULL, 0, 0, tmp);
        if (n == 0) goto fail;
        if (n >= maxdof) break;
    }
    /* beyond the sizes: gmsh splits the finest mesh (-refine: every quad
     * into four, new nodes on the edges) until maxdof */
    while (msh == NULL && n > 0 && n < maxdof) {
        char cmd[8300], from[4096], to[4096], label[64];
        double w0, c0, w1, c1;
        snprintf(from, sizeof from, "%s/mesh.msh", tmp);
        snprintf(to, sizeof to, "%s/mesh_r.msh", tmp);
        snprintf(cmd, sizeof cmd, "gmsh %s -refine -format msh41 -nt 1 -o %s "
                 ">%s/refine.log 2>&1", from, to, tmp);
        w0 = now();
        c0 = child_cpu();
        if (system(cmd) != 0 || rename(to, from) != 0) {
            fprintf(stderr, "bench_fe: %s failed\n", cmd);
            goto fail;
        }
        c1 = child_cpu();
        w1 = now();
        nref++;
        snprintf(label, sizeof label, "%.4g, split %d x", lcs[k < nlc ? k : nlc - 1],
                 nref);
        n = bench_funnel_one(src, 0, from, label, w1 - w0 + gwall, c1 - c0 + gcpu,
                             tmp);
        gwall += w1 - w0;
        gcpu += c1 - c0;
    }
    snprintf(path, sizeof path, "%s/mesh.msh", tmp);
    unlink(path);
    snprintf(path, sizeof path, "%s/refine.log", tmp);
    unlink(path);
    rmdir(tmp);
    printf("\n");
    return 0;
fail:
    snprintf(path, sizeof path, "%s/mesh.msh", tmp);
    unlink(path);
    rmdir(tmp);
    return 1;
}

int main(int argc, char **argv)
{
    double maxdof = argc > 1 ? atof(argv[1]) : 1e6, fmax = 0;
    const char *src = NULL, *lcl = NULL, *msh = NULL;
    int k;
    for (k = 2; k < argc; k++) {
        if (strcmp(argv[k], "--funnel") == 0 && k + 2 < argc) {
            src = argv[k + 1];
            fmax = atof(argv[k + 2]);
            k += 2;
        } else if (strcmp(argv[k], "--lc") == 0 && k + 1 < argc) {
            lcl = argv[++k];
        } else if (strcmp(argv[k], "--msh") == 0 && k + 1 < argc) {
            msh = argv[++k];
        } else {
            fprintf(stderr, "usage: bench_fe [max_dof] [--funnel SRC_DIR "
                    "max_dof] [--lc LC1,LC2,...] [--msh FILE]\n");
            return 2;
        }
    }
    if (maxdof > 0 && bench_cones(maxdof)) return 1;
    if (src != NULL) return bench_funnel(src, fmax, lcl, msh);
    return 0;
}
