/* stage.c: stage folders written atomically, manifests, input records and
 * freshness (see core/stage.h for the contract and the manifest layout).
 *
 * Commit protocol: hash every file of <stage>.tmp/ -> write manifest.yaml
 * (via manifest.yaml.part, fsync, rename) -> fsync the folder ->
 * renameat2(tmp, final, RENAME_EXCHANGE) when a final folder exists (the two
 * names swap in one step, so a reader sees the old or the new folder,
 * never none) or rename(tmp, final) -> fsync OUTDIR -> delete the old
 * folder, which now sits at the tmp name.  A reader verifies every file's
 * hash, so a folder that was changed by hand, or that a crash left
 * incomplete, is refused rather than read.
 */
#include "core/stage.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "core/hash.h"

/* ---- file-system helpers --------------------------------------------- */

int pz_mkdirs(pz_ctx *c, const char *path)
{
    char *tmp = pz_strdup(c, path);
    size_t k, n;
    int st = PZ_OK;
    if (tmp == NULL) return PZ_ERR_NOMEM;
    n = strlen(tmp);
    for (k = 1; k <= n; k++) {
        if (tmp[k] == '/' || tmp[k] == '\0') {
            char save = tmp[k];
            tmp[k] = '\0';
            if (mkdir(tmp, 0777) != 0 && errno != EEXIST) {
                st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot create folder: %s",
                              tmp, strerror(errno));
                break;
            }
            tmp[k] = save;
        }
    }
    if (st == PZ_OK) {
        struct stat sb;
        if (stat(path, &sb) != 0 || !S_ISDIR(sb.st_mode))
            st = PZ_ERROR(c, PZ_ERR_IO, "%s: not a folder", path);
    }
    pz_free(c, tmp);
    return st;
}

static int pz_rm_cb(const char *p, const struct stat *sb, int flag,
                    struct FTW *ftw)
{
    (void)sb;
    (void)ftw;
    if (flag == FTW_DP) return rmdir(p);
    return unlink(p);
}

static int pz_path_is_safe(const char *path)
{
    const char *p = path;
    if (path == NULL || path[0] == '\0') return 0;
    if (strcmp(path, "/") == 0) return 0;
    while ((p = strstr(p, "..")) != NULL) {
        int start = (p == path) || p[-1] == '/';
        int end = p[2] == '\0' || p[2] == '/';
        if (start && end) return 0;
        p += 2;
    }
    return 1;
}

int pz_rmtree(pz_ctx *c, const char *path)
{
    struct stat sb;
    if (!pz_path_is_safe(path))
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "refusing to delete '%s'", path);
    if (lstat(path, &sb) != 0) {
        if (errno == ENOENT) return PZ_OK;
        return PZ_ERROR(c, PZ_ERR_IO, "%s: %s", path, strerror(errno));
    }
    if (!S_ISDIR(sb.st_mode)) {
        if (unlink(path) != 0)
            return PZ_ERROR(c, PZ_ERR_IO, "%s: cannot delete: %s", path,
                            strerror(errno));
        return PZ_OK;
    }
    if (nftw(path, pz_rm_cb, 16, FTW_DEPTH | FTW_PHYS) != 0)
        return PZ_ERROR(c, PZ_ERR_IO, "%s: cannot delete: %s", path,
                        strerror(errno));
    return PZ_OK;
}

int pz_read_file(pz_ctx *c, const char *path, char **buf, size_t *len)
{
    FILE *f;
    long n;
    char *b = NULL;
    int st = PZ_OK;
    *buf = NULL;
    if (len) *len = 0;
    f = fopen(path, "rb");
    if (f == NULL) {
        return PZ_ERROR(c, errno == ENOENT ? PZ_ERR_INPUT : PZ_ERR_IO,
                        "%s: cannot open: %s", path, strerror(errno));
    }
    if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 ||
        fseek(f, 0, SEEK_SET) != 0) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot read (not a file?)", path);
        goto done;
    }
    b = (char *)pz_malloc(c, (size_t)n + 1, 1);
    if (b == NULL) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    if (n > 0 && fread(b, 1, (size_t)n, f) != (size_t)n) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: read error", path);
        goto done;
    }
    b[n] = '\0';
    *buf = b;
    b = NULL;
    if (len) *len = (size_t)n;
done:
    pz_free(c, b);
    fclose(f);
    return st;
}

static int pz_fsync_path(const char *path, int dir)
{
    int fd = open(path, dir ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
    int r;
    if (fd < 0) return -1;
    r = fsync(fd);
    close(fd);
    return r;
}

int pz_write_file(pz_ctx *c, const char *path, const char *buf, size_t len)
{
    char *part = pz_asprintf(c, "%s.part", path);
    FILE *f;
    int st = PZ_OK;
    if (part == NULL) return PZ_ERR_NOMEM;
    f = fopen(part, "wb");
    if (f == NULL) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot write: %s", part,
                      strerror(errno));
        goto done;
    }
    if ((len > 0 && fwrite(buf, 1, len, f) != len) || fflush(f) != 0 ||
        fsync(fileno(f)) != 0) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: write error: %s", part,
                      strerror(errno));
        fclose(f);
        unlink(part);
        goto done;
    }
    fclose(f);
    if (rename(part, path) != 0) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot rename into place: %s",
                      path, strerror(errno));
        unlink(part);
    }
done:
    pz_free(c, part);
    return st;
}

void pz_kill_point(const char *name)
{
    const char *want = getenv("PIEZOSHELL_KILL_AT");
    if (want != NULL && strcmp(want, name) == 0) raise(SIGKILL);
}

/* ---- listing a folder, sorted, recursively --------------------------- */

typedef struct pz_names {
    int n, cap;
    char **v;
} pz_names;

static void pz_names_free(pz_ctx *c, pz_names *l)
{
    int k;
    for (k = 0; k < l->n; k++) pz_free(c, l->v[k]);
    pz_free(c, l->v);
    l->v = NULL;
    l->n = l->cap = 0;
}

static int pz_names_push(pz_ctx *c, pz_names *l, char *s)
{
    if (s == NULL) return PZ_ERR_NOMEM;
    if (l->n == l->cap) {
        int cap = l->cap ? 2 * l->cap : 16;
        char **v = (char **)pz_realloc(c, l->v, (size_t)cap, sizeof(char *));
        if (v == NULL) {
            pz_free(c, s);
            return PZ_ERR_NOMEM;
        }
        l->v = v;
        l->cap = cap;
    }
    l->v[l->n++] = s;
    return PZ_OK;
}

static int pz_cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Files below root/rel (regular files only), as paths relative to root. */
static int pz_list_files(pz_ctx *c, const char *root, const char *rel,
                         pz_names *out)
{
    char *dirpath = rel[0] ? pz_asprintf(c, "%s/%s", root, rel)
                           : pz_strdup(c, root);
    DIR *d;
    struct dirent *e;
    int st = PZ_OK;
    if (dirpath == NULL) return PZ_ERR_NOMEM;
    d = opendir(dirpath);
    if (d == NULL) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot list: %s", dirpath,
                      strerror(errno));
        pz_free(c, dirpath);
        return st;
    }
    while (st == PZ_OK && (e = readdir(d)) != NULL) {
        char *sub, *full;
        struct stat sb;
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        sub = rel[0] ? pz_asprintf(c, "%s/%s", rel, e->d_name)
                     : pz_strdup(c, e->d_name);
        full = pz_asprintf(c, "%s/%s", dirpath, e->d_name);
        if (sub == NULL || full == NULL) {
            pz_free(c, sub);
            pz_free(c, full);
            st = PZ_ERR_NOMEM;
            break;
        }
        if (lstat(full, &sb) != 0) {
            st = PZ_ERROR(c, PZ_ERR_IO, "%s: %s", full, strerror(errno));
            pz_free(c, sub);
        } else if (S_ISDIR(sb.st_mode)) {
            st = pz_list_files(c, root, sub, out);
            pz_free(c, sub);
        } else {
            st = pz_names_push(c, out, sub);
        }
        pz_free(c, full);
    }
    closedir(d);
    pz_free(c, dirpath);
    if (st == PZ_OK && rel[0] == '\0' && out->n > 1)
        qsort(out->v, (size_t)out->n, sizeof(char *), pz_cmp_str);
    return st;
}

/* ---- the input record ------------------------------------------------ */

int pz_record_new(pz_ctx *c, pz_record **r)
{
    pz_record *rec;
    int st = PZ_OK;
    *r = NULL;
    rec = (pz_record *)pz_calloc(c, 1, sizeof(pz_record));
    if (rec == NULL) return PZ_ERR_NOMEM;
    rec->map = pz_ynode_new_map(c);
    if (rec->map == NULL) st = PZ_ERR_NOMEM;
    if (st == PZ_OK) st = pz_ymap_set_str(c, rec->map, "build_id", pz_build_id());
    if (st == PZ_OK) st = pz_ymap_set(c, rec->map, "sections", pz_ynode_new_map(c));
    if (st == PZ_OK) st = pz_ymap_set(c, rec->map, "overrides", pz_ynode_new_seq(c));
    if (st == PZ_OK) st = pz_ymap_set(c, rec->map, "files", pz_ynode_new_map(c));
    if (st == PZ_OK) st = pz_ymap_set(c, rec->map, "upstream", pz_ynode_new_map(c));
    if (st != PZ_OK) {
        pz_record_free(c, &rec);
        return st;
    }
    *r = rec;
    return PZ_OK;
}

void pz_record_free(pz_ctx *c, pz_record **r)
{
    if (r == NULL || *r == NULL) return;
    pz_ynode_free(c, (*r)->map);
    pz_free(c, *r);
    *r = NULL;
}

/* Set rec.<group>.<name> = value, with the name as one key (a file name may
 * contain dots, so pz_ymap_set_at's dotted path is not used). */
static int pz_record_put(pz_ctx *c, pz_record *r, const char *group,
                         const char *name, const char *value)
{
    pz_ynode *g = pz_ymap_get(r->map, group);
    if (g == NULL) return PZ_ERROR(c, PZ_ERR_INTERNAL, "record lacks %s", group);
    return pz_ymap_set(c, g, name, pz_ynode_new_str(c, value));
}

int pz_record_section(pz_ctx *c, pz_record *r, const pz_case *cs,
                      const char *section)
{
    const pz_ynode *n = pz_ymap_get(cs->doc->root, section);
    char hex[PZ_HASH_HEX];
    char *canon = NULL;
    size_t len = 0;
    int st;
    if (n == NULL) return pz_record_put(c, r, "sections", section, "absent");
    st = pz_yaml_canonical(c, n, &canon, &len);
    if (st != PZ_OK) return st;
    pz_hash_hex(pz_hash_bytes(canon, len), hex);
    pz_free(c, canon);
    return pz_record_put(c, r, "sections", section, hex);
}

int pz_record_file(pz_ctx *c, pz_record *r, const char *path)
{
    uint64_t h;
    char hex[PZ_HASH_HEX];
    char *canon;
    int st = pz_hash_file(c, path, &h, NULL);
    if (st != PZ_OK) {
        /* the stage cannot read it either: the user's input is at fault */
        c->status = PZ_ERR_INPUT;
        return PZ_ERR_INPUT;
    }
    pz_hash_hex(h, hex);
    /* Recorded by its canonical path, so that the record does not depend
     * on the folder the command was started from. */
    canon = realpath(path, NULL);
    st = pz_record_put(c, r, "files", canon ? canon : path, hex);
    free(canon);
    return st;
}

int pz_record_upstream(pz_ctx *c, pz_record *r, const char *outdir,
                       const char *stage)
{
    char *mf = pz_asprintf(c, "%s/%s/manifest.yaml", outdir, stage);
    uint64_t h;
    char hex[PZ_HASH_HEX];
    struct stat sb;
    int st;
    if (mf == NULL) return PZ_ERR_NOMEM;
    if (stat(mf, &sb) != 0) {
        st = PZ_ERROR(c, PZ_ERR_INPUT,
                      "%s/%s: no %s stage output (run 'piezoshell %s' on "
                      "the case first)", outdir, stage, stage, stage);
        pz_free(c, mf);
        return st;
    }
    st = pz_hash_file(c, mf, &h, NULL);
    pz_free(c, mf);
    if (st != PZ_OK) return st;
    pz_hash_hex(h, hex);
    return pz_record_put(c, r, "upstream", stage, hex);
}

int pz_record_overrides(pz_ctx *c, pz_record *r, const pz_case *cs,
                        const char *const *sections)
{
    pz_ynode *seq = pz_ymap_get(r->map, "overrides");
    int k, st = PZ_OK;
    for (k = 0; st == PZ_OK && k < cs->noverrides; k++) {
        const char *o = cs->overrides[k];
        const char *const *s;
        for (s = sections; s != NULL && *s != NULL; s++) {
            size_t n = strlen(*s);
            if (strncmp(o, *s, n) == 0 && (o[n] == '.' || o[n] == '=')) {
                st = pz_yseq_push(c, seq, pz_ynode_new_str(c, o));
                break;
            }
        }
    }
    return st;
}

/* ---- writing --------------------------------------------------------- */

struct pz_stage_writer {
    char *outdir;       /* OUTDIR                       */
    char *stage;        /* stage name                   */
    char *tmp;          /* OUTDIR/<stage>.tmp           */
    char *final;        /* OUTDIR/<stage>               */
    pz_ynode *manifest; /* mapping; stages fill 'data'  */
};

static void pz_writer_free(pz_ctx *c, pz_stage_writer **w)
{
    if (w == NULL || *w == NULL) return;
    pz_free(c, (*w)->outdir);
    pz_free(c, (*w)->stage);
    pz_free(c, (*w)->tmp);
    pz_free(c, (*w)->final);
    pz_ynode_free(c, (*w)->manifest);
    pz_free(c, *w);
    *w = NULL;
}

int pz_stage_begin(pz_ctx *c, const char *outdir, const char *stage,
                   pz_stage_writer **w)
{
    pz_stage_writer *s;
    int st;
    *w = NULL;
    s = (pz_stage_writer *)pz_calloc(c, 1, sizeof(*s));
    if (s == NULL) return PZ_ERR_NOMEM;
    s->outdir = pz_strdup(c, outdir);
    s->stage = pz_strdup(c, stage);
    s->tmp = pz_asprintf(c, "%s/%s.tmp", outdir, stage);
    s->final = pz_asprintf(c, "%s/%s", outdir, stage);
    s->manifest = pz_ynode_new_map(c);
    if (!s->outdir || !s->stage || !s->tmp || !s->final || !s->manifest) {
        pz_writer_free(c, &s);
        return PZ_ERR_NOMEM;
    }
    st = pz_mkdirs(c, outdir);
    if (st == PZ_OK) st = pz_rmtree(c, s->tmp);    /* left by a crash */
    if (st == PZ_OK && mkdir(s->tmp, 0777) != 0)
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot create: %s", s->tmp,
                      strerror(errno));
    if (st == PZ_OK) st = pz_ymap_set(c, s->manifest, "data", pz_ynode_new_map(c));
    if (st != PZ_OK) {
        pz_writer_free(c, &s);
        return st;
    }
    *w = s;
    return PZ_OK;
}

const char *pz_stage_dir(const pz_stage_writer *w) { return w->tmp; }

char *pz_stage_path(pz_ctx *c, const pz_stage_writer *w, const char *name)
{
    return pz_asprintf(c, "%s/%s", w->tmp, name);
}

int pz_stage_write_dense(pz_ctx *c, const pz_stage_writer *w,
                         const char *name, const pz_mat *A,
                         const char *comment)
{
    char *p = pz_stage_path(c, w, name);
    int st;
    if (p == NULL) return PZ_ERR_NOMEM;
    st = pz_mm_write_dense(c, p, A, comment);
    pz_free(c, p);
    return st;
}

int pz_stage_write_sparse(pz_ctx *c, const pz_stage_writer *w,
                          const char *name, const pz_sparse *A,
                          const char *comment)
{
    char *p = pz_stage_path(c, w, name);
    int st;
    if (p == NULL) return PZ_ERR_NOMEM;
    st = pz_mm_write_sparse(c, p, A, comment);
    pz_free(c, p);
    return st;
}

pz_ynode *pz_stage_manifest(pz_stage_writer *w) { return w->manifest; }

void pz_stage_abort(pz_ctx *c, pz_stage_writer **w)
{
    if (w == NULL || *w == NULL) return;
    {
        int saved = c->status;
        char msg[PZ_MSG_LEN];
        memcpy(msg, c->msg, sizeof(msg));
        pz_rmtree(c, (*w)->tmp);      /* best effort; keep the root cause */
        c->status = saved;
        memcpy(c->msg, msg, sizeof(msg));
    }
    pz_writer_free(c, w);
}

/* Build the manifest tree: fixed keys first, then the stage's data. */
static int pz_manifest_build(pz_ctx *c, pz_stage_writer *w,
                             const char *casename, const pz_record *rec,
                             pz_ynode **out)
{
    pz_ynode *m = pz_ynode_new_map(c), *files = NULL, *data;
    pz_names names = {0, 0, NULL};
    int st = PZ_OK, k;
    *out = NULL;
    if (m == NULL) return PZ_ERR_NOMEM;
    st = pz_ymap_set_int(c, m, "piezoshell_manifest", 1);
    if (st == PZ_OK) st = pz_ymap_set_str(c, m, "stage", w->stage);
    if (st == PZ_OK) st = pz_ymap_set_str(c, m, "case", casename ? casename : "");
    if (st == PZ_OK) st = pz_ymap_set_str(c, m, "tool.version", pz_version());
    if (st == PZ_OK) st = pz_ymap_set_str(c, m, "tool.build_id", pz_build_id());
    if (st == PZ_OK)
        st = pz_ymap_set(c, m, "inputs",
                         rec ? pz_ynode_dup(c, rec->map) : pz_ynode_new_map(c));
    if (st == PZ_OK) st = pz_list_files(c, w->tmp, "", &names);
    if (st == PZ_OK) {
        files = pz_ynode_new_map(c);
        if (files == NULL) st = PZ_ERR_NOMEM;
    }
    for (k = 0; st == PZ_OK && k < names.n; k++) {
        char *p = pz_asprintf(c, "%s/%s", w->tmp, names.v[k]);
        uint64_t h = 0, bytes = 0;
        char hex[PZ_HASH_HEX];
        pz_ynode *e;
        if (p == NULL) {
            st = PZ_ERR_NOMEM;
            break;
        }
        if (strcmp(names.v[k], "manifest.yaml") == 0) {
            pz_free(c, p);
            continue;
        }
        st = pz_hash_file(c, p, &h, &bytes);
        pz_free(c, p);
        if (st != PZ_OK) break;
        pz_hash_hex(h, hex);
        e = pz_ynode_new_map(c);
        if (e == NULL) {
            st = PZ_ERR_NOMEM;
            break;
        }
        st = pz_ymap_set_str(c, e, "xxh3", hex);
        if (st == PZ_OK) st = pz_ymap_set_int(c, e, "bytes", (long)bytes);
        if (st == PZ_OK) st = pz_ymap_set(c, files, names.v[k], e);
        else pz_ynode_free(c, e);
    }
    if (st == PZ_OK) {
        st = pz_ymap_set(c, m, "files", files);
        files = NULL;
    }
    data = pz_ymap_get(w->manifest, "data");
    if (st == PZ_OK)
        st = pz_ymap_set(c, m, "data",
                         data ? pz_ynode_dup(c, data) : pz_ynode_new_map(c));
    pz_ynode_free(c, files);
    pz_names_free(c, &names);
    if (st != PZ_OK) {
        pz_ynode_free(c, m);
        return st;
    }
    *out = m;
    return PZ_OK;
}

int pz_stage_commit(pz_ctx *c, pz_stage_writer **wp, const char *casename,
                    const pz_record *rec)
{
    pz_stage_writer *w = *wp;
    pz_ynode *m = NULL;
    char *text = NULL, *mpath = NULL;
    size_t len = 0;
    struct stat sb;
    int st;
    st = pz_manifest_build(c, w, casename, rec, &m);
    if (st == PZ_OK) st = pz_yaml_emit(c, m, &text, &len);
    if (st == PZ_OK) {
        mpath = pz_asprintf(c, "%s/manifest.yaml", w->tmp);
        if (mpath == NULL) st = PZ_ERR_NOMEM;
    }
    pz_kill_point("commit:before-manifest");
    if (st == PZ_OK) st = pz_write_file(c, mpath, text, len);
    if (st == PZ_OK && pz_fsync_path(w->tmp, 1) != 0)
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: fsync: %s", w->tmp, strerror(errno));
    pz_kill_point("commit:before-swap");
    if (st == PZ_OK) {
        if (lstat(w->final, &sb) == 0) {
            if (renameat2(AT_FDCWD, w->tmp, AT_FDCWD, w->final,
                          RENAME_EXCHANGE) != 0)
                st = PZ_ERROR(c, PZ_ERR_IO,
                              "%s: cannot swap the new folder into place: %s",
                              w->final, strerror(errno));
        } else if (rename(w->tmp, w->final) != 0) {
            st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot move into place: %s",
                          w->final, strerror(errno));
        }
    }
    if (st == PZ_OK) {
        pz_fsync_path(w->outdir, 1);
        pz_kill_point("commit:after-swap");
        st = pz_rmtree(c, w->tmp);     /* the old folder, now at tmp */
    }
    pz_free(c, text);
    pz_free(c, mpath);
    pz_ynode_free(c, m);
    if (st != PZ_OK) {
        pz_stage_abort(c, wp);
        return st;
    }
    pz_writer_free(c, wp);
    return PZ_OK;
}

/* ---- reading --------------------------------------------------------- */

void pz_stage_in_free(pz_ctx *c, pz_stage_in **in)
{
    if (in == NULL || *in == NULL) return;
    pz_free(c, (*in)->dir);
    pz_ydoc_free(c, &(*in)->manifest);
    pz_free(c, *in);
    *in = NULL;
}

static int pz_relpath_ok(const char *p)
{
    return p[0] != '\0' && p[0] != '/' && pz_path_is_safe(p) &&
           strstr(p, "..") == NULL;
}

/* Verify the manifest of dir against the files there. */
static int pz_stage_verify(pz_ctx *c, const char *dir, const char *stage,
                           const pz_ydoc *doc)
{
    const pz_ynode *root = doc->root, *v, *files;
    pz_names names = {0, 0, NULL};
    char where[256];
    int st = PZ_OK, k;
    long ver = 0;
    v = pz_ymap_get(root, "piezoshell_manifest");
    if (v == NULL || v->kind != PZ_Y_SCALAR ||
        pz_ynode_int(c, doc, v, "piezoshell_manifest", &ver) != PZ_OK ||
        ver != 1) {
        pz_ctx_clear(c);
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "%s: not a piezoshell manifest (piezoshell_manifest: 1 "
                        "missing)", doc->path);
    }
    v = pz_ymap_get(root, "stage");
    if (v == NULL || v->kind != PZ_Y_SCALAR || strcmp(v->str, stage) != 0)
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "%s: manifest of stage '%s', expected '%s'", doc->path,
                        (v && v->str) ? v->str : "?", stage);
    files = pz_ymap_get(root, "files");
    if (files == NULL || files->kind != PZ_Y_MAP)
        return PZ_ERROR(c, PZ_ERR_INPUT, "%s: manifest has no 'files' map",
                        doc->path);
    for (k = 0; k < files->n; k++) {
        const char *name = files->keys[k]->str;
        const pz_ynode *e = files->vals[k], *hx, *by;
        char *p;
        uint64_t h = 0, bytes = 0;
        long want_bytes = -1;
        char hex[PZ_HASH_HEX];
        pz_ynode_where(doc, files->keys[k], where, sizeof(where));
        if (!pz_relpath_ok(name))
            return PZ_ERROR(c, PZ_ERR_INPUT, "%s: bad file name '%s'", where,
                            name);
        hx = pz_ymap_get(e, "xxh3");
        by = pz_ymap_get(e, "bytes");
        if (hx == NULL || hx->kind != PZ_Y_SCALAR || by == NULL ||
            pz_ynode_int(c, doc, by, "bytes", &want_bytes) != PZ_OK)
            return PZ_ERROR(c, PZ_ERR_INPUT,
                            "%s: entry for '%s' needs xxh3 and bytes", where,
                            name);
        p = pz_asprintf(c, "%s/%s", dir, name);
        if (p == NULL) return PZ_ERR_NOMEM;
        {
            struct stat fsb;
            if (stat(p, &fsb) != 0 || access(p, R_OK) != 0) {
                st = PZ_ERROR(c, PZ_ERR_INPUT,
                              "%s: %s is listed in the manifest but missing "
                              "(the folder is incomplete or was changed)",
                              dir, name);
                pz_free(c, p);
                return st;
            }
            if (!S_ISREG(fsb.st_mode)) {
                st = PZ_ERROR(c, PZ_ERR_INPUT,
                              "%s: %s is listed in the manifest as a file "
                              "but is not a regular file", where, name);
                pz_free(c, p);
                return st;
            }
        }
        st = pz_hash_file(c, p, &h, &bytes);
        pz_free(c, p);
        if (st != PZ_OK) return st;
        pz_hash_hex(h, hex);
        if ((long)bytes != want_bytes || strcmp(hex, hx->str) != 0)
            return PZ_ERROR(c, PZ_ERR_INPUT,
                            "%s/%s: content does not match its manifest "
                            "(hash %s, manifest says %s): the file was "
                            "changed after the stage wrote it; re-run the "
                            "stage", dir, name, hex, hx->str);
    }
    st = pz_list_files(c, dir, "", &names);
    for (k = 0; st == PZ_OK && k < names.n; k++) {
        if (strcmp(names.v[k], "manifest.yaml") == 0) continue;
        if (pz_ymap_get(files, names.v[k]) == NULL)
            st = PZ_ERROR(c, PZ_ERR_INPUT,
                          "%s/%s: file not listed in the manifest (the "
                          "folder was changed after the stage wrote it)",
                          dir, names.v[k]);
    }
    pz_names_free(c, &names);
    return st;
}

int pz_stage_open_dir(pz_ctx *c, const char *dir, const char *stage,
                      pz_stage_in **inp)
{
    pz_stage_in *in;
    char *mpath;
    struct stat sb;
    int st;
    *inp = NULL;
    if (stat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode))
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "%s: no %s stage output (run 'piezoshell %s' on the "
                        "case first)", dir, stage, stage);
    mpath = pz_asprintf(c, "%s/manifest.yaml", dir);
    if (mpath == NULL) return PZ_ERR_NOMEM;
    if (stat(mpath, &sb) != 0) {
        st = PZ_ERROR(c, PZ_ERR_INPUT,
                      "%s: no manifest.yaml (an incomplete stage folder; "
                      "re-run 'piezoshell %s')", dir, stage);
        pz_free(c, mpath);
        return st;
    }
    in = (pz_stage_in *)pz_calloc(c, 1, sizeof(*in));
    if (in == NULL) {
        pz_free(c, mpath);
        return PZ_ERR_NOMEM;
    }
    in->dir = pz_strdup(c, dir);
    st = in->dir ? pz_yaml_load_file(c, mpath, &in->manifest) : PZ_ERR_NOMEM;
    pz_free(c, mpath);
    if (st == PZ_OK) st = pz_stage_verify(c, dir, stage, in->manifest);
    if (st != PZ_OK) {
        pz_stage_in_free(c, &in);
        return st;
    }
    *inp = in;
    return PZ_OK;
}

int pz_stage_open(pz_ctx *c, const char *outdir, const char *stage,
                  pz_stage_in **in)
{
    char *dir = pz_asprintf(c, "%s/%s", outdir, stage);
    int st;
    if (dir == NULL) return PZ_ERR_NOMEM;
    st = pz_stage_open_dir(c, dir, stage, in);
    pz_free(c, dir);
    return st;
}

int pz_stage_in_path(pz_ctx *c, const pz_stage_in *in, const char *name,
                     char **path)
{
    const pz_ynode *files = pz_ymap_get(in->manifest->root, "files");
    *path = NULL;
    if (pz_ymap_get(files, name) == NULL)
        return PZ_ERROR(c, PZ_ERR_INPUT,
                        "%s/manifest.yaml: the stage output has no %s",
                        in->dir, name);
    *path = pz_asprintf(c, "%s/%s", in->dir, name);
    return *path ? PZ_OK : PZ_ERR_NOMEM;
}

const pz_ynode *pz_stage_in_data(const pz_stage_in *in, const char *dotted)
{
    const pz_ynode *d = pz_ymap_get(in->manifest->root, "data");
    return d ? pz_ynode_at(d, dotted) : NULL;
}

/* ---- freshness ------------------------------------------------------- */

/* First key of a where the canonical forms of a and b differ. */
static int pz_first_diff(pz_ctx *c, const pz_ynode *a, const pz_ynode *b,
                         char *why, size_t whysize, const char *prefix)
{
    int k, st = PZ_OK;
    char *sa = NULL, *sb = NULL;
    size_t la, lb;
    if (a && b && a->kind == PZ_Y_MAP && b->kind == PZ_Y_MAP) {
        for (k = 0; k < a->n; k++) {
            const pz_ynode *bv = pz_ymap_get(b, a->keys[k]->str);
            if (bv == NULL) {
                snprintf(why, whysize, "%s%s no longer read", prefix,
                         a->keys[k]->str);
                return PZ_OK;
            }
            st = pz_yaml_canonical(c, a->vals[k], &sa, &la);
            if (st == PZ_OK) st = pz_yaml_canonical(c, bv, &sb, &lb);
            if (st == PZ_OK && (la != lb || memcmp(sa, sb, la) != 0)) {
                if (prefix[0] == '\0' && a->vals[k]->kind == PZ_Y_MAP &&
                    bv->kind == PZ_Y_MAP) {
                    char sub[128];
                    snprintf(sub, sizeof(sub), "%s ", a->keys[k]->str);
                    pz_free(c, sa);
                    pz_free(c, sb);
                    return pz_first_diff(c, a->vals[k], bv, why, whysize,
                                         sub);
                }
                snprintf(why, whysize, "%s%s changed", prefix,
                         a->keys[k]->str);
                pz_free(c, sa);
                pz_free(c, sb);
                return PZ_OK;
            }
            pz_free(c, sa);
            pz_free(c, sb);
            sa = sb = NULL;
            if (st != PZ_OK) return st;
        }
        for (k = 0; k < b->n; k++)
            if (pz_ymap_get(a, b->keys[k]->str) == NULL) {
                snprintf(why, whysize, "%s%s newly read", prefix,
                         b->keys[k]->str);
                return PZ_OK;
            }
    }
    snprintf(why, whysize, "%sinputs changed", prefix);
    return PZ_OK;
}

int pz_stage_freshness(pz_ctx *c, const char *outdir, const char *stage,
                       const pz_record *rec, int *state, char *why,
                       size_t whysize)
{
    pz_stage_in *in = NULL;
    const pz_ynode *old;
    char *s1 = NULL, *s2 = NULL, tmpwhy[256];
    size_t l1 = 0, l2 = 0;
    int st;
    char *dir = pz_asprintf(c, "%s/%s/manifest.yaml", outdir, stage);
    struct stat sb;
    if (why == NULL) {
        why = tmpwhy;
        whysize = sizeof(tmpwhy);
    }
    why[0] = '\0';
    if (dir == NULL) return PZ_ERR_NOMEM;
    if (stat(dir, &sb) != 0) {
        pz_free(c, dir);
        *state = PZ_STAGE_MISSING;
        snprintf(why, whysize, "no output yet");
        return PZ_OK;
    }
    pz_free(c, dir);
    st = pz_stage_open(c, outdir, stage, &in);
    if (st != PZ_OK) {
        /* a damaged or tampered folder is simply stale: re-run it */
        snprintf(why, whysize, "output damaged: %s", c->msg);
        pz_ctx_clear(c);
        *state = PZ_STAGE_STALE;
        return PZ_OK;
    }
    old = pz_ymap_get(in->manifest->root, "inputs");
    *state = PZ_STAGE_STALE;
    if (old != NULL) {
        st = pz_yaml_canonical(c, old, &s1, &l1);
        if (st == PZ_OK) st = pz_yaml_canonical(c, rec->map, &s2, &l2);
        if (st == PZ_OK) {
            if (l1 == l2 && memcmp(s1, s2, l1) == 0)
                *state = PZ_STAGE_FRESH;
            else
                st = pz_first_diff(c, rec->map, old, why, whysize, "");
        }
    } else {
        snprintf(why, whysize, "manifest has no input record");
    }
    pz_free(c, s1);
    pz_free(c, s2);
    pz_stage_in_free(c, &in);
    return st;
}
