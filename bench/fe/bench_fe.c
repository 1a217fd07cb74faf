/* bench_fe.c: assembly benchmark of the fe module (not a test).
 *
 * Times fe_assemble (element kernel + triplets + CHOLMOD compression) on
 * structured conical shells of the funnel's size (r 0.33 -> 0.55 m, 0.4 m
 * long, 4 mm GFRP, clamped narrow rim) refined up to the DOF count given,
 * and reports elements per second of the whole assembly, of the element
 * kernel alone, and the peak memory counted by the context.
 * Usage: bench_fe [max_dof]   (default 1e6); one line per mesh, a
 * markdown table on stdout.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fe/mesh.h"
#include "fe/model.h"
#include "fe/shell.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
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

int main(int argc, char **argv)
{
    double maxdof = argc > 1 ? atof(argv[1]) : 1e6;
    int nt;
    printf("| DOF | elements | assembly [s] | elements/s (assembly) | "
           "elements/s (kernel only) | nnz(K) | peak memory [MB] |\n");
    printf("|---|---|---|---|---|---|---|\n");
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
        double t0, t1, tk0, tk1;
        long e;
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
        if (fe_assemble(&c, m, &md, &S) != PZ_OK) {
            fprintf(stderr, "%s\n", c.msg);
            return 1;
        }
        t1 = now();
        /* the kernel alone over the same elements */
        tk0 = now();
        for (e = 0; e < (long)nt * nl; e++) {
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
        tk1 = now();
        printf("| %d | %ld | %.3f | %.3g | %.3g | %lld | %.0f |\n", S->n,
               (long)nt * nl, t1 - t0, nt * nl / (t1 - t0),
               nt * nl / (tk1 - tk0), (long long)S->K->p[S->n],
               (double)c.peak_bytes / 1048576.0);
        fflush(stdout);
        fe_system_free(&c, &S);
        fe_mesh_free(&c, &m);
    }
    return 0;
}
