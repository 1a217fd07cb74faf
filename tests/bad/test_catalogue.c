/* test_catalogue.c: the bad-input catalogue (issue 9) -- every broken
 * input a user can hand piezoshell, run through the built command, with
 * the exit code and the words its one-line message must hold.
 *
 * Each entry is a folder tests/bad/<name>/ with the input files and
 * expect.txt:
 *     # what is wrong (first comment line: the entry's description)
 *     needs: design            stages that must be built (optional)
 *     setup: copy @/tests/data/synthetic/reduce out/reduce
 *     setup: edit out/reduce/A.mtx 5 NaN
 *     setup: rehash out/reduce
 *     run: design case.yaml -o out
 *     exit: 2
 *     words: out/reduce/A.mtx:5 | NaN
 * The driver copies the entry's files (all but expect.txt) into a fresh
 * work folder, applies the setup steps in order, runs
 * "piezoshell <run>" there, and checks the exit code, that a failure
 * prints exactly one "piezoshell: error:" line, last and on one line
 * (warnings may come before it), and that every
 * '|'-separated word occurs in that line (in the whole output for exit
 * 0).  Setup steps (paths relative to the work folder, '@/' = the source
 * tree):
 *     copy SRC DST         cp -R
 *     remove PATH          rm -rf
 *     edit PATH LINE TEXT  replace line LINE (1-based) by TEXT
 *     delete PATH LINE     remove line LINE
 *     write PATH TEXT      create PATH holding TEXT and a newline
 *     run ARGS...          run "piezoshell ARGS" (an earlier stage); it
 *                          must succeed
 *     rehash DIR           make DIR/manifest.yaml's 'files' hashes and
 *                          sizes match the files again (a consistent but
 *                          bad folder: the reader behind the check must
 *                          catch it)
 *
 * An entry may carry "known: <the bug>": an open bug the entry shows.  It
 * must still fail (reported as "KNOWN BUG, expected failure"); once it
 * passes the test fails until the 'known:' line is removed, so the list
 * of open bugs stays true.
 *
 * Groups.  Run without arguments, the driver runs the entries without
 * 'needs'.  "--needs STAGE" runs the entries whose first need is STAGE
 * (tests/bad/tests.cmake registers bad.catalogue_<stage> for each); an
 * entry whose stages are not built in the command is reported as skipped,
 * and a group with a skipped entry exits 77 (CTest: skipped, never
 * passed).  Stage built = "piezoshell STAGE --help" exits 0.
 * Environment: PZ_SOURCE_DIR, PZ_BINARY_DIR (bin/piezoshell), PZ_TEST_TMP
 * (set by CTest); PZ_BAD_PREPARE=1 also builds the work folders of the
 * skipped entries (PZ_TEST_TMP/<entry>/), to inspect them.  An edit's TEXT
 * is taken verbatim after one space (leading spaces kept).  docs/errors.md lists these errors for users.
 */
#include "pz_test.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "core/hash.h"
#include "core/stage.h"
#include "core/yaml.h"

enum { MAX_ENTRIES = 512, MAX_SETUP = 16, LINE_LEN = 1024,
       OUT_LEN = 65536 };

typedef struct entry {
    char name[256];
    char dir[4096];                 /* tests/bad/<name>                  */
    char what[LINE_LEN];
    char needs[LINE_LEN];           /* space-separated                   */
    char run[LINE_LEN];
    char words[LINE_LEN];
    char known[LINE_LEN];           /* an open bug: expected to fail      */
    char setup[MAX_SETUP][LINE_LEN];
    int nsetup;
    int exit_code;
} entry;

static entry entries[MAX_ENTRIES];

/* snprintf that fails the test on truncation (paths are long here). */
static void fmt(char *buf, size_t size, const char *f, ...)
{
    va_list ap;
    int n;
    va_start(ap, f);
    n = vsnprintf(buf, size, f, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= size) fail_msg("path too long: %s", buf);
}
static int nentries;
static int nskipped;
static const char *src_dir, *bin_dir, *tmp_dir;

static void trim(char *s)
{
    char *p = s, *e;
    while (*p == ' ' || *p == '\t') p++;
    memmove(s, p, strlen(p) + 1);
    e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\n' ||
                     e[-1] == '\r'))
        *--e = '\0';
}

/* Parse dir/expect.txt into e.  Returns 0, or -1 with a reason in err. */
static int entry_read(entry *e, char *err, size_t errsz)
{
    char path[4200], line[LINE_LEN];
    FILE *f;
    int have_exit = 0;
    fmt(path, sizeof(path), "%s/expect.txt", e->dir);
    f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, errsz, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    while (fgets(line, sizeof(line), f) != NULL) {
        char *colon;
        trim(line);
        if (line[0] == '\0') continue;
        if (line[0] == '#') {
            if (e->what[0] == '\0') {
                snprintf(e->what, sizeof(e->what), "%s", line + 1);
                trim(e->what);
            }
            continue;
        }
        colon = strchr(line, ':');
        if (colon == NULL) {
            snprintf(err, errsz, "%s: '%s' is not 'key: value'", path, line);
            fclose(f);
            return -1;
        }
        *colon = '\0';
        trim(colon + 1);
        if (strcmp(line, "needs") == 0) {
            snprintf(e->needs, sizeof(e->needs), "%s", colon + 1);
        } else if (strcmp(line, "run") == 0) {
            snprintf(e->run, sizeof(e->run), "%s", colon + 1);
        } else if (strcmp(line, "known") == 0) {
            snprintf(e->known, sizeof(e->known), "%s", colon + 1);
        } else if (strcmp(line, "words") == 0) {
            snprintf(e->words, sizeof(e->words), "%s", colon + 1);
        } else if (strcmp(line, "exit") == 0) {
            e->exit_code = atoi(colon + 1);
            have_exit = 1;
        } else if (strcmp(line, "setup") == 0 && e->nsetup < MAX_SETUP) {
            snprintf(e->setup[e->nsetup++], LINE_LEN, "%s", colon + 1);
        } else {
            snprintf(err, errsz, "%s: unknown key '%s'", path, line);
            fclose(f);
            return -1;
        }
    }
    fclose(f);
    if (e->run[0] == '\0' || !have_exit || e->what[0] == '\0' ||
        (e->exit_code != 0 && e->words[0] == '\0')) {
        snprintf(err, errsz, "%s: needs a '# description', 'run:', 'exit:' "
                 "and (for a failure) 'words:'", path);
        return -1;
    }
    return 0;
}

static int entry_cmp(const void *a, const void *b)
{
    return strcmp(((const entry *)a)->name, ((const entry *)b)->name);
}

static void list_entries(void)
{
    char dir[4096];
    DIR *d;
    struct dirent *de;
    fmt(dir, sizeof(dir), "%s/tests/bad", src_dir);
    d = opendir(dir);
    if (d == NULL) fail_msg("cannot list %s", dir);
    while ((de = readdir(d)) != NULL && nentries < MAX_ENTRIES) {
        entry *e = &entries[nentries];
        struct stat sb;
        if (de->d_name[0] == '.') continue;
        memset(e, 0, sizeof(*e));
        snprintf(e->name, sizeof(e->name), "%s", de->d_name);
        fmt(e->dir, sizeof(e->dir), "%s/%s", dir, de->d_name);
        if (stat(e->dir, &sb) != 0 || !S_ISDIR(sb.st_mode)) continue;
        nentries++;
    }
    closedir(d);
    qsort(entries, (size_t)nentries, sizeof(entry), entry_cmp);
}

/* Run a shell command, capture stdout+stderr; return the exit code. */
static int run_sh(const char *cmd, char *out, size_t size)
{
    FILE *p = popen(cmd, "r");
    size_t n = 0, r;
    int ws;
    if (p == NULL) fail_msg("popen failed: %s", cmd);
    while (n + 1 < size && (r = fread(out + n, 1, size - 1 - n, p)) > 0)
        n += r;
    out[n] = '\0';
    while (fgetc(p) != EOF) { }                 /* drain a long output */
    ws = pclose(p);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : 128 + WTERMSIG(ws);
}

static void sh_or_fail(const char *cmd)
{
    char out[4096];
    if (run_sh(cmd, out, sizeof(out)) != 0)
        fail_msg("setup command failed: %s\n%s", cmd, out);
}

static int stage_built(const char *stage)
{
    char cmd[8192], out[4096];
    fmt(cmd, sizeof(cmd), "'%s/bin/piezoshell' %s --help 2>&1",
             bin_dir, stage);
    return run_sh(cmd, out, sizeof(out)) == 0;
}

/* The first missing stage of e->needs into miss, or "" when all built. */
static void needs_missing(const entry *e, char *miss, size_t size)
{
    char buf[LINE_LEN], *tok, *save = NULL;
    snprintf(buf, sizeof(buf), "%s", e->needs);
    miss[0] = '\0';
    for (tok = strtok_r(buf, " ,", &save); tok != NULL;
         tok = strtok_r(NULL, " ,", &save))
        if (!stage_built(tok)) {
            snprintf(miss, size, "%s", tok);
            return;
        }
}

/* Replace line 'lineno' (1-based) of path by text; text NULL deletes the
 * line. */
static void edit_line(const char *path, int lineno, const char *text)
{
    FILE *f = fopen(path, "rb");
    char *buf, *p, *start, *end;
    long n;
    int k;
    if (f == NULL) fail_msg("edit: cannot open %s", path);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = (char *)malloc((size_t)n + 1);
    if (buf == NULL || fread(buf, 1, (size_t)n, f) != (size_t)n)
        fail_msg("edit: cannot read %s", path);
    buf[n] = '\0';
    fclose(f);
    start = buf;
    for (k = 1; k < lineno; k++) {
        p = strchr(start, '\n');
        if (p == NULL) fail_msg("edit: %s has fewer than %d lines", path,
                                lineno);
        start = p + 1;
    }
    end = strchr(start, '\n');
    if (end == NULL) end = buf + n;
    f = fopen(path, "wb");
    if (f == NULL) fail_msg("edit: cannot write %s", path);
    fwrite(buf, 1, (size_t)(start - buf), f);
    if (text != NULL) {
        fputs(text, f);
    } else if (*end == '\n') {
        end++;                                 /* drop the line's newline */
    }
    fwrite(end, 1, strlen(end), f);
    fclose(f);
    free(buf);
}

/* Make dir/manifest.yaml's files map match the files (hash, bytes). */
static void rehash(const char *dir)
{
    pz_ctx c;
    pz_ydoc *doc = NULL;
    pz_ynode *files;
    char path[4200], *out = NULL;
    size_t len = 0;
    int k;
    pz_ctx_init(&c);
    fmt(path, sizeof(path), "%s/manifest.yaml", dir);
    if (pz_yaml_load_file(&c, path, &doc) != PZ_OK)
        fail_msg("rehash: %s", c.msg);
    files = pz_ymap_get(doc->root, "files");
    if (files == NULL || files->kind != PZ_Y_MAP)
        fail_msg("rehash: %s has no files map", path);
    for (k = 0; k < files->n; k++) {
        char fp[4400], hex[PZ_HASH_HEX];
        uint64_t h = 0, bytes = 0;
        fmt(fp, sizeof(fp), "%s/%s", dir, files->keys[k]->str);
        if (pz_hash_file(&c, fp, &h, &bytes) != PZ_OK) {
            pz_ctx_clear(&c);               /* a removed file stays listed */
            continue;
        }
        pz_hash_hex(h, hex);
        if (pz_ymap_set_str(&c, files->vals[k], "xxh3", hex) != PZ_OK ||
            pz_ymap_set_int(&c, files->vals[k], "bytes", (long)bytes) !=
                PZ_OK)
            fail_msg("rehash: %s", c.msg);
    }
    if (pz_yaml_emit(&c, doc->root, &out, &len) != PZ_OK ||
        pz_write_file(&c, path, out, len) != PZ_OK)
        fail_msg("rehash: %s", c.msg);
    pz_free(&c, out);
    pz_ydoc_free(&c, &doc);
}

/* "@/x" -> source tree; else relative to the work folder. */
static void resolve(const char *work, const char *p, char *out, size_t size)
{
    if (strncmp(p, "@/", 2) == 0) fmt(out, size, "%s/%s", src_dir, p + 2);
    else fmt(out, size, "%s/%s", work, p);
}

static void setup_step(const entry *e, const char *work, const char *step)
{
    char verb[64] = "", a[1024] = "", b[1024] = "", pa[4200], pb[4200];
    char cmd[12000];
    int off = 0;
    if (sscanf(step, "%63s %1023s %n", verb, a, &off) < 2)
        fail_msg("%s: setup '%s': needs a verb and a path", e->name, step);
    resolve(work, a, pa, sizeof(pa));
    if (strcmp(verb, "copy") == 0) {
        if (sscanf(step + off, "%1023s", b) != 1)
            fail_msg("%s: setup '%s': copy SRC DST", e->name, step);
        resolve(work, b, pb, sizeof(pb));
        fmt(cmd, sizeof(cmd), "mkdir -p \"$(dirname '%s')\" && "
                 "cp -R '%s' '%s' 2>&1", pb, pa, pb);
        sh_or_fail(cmd);
    } else if (strcmp(verb, "remove") == 0) {
        fmt(cmd, sizeof(cmd), "rm -rf '%s' 2>&1", pa);
        sh_or_fail(cmd);
    } else if (strcmp(verb, "edit") == 0) {
        int lineno = 0, off2 = 0;
        const char *text;
        if (sscanf(step + off, "%d%n", &lineno, &off2) < 1 || lineno < 1)
            fail_msg("%s: setup '%s': edit PATH LINE TEXT", e->name, step);
        text = step + off + off2;
        if (*text == ' ') text++;          /* TEXT verbatim after one space */
        edit_line(pa, lineno, text);
    } else if (strcmp(verb, "delete") == 0) {
        int lineno = 0;
        if (sscanf(step + off, "%d", &lineno) != 1 || lineno < 1)
            fail_msg("%s: setup '%s': delete PATH LINE", e->name, step);
        edit_line(pa, lineno, NULL);
    } else if (strcmp(verb, "write") == 0) {
        FILE *f = fopen(pa, "w");
        if (f == NULL) fail_msg("%s: cannot create %s", e->name, pa);
        fprintf(f, "%s\n", step + off);
        fclose(f);
    } else if (strcmp(verb, "run") == 0) {
        char out[8192];
        fmt(cmd, sizeof(cmd), "cd '%s' && '%s/bin/piezoshell' %s 2>&1 "
            "</dev/null", work, bin_dir, step + strlen("run "));
        if (run_sh(cmd, out, sizeof(out)) != 0)
            fail_msg("%s: setup '%s' failed:\n%s", e->name, step, out);
    } else if (strcmp(verb, "rehash") == 0) {
        rehash(pa);
    } else {
        fail_msg("%s: unknown setup verb '%s'", e->name, verb);
    }
}

static void test_entry(void **state)
{
    const entry *e = (const entry *)*state;
    static char outbuf[OUT_LEN];
    char work[4400], cmd[16384], miss[256], *out, *errline = NULL, *p;
    char words[LINE_LEN], *w, *save = NULL, reason[LINE_LEN + 64];
    int k, rc, nerr = 0;
    needs_missing(e, miss, sizeof(miss));
    fmt(work, sizeof(work), "%s/%s", tmp_dir, e->name);
    if (miss[0] != '\0' && getenv("PZ_BAD_PREPARE") != NULL) {
        /* prepare the work folder anyway, to look at it */
        fmt(cmd, sizeof(cmd), "rm -rf '%s' && mkdir -p '%s' && cp -R "
            "'%s'/. '%s' && rm -f '%s/expect.txt' 2>&1", work, work, e->dir,
            work, work);
        sh_or_fail(cmd);
        for (k = 0; k < e->nsetup; k++) setup_step(e, work, e->setup[k]);
    }
    if (miss[0] != '\0') {
        print_message("bad.catalogue: %s: SKIPPED: the %s stage is not "
                      "built in this piezoshell (%s)\n", e->name, miss,
                      e->what);
        nskipped++;
        skip();
    }
    fmt(work, sizeof(work), "%s/%s", tmp_dir, e->name);
    fmt(cmd, sizeof(cmd), "rm -rf '%s' && mkdir -p '%s' && cp -R "
             "'%s'/. '%s' && rm -f '%s/expect.txt' 2>&1", work, work, e->dir,
             work, work);
    sh_or_fail(cmd);
    for (k = 0; k < e->nsetup; k++) setup_step(e, work, e->setup[k]);
    out = outbuf;
    fmt(cmd, sizeof(cmd), "cd '%s' && '%s/bin/piezoshell' %s 2>&1 "
             "</dev/null", work, bin_dir, e->run);
    rc = run_sh(cmd, out, OUT_LEN);
    for (p = out; (p = strstr(p, "piezoshell: error:")) != NULL; p++) {
        if (p == out || p[-1] == '\n') {
            nerr++;
            if (errline == NULL) errline = p;
        }
    }
    reason[0] = '\0';
    if (rc != e->exit_code) {
        snprintf(reason, sizeof(reason), "exit %d, expected %d", rc,
                 e->exit_code);
    } else if (e->exit_code != 0 && nerr != 1) {
        snprintf(reason, sizeof(reason), "%d 'piezoshell: error:' lines, "
                 "expected one", nerr);
    }
    if (errline != NULL) {
        char *nl = strchr(errline, '\n'), *q;
        if (nl) {
            *nl = '\0';
            for (q = nl + 1; *q == ' ' || *q == '\n' || *q == '\r'; q++) { }
            if (*q != '\0' && reason[0] == '\0')
                snprintf(reason, sizeof(reason), "the message is not one "
                         "line (more output after it)");
        }
    } else {
        errline = out;
    }
    snprintf(words, sizeof(words), "%s", e->words);
    for (w = strtok_r(words, "|", &save); w != NULL && reason[0] == '\0';
         w = strtok_r(NULL, "|", &save)) {
        trim(w);
        if (w[0] != '\0' && strstr(errline, w) == NULL)
            snprintf(reason, sizeof(reason), "the message lacks '%s'", w);
    }
    if (e->known[0] != '\0') {
        if (reason[0] == '\0')
            fail_msg("%s (%s) passes now: the bug '%s' is fixed; remove the "
                     "'known:' line of its expect.txt", e->name, e->what,
                     e->known);
        print_message("bad.catalogue: %s: KNOWN BUG, expected failure (%s): "
                      "%s\n", e->name, reason, e->known);
    } else if (reason[0] != '\0') {
        fail_msg("%s (%s): %s; output:\n%s", e->name, e->what, reason, out);
    }
}

int main(int argc, char **argv)
{
    static struct CMUnitTest tests[MAX_ENTRIES];
    const char *group = NULL;
    char err[8192], bin[4200];
    struct stat sb;
    size_t n = 0;
    int k, bad = 0, rc;
    if (argc == 3 && strcmp(argv[1], "--needs") == 0) group = argv[2];
    else if (argc != 1) {
        fprintf(stderr, "usage: test_bad_catalogue [--needs STAGE]\n");
        return 1;
    }
    src_dir = getenv("PZ_SOURCE_DIR");
    bin_dir = getenv("PZ_BINARY_DIR");
    tmp_dir = getenv("PZ_TEST_TMP");
    if (src_dir == NULL || bin_dir == NULL || tmp_dir == NULL) {
        fprintf(stderr, "test_bad_catalogue: run through ctest "
                        "(PZ_SOURCE_DIR, PZ_BINARY_DIR, PZ_TEST_TMP)\n");
        return 1;
    }
    fmt(bin, sizeof(bin), "%s/bin/piezoshell", bin_dir);
    if (stat(bin, &sb) != 0) {
        fprintf(stderr, "test_bad_catalogue: %s is not built\n", bin);
        return 1;                      /* a failure: the command must exist */
    }
    list_entries();
    for (k = 0; k < nentries; k++) {
        entry *e = &entries[k];
        char first[256] = "";
        if (entry_read(e, err, sizeof(err)) != 0) {
            fprintf(stderr, "test_bad_catalogue: %s\n", err);
            bad = 1;
            continue;
        }
        sscanf(e->needs, "%255[^ ,]", first);
        if (group == NULL ? first[0] != '\0' : strcmp(first, group) != 0)
            continue;
        memset(&tests[n], 0, sizeof(tests[n]));
        tests[n].name = e->name;
        tests[n].test_func = test_entry;
        tests[n].initial_state = e;
        n++;
    }
    if (bad) return 1;
    if (n == 0) {
        fprintf(stderr, "test_bad_catalogue: no entry in group '%s'\n",
                group ? group : "(core)");
        return group ? 77 : 1;
    }
    rc = _cmocka_run_group_tests(group ? group : "bad.catalogue", tests, n,
                                 NULL, NULL);
    if (rc == 0 && nskipped > 0) {
        fprintf(stderr, "test_bad_catalogue: %d of %zu entries skipped "
                        "(stages not built): reported as skipped\n",
                nskipped, n);
        return 77;
    }
    return rc;
}
