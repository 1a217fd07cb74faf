/* fz_targets.c: the table of fuzz targets and the file helpers of the
 * replay programs (see fz_targets.h). */
#include "fz_targets.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int fz_entry_mm_dense(const uint8_t *data, size_t size);
int fz_entry_mm_sparse(const uint8_t *data, size_t size);
int fz_entry_yaml(const uint8_t *data, size_t size);
int fz_entry_case(const uint8_t *data, size_t size);
int fz_entry_manifest(const uint8_t *data, size_t size);
#ifdef PZ_FUZZ_HAVE_GMSH
int fz_entry_gmsh(const uint8_t *data, size_t size);
#endif

const fz_target fz_targets[] = {
    {"mm_dense", fz_entry_mm_dense},
    {"mm_sparse", fz_entry_mm_sparse},
    {"yaml", fz_entry_yaml},
    {"case", fz_entry_case},
    {"manifest", fz_entry_manifest},
#ifdef PZ_FUZZ_HAVE_GMSH
    {"gmsh", fz_entry_gmsh},
#endif
    {NULL, NULL}};

const fz_target *fz_target_find(const char *name)
{
    const fz_target *t;
    for (t = fz_targets; t->name != NULL; t++)
        if (strcmp(t->name, name) == 0) return t;
    return NULL;
}

int fz_read_file(const char *path, uint8_t **buf, size_t *len)
{
    FILE *f = fopen(path, "rb");
    uint8_t *b = NULL;
    size_t cap = 0, n = 0, r;
    *buf = NULL;
    *len = 0;
    if (f == NULL) return -1;
    for (;;) {
        if (n == cap) {
            uint8_t *nb;
            cap = cap ? 2 * cap : 65536;
            nb = (uint8_t *)realloc(b, cap);
            if (nb == NULL) {
                free(b);
                fclose(f);
                return -1;
            }
            b = nb;
        }
        r = fread(b + n, 1, cap - n, f);
        n += r;
        if (r == 0) break;
    }
    if (ferror(f)) {
        free(b);
        fclose(f);
        return -1;
    }
    fclose(f);
    *buf = b;
    *len = n;
    return 0;
}

static int fz_cmp(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

int fz_list_dir(const char *dir, char ***paths, int *n)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    char **v = NULL;
    int cap = 0, k = 0;
    *paths = NULL;
    *n = 0;
    if (d == NULL) return 0;
    while ((e = readdir(d)) != NULL) {
        struct stat sb;
        size_t l = strlen(dir) + strlen(e->d_name) + 2;
        char *p;
        if (e->d_name[0] == '.') continue;          /* ., .., .gitkeep */
        p = (char *)malloc(l);
        if (p == NULL) goto fail;
        snprintf(p, l, "%s/%s", dir, e->d_name);
        if (stat(p, &sb) != 0 || !S_ISREG(sb.st_mode)) {
            free(p);
            continue;
        }
        if (k == cap) {
            char **nv;
            cap = cap ? 2 * cap : 64;
            nv = (char **)realloc(v, (size_t)cap * sizeof(*v));
            if (nv == NULL) {
                free(p);
                goto fail;
            }
            v = nv;
        }
        v[k++] = p;
    }
    closedir(d);
    if (k > 1) qsort(v, (size_t)k, sizeof(*v), fz_cmp);
    *paths = v;
    *n = k;
    return 0;
fail:
    while (k > 0) free(v[--k]);
    free(v);
    closedir(d);
    return -1;
}
