/* fz_manifest.c: fuzz target for the stage-folder check a later stage
 * makes before it reads an upstream folder (pz_stage_open_dir,
 * pz_stage_in_path, pz_stage_in_data, pz_stage_freshness; core/stage.h).
 *
 * The input is a small archive of one stage folder: the manifest text,
 * then optional files, each introduced by a line
 *     %%file NAME
 * (NAME relative, letters, digits, '_', '-', '.', at most one '/'; others
 * are skipped).  The harness writes them into a scratch OUTDIR/<stage>/,
 * the stage named by the manifest's own 'stage:' line when it is one of
 * the pipeline's, else 'reduce', and opens the folder.  Seeds are real
 * manifests with their files (fuzz/make_seeds.sh), so the fuzzer starts
 * from folders that verify and mutates them into tampered ones.
 *
 * Contract checked beyond the sanitizers: the status contract of
 * fz_common.h; an opened folder has a manifest whose every listed file can
 * be named with pz_stage_in_path; the freshness check against an empty
 * record says "stale" or "fresh" without failing.  Nothing is left
 * allocated. */
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "core/stage.h"
#include "fz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static const char *const fz_stages[] = {"fe", "reduce", "design", "codegen",
                                        "sim", NULL};

/* A file name the harness accepts for writing (no '..', one '/'). */
static int fz_name_ok(const char *s, size_t n)
{
    size_t k, slashes = 0;
    if (n == 0 || n > 64 || s[0] == '.' || s[0] == '/' || s[n - 1] == '/')
        return 0;
    for (k = 0; k < n; k++) {
        char ch = s[k];
        if (ch == '/') {
            if (++slashes > 1 || s[k + 1] == '.') return 0;
        } else if (ch == '.') {
            if (k + 1 < n && s[k + 1] == '.') return 0;
        } else if (!((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                     (ch >= '0' && ch <= '9') || ch == '_' || ch == '-')) {
            return 0;
        }
    }
    return 1;
}

/* Stage named on a line "stage: NAME" of the manifest text, or reduce. */
static const char *fz_stage_of(const char *text, size_t len)
{
    const char *const *s;
    const char *p = text;
    while (p != NULL && p < text + len) {
        if ((size_t)(text + len - p) > 7 && memcmp(p, "stage: ", 7) == 0)
            for (s = fz_stages; *s != NULL; s++) {
                size_t l = strlen(*s);
                if ((size_t)(text + len - p) >= 7 + l &&
                    memcmp(p + 7, *s, l) == 0 &&
                    (p + 7 + l == text + len || p[7 + l] == '\n' ||
                     p[7 + l] == ' ' || p[7 + l] == '\r'))
                    return *s;
            }
        p = memchr(p, '\n', (size_t)(text + len - p));
        if (p != NULL) p++;
    }
    return "reduce";
}

/* The next "\n%%file " at or after p, or NULL. */
static const char *fz_marker(const char *p, const char *end)
{
    static const char mark[] = "\n%%file ";
    const size_t ml = sizeof(mark) - 1;
    for (;;) {
        p = memchr(p, '\n', (size_t)(end - p));
        if (p == NULL || (size_t)(end - p) < ml) return NULL;
        if (memcmp(p, mark, ml) == 0) return p;
        p++;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *text = (const char *)data, *end = text + size, *m, *stage;
    char outdir[4200], dir[4300], path[4500], why[256];
    pz_ctx c;
    pz_stage_in *in = NULL;
    pz_record *rec = NULL;
    size_t mlen;
    int st, state = -1;
    snprintf(outdir, sizeof(outdir), "%s/out", fz_scratch());
    fz_rmtree(outdir);
    m = fz_marker(text, end);
    mlen = m ? (size_t)(m - text) + 1 : size;
    stage = fz_stage_of(text, mlen);
    snprintf(dir, sizeof(dir), "%s/%s", outdir, stage);
    if (mkdir(outdir, 0777) != 0 || mkdir(dir, 0777) != 0)
        fz_fail("cannot create %s", dir);
    snprintf(path, sizeof(path), "%s/manifest.yaml", dir);
    fz_write(path, text, mlen);
    while (m != NULL) {                              /* the files */
        const char *name = m + 8, *nl, *body, *next;
        size_t nlen;
        nl = memchr(name, '\n', (size_t)(end - name));
        if (nl == NULL) break;
        nlen = (size_t)(nl - name);
        body = nl + 1;
        next = fz_marker(nl, end);
        if (fz_name_ok(name, nlen)) {
            char rel[80];
            const char *slash;
            memcpy(rel, name, nlen);
            rel[nlen] = '\0';
            slash = strchr(rel, '/');
            if (slash != NULL) {
                snprintf(path, sizeof(path), "%s/%.*s", dir,
                         (int)(slash - rel), rel);
                mkdir(path, 0777);
            }
            snprintf(path, sizeof(path), "%s/%s", dir, rel);
            /* a name used as a file and as a folder: keep the first */
            (void)fz_write_try(path, body,
                               (size_t)((next ? next + 1 : end) - body));
        }
        m = next;
    }
    fz_ctx_begin(&c);
    st = pz_stage_open_dir(&c, dir, stage, &in);
    fz_check_status(&c, st, "pz_stage_open_dir");
    if (st < 0 && in != NULL) fz_fail("pz_stage_open_dir: error and a folder");
    if (st == PZ_OK) {
        const pz_ynode *files = pz_ymap_get(in->manifest->root, "files");
        int k;
        for (k = 0; files != NULL && k < files->n; k++) {
            char *p = NULL;
            st = pz_stage_in_path(&c, in, files->keys[k]->str, &p);
            if (st != PZ_OK && st != PZ_ERR_NOMEM)
                fz_fail("pz_stage_in_path refuses listed '%s': %s",
                        files->keys[k]->str, c.msg);
            pz_free(&c, p);
        }
        (void)pz_stage_in_data(in, "nx");
        (void)pz_stage_in_data(in, "truth.freq_hz.0");
        pz_stage_in_free(&c, &in);
        pz_ctx_clear(&c);
        st = pz_record_new(&c, &rec);
        if (st == PZ_OK)
            st = pz_stage_freshness(&c, outdir, stage, rec, &state, why,
                                    sizeof(why));
        fz_check_status(&c, st, "pz_stage_freshness");
        if (st == PZ_OK && state != PZ_STAGE_FRESH &&
            state != PZ_STAGE_STALE)
            fz_fail("pz_stage_freshness: state %d for an existing folder",
                    state);
        pz_record_free(&c, &rec);
    }
    pz_ctx_clear(&c);
    fz_check_peak(&c, size, 512, "pz_stage_open_dir");
    fz_ctx_end(&c, PZ_OK, "pz_stage_open_dir");
    return 0;
}
