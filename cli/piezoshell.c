/* piezoshell.c: the command line.
 *
 *   piezoshell <stage> CASE.yaml [-o OUTDIR] [--set key=value]... [--force]
 *   piezoshell run CASE.yaml [...]       every built stage, in order
 *   piezoshell status CASE.yaml [-o OUTDIR]
 *   piezoshell check CASE.yaml [--set ...]
 *   piezoshell keys [SECTION]
 *   piezoshell --help | --version | <command> --help
 *
 * Exit codes: 0 success; 2 a user input at fault (named in the message);
 * 1 anything else.  Errors are one line on stderr: "piezoshell: error: ...".
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/case.h"
#include "core/ctx.h"
#include "core/hash.h"
#include "core/pipeline.h"
#include "stages.h"

enum { MAX_SET = 256 };

typedef struct cli_opts {
    const char *casepath;
    const char *outdir;
    const char *sets[MAX_SET];
    int nsets;
    int force;
    int verbosity;
    int help;
} cli_opts;

static void cli_log(int level, const char *line, void *data)
{
    (void)level;
    (void)data;
    fprintf(stderr, "%s\n", line);
}

static const pz_stage_def *cli_find(const char *name)
{
    const pz_stage_def *const *s;
    for (s = pz_cli_stages(); *s != NULL; s++)
        if (strcmp((*s)->name, name) == 0) return *s;
    for (s = pz_cli_commands(); *s != NULL; s++)
        if (strcmp((*s)->name, name) == 0) return *s;
    return NULL;
}

static void cli_usage(FILE *f)
{
    const pz_stage_def *const *s;
    const char *const *a;
    fprintf(f,
            "piezoshell %s: from a shell FE model with piezoelectric patches "
            "to an\nembedded vibration controller.\n\n"
            "usage: piezoshell [-q|-v] <command> CASE.yaml [-o OUTDIR] "
            "[--set key=value]... [--force]\n\n"
            "stages (each reads the earlier stages' folders in OUTDIR and "
            "writes OUTDIR/<stage>/;\nOUTDIR defaults to out/<case name>):\n",
            pz_version());
    for (s = pz_cli_stages(); *s != NULL; s++)
        fprintf(f, "  %-10s %s\n", (*s)->name, (*s)->summary);
    for (a = pz_cli_all_stages; *a != NULL; a++)
        if (cli_find(*a) == NULL)
            fprintf(f, "  (%s: not built in this version)\n", *a);
    fprintf(f, "\nother commands:\n");
    for (s = pz_cli_commands(); *s != NULL; s++)
        fprintf(f, "  %-10s %s\n", (*s)->name, (*s)->summary);
    fprintf(f,
            "  %-10s %s\n  %-10s %s\n  %-10s %s\n  %-10s %s\n", "run",
            "run every built stage in order, skipping those up to date",
            "status", "say for each stage whether its output is up to date",
            "check", "check the case file against every built stage's keys",
            "keys", "list the case-file keys (keys [SECTION])");
    fprintf(f,
            "\noptions:\n"
            "  -o OUTDIR          artifact folder (default out/<case name>)\n"
            "  --set key=value    override a case-file key for this run "
            "(split at the last dot)\n"
            "  --force            run even when the output is up to date\n"
            "  -q, -v             quieter, more verbose\n"
            "  --help, --version\n\n"
            "exit codes: 0 success, 2 an input is at fault (named in the "
            "message), 1 other failure.\nSee docs/ for the case file, the "
            "artifacts and every error.\n");
}

static int cli_error(const char *fmt, const char *arg)
{
    fprintf(stderr, "piezoshell: error: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\n");
    return 2;
}

/* Parse options after the command name.  Returns 0 ok, 2 on a usage error. */
static int cli_parse(int argc, char **argv, int i, cli_opts *o, int need_case)
{
    for (; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            o->help = 1;
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--out") == 0) {
            if (i + 1 >= argc) return cli_error("%s needs a folder", a);
            o->outdir = argv[++i];
        } else if (strcmp(a, "--set") == 0) {
            if (i + 1 >= argc) return cli_error("%s needs key=value", a);
            if (o->nsets >= MAX_SET) return cli_error("too many %s", a);
            o->sets[o->nsets++] = argv[++i];
        } else if (strncmp(a, "--set=", 6) == 0) {
            if (o->nsets >= MAX_SET) return cli_error("too many %s", "--set");
            o->sets[o->nsets++] = a + 6;
        } else if (strcmp(a, "--force") == 0) {
            o->force = 1;
        } else if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) {
            o->verbosity = 0;
        } else if (strcmp(a, "-v") == 0 || strcmp(a, "--verbose") == 0) {
            o->verbosity = 2;
        } else if (a[0] == '-' && a[1] != '\0') {
            return cli_error("unknown option '%s' (see 'piezoshell --help')",
                             a);
        } else if (o->casepath == NULL) {
            o->casepath = a;
        } else {
            return cli_error("unexpected argument '%s' (one case file only)",
                             a);
        }
    }
    if (need_case && o->casepath == NULL && !o->help)
        return cli_error("%s", "no case file given (piezoshell <command> "
                               "CASE.yaml; see --help)");
    return 0;
}

static int cli_registry(pz_ctx *c, pz_registry **reg)
{
    const pz_stage_def *const *s;
    int st = pz_registry_new(c, reg);
    for (s = pz_cli_stages(); st == PZ_OK && *s != NULL; s++)
        if ((*s)->keys != NULL)
            st = pz_registry_add(c, *reg, (*s)->name, (*s)->keys,
                                 (*s)->nkeys);
    for (s = pz_cli_commands(); st == PZ_OK && *s != NULL; s++)
        if ((*s)->keys != NULL)
            st = pz_registry_add(c, *reg, (*s)->name, (*s)->keys,
                                 (*s)->nkeys);
    return st;
}

static void cli_print_warnings(pz_ctx *c)
{
    char *p = c->warnings, *nl;
    if (c->verbosity < 1) return;
    while (*p != '\0') {
        nl = strchr(p, '\n');
        if (nl == NULL) nl = p + strlen(p);
        fprintf(stderr, "piezoshell: warning: %.*s\n", (int)(nl - p), p);
        p = *nl ? nl + 1 : nl;
    }
    c->warnings[0] = '\0';
}

static int cli_fail(pz_ctx *c, int st)
{
    cli_print_warnings(c);
    fprintf(stderr, "piezoshell: error: %s\n",
            c->msg[0] ? c->msg : "failed (no message)");
    if (c->verbosity >= 2 && c->src_file != NULL)
        fprintf(stderr, "piezoshell: (raised in %s at %s:%d)\n", c->src_func,
                c->src_file, c->src_line);
    return pz_exit_code(st);
}

/* Load and check the case; set *outdir to the default if none given. */
static int cli_load_case(pz_ctx *c, cli_opts *o, pz_registry **reg,
                         pz_case **cs, char **outdir)
{
    int st = cli_registry(c, reg);
    if (st == PZ_OK)
        st = pz_case_load(c, o->casepath, o->sets, o->nsets, cs);
    if (st == PZ_OK) st = pz_case_check(c, *cs, *reg);
    if (st >= 0) {
        *outdir = o->outdir ? pz_strdup(c, o->outdir)
                            : pz_asprintf(c, "out/%s", (*cs)->name);
        if (*outdir == NULL) st = PZ_ERR_NOMEM;
    }
    return st;
}

static void cli_stage_help(const pz_stage_def *d)
{
    const char *const *s;
    printf("usage: piezoshell %s CASE.yaml [-o OUTDIR] [--set key=value]... "
           "[--force] [-q|-v]\n\n%s\n", d->name, d->summary);
    if (d->help) printf("\n%s\n", d->help);
    if (d->sections && d->sections[0]) {
        printf("\nreads case sections:");
        for (s = d->sections; *s; s++) printf(" %s", *s);
        printf("\n");
    }
    if (d->upstream && d->upstream[0]) {
        printf("reads stage folders:");
        for (s = d->upstream; *s; s++) printf(" OUTDIR/%s/", *s);
        printf("\n");
    }
    if (d->writes_folder) printf("writes OUTDIR/%s/\n", d->name);
    printf("its keys: piezoshell keys %s\n",
           d->sections && d->sections[0] ? d->sections[0] : d->name);
}

static const char *cli_type_name(pz_keytype t)
{
    switch (t) {
    case PZ_KEY_REAL: return "real";
    case PZ_KEY_INT: return "integer";
    case PZ_KEY_BOOL: return "bool";
    case PZ_KEY_STRING: return "string";
    case PZ_KEY_REALS: return "list of reals";
    case PZ_KEY_STRINGS: return "list of strings";
    case PZ_KEY_MAP: return "mapping";
    default: return "any";
    }
}

static int cmd_keys(pz_ctx *c, const char *section)
{
    pz_registry *reg = NULL;
    const pz_keydef *d;
    const char *stage;
    int k, st = cli_registry(c, &reg), n = 0;
    if (st != PZ_OK) return cli_fail(c, st);
    for (k = 0; (d = pz_registry_get(reg, k, &stage)) != NULL; k++) {
        size_t sl = section ? strlen(section) : 0;
        if (section && !(strncmp(d->path, section, sl) == 0 &&
                         (d->path[sl] == '.' || d->path[sl] == '\0')))
            continue;
        if (pz_registry_find(reg, d->path) != d)
            continue;   /* declared again, identically, by a later stage */
        printf("%-36s %-15s %-8s default %-10s [%s] %s\n", d->path,
               cli_type_name(d->type), d->unit && d->unit[0] ? d->unit : "-",
               d->dflt ? d->dflt : (d->required ? "(required)" : "(none)"),
               stage, d->doc ? d->doc : "");
        n++;
    }
    pz_registry_free(c, &reg);
    if (section && n == 0) {
        fprintf(stderr, "piezoshell: error: no keys in section '%s' (is its "
                        "stage built? see 'piezoshell --help')\n", section);
        return 2;
    }
    return 0;
}

static int cmd_stage(pz_ctx *c, const pz_stage_def *d, cli_opts *o,
                     int run_all, int status_only)
{
    pz_registry *reg = NULL;
    pz_case *cs = NULL;
    char *outdir = NULL;
    const pz_stage_def *const *s;
    int st = cli_load_case(c, o, &reg, &cs, &outdir);
    cli_print_warnings(c);
    if (st < 0) goto done;
    if (status_only) {
        for (s = pz_cli_stages(); st >= 0 && *s != NULL; s++) {
            pz_record *rec = NULL;
            int state = PZ_STAGE_MISSING;
            char why[512];
            st = pz_stage_record(c, *s, cs, outdir, &rec);
            if (st < 0) {
                printf("%-8s needs an earlier stage (%s)\n", (*s)->name,
                       c->msg);
                pz_ctx_clear(c);
                st = PZ_OK;
                continue;
            }
            st = pz_stage_freshness(c, outdir, (*s)->name, rec, &state, why,
                                    sizeof(why));
            pz_record_free(c, &rec);
            if (st >= 0)
                printf("%-8s %s%s%s\n", (*s)->name,
                       state == PZ_STAGE_FRESH ? "up to date"
                       : state == PZ_STAGE_STALE ? "stale"
                                                 : "missing",
                       why[0] ? ": " : "", why);
        }
        goto done;
    }
    if (run_all) {
        const char *const *a;
        for (a = pz_cli_all_stages; st >= 0 && *a != NULL; a++) {
            const pz_stage_def *sd = cli_find(*a);
            int ran = 0;
            if (sd == NULL) {
                if (c->verbosity >= 1)
                    printf("%-8s not built in this version: skipped\n", *a);
                continue;
            }
            st = pz_stage_execute(c, sd, cs, outdir, o->force, &ran);
            cli_print_warnings(c);
            if (st >= 0 && c->verbosity >= 1)
                printf("%-8s %s -> %s/%s/\n", *a, ran ? "ran" : "up to date",
                       outdir, *a);
        }
    } else {
        int ran = 0;
        st = pz_stage_execute(c, d, cs, outdir, o->force, &ran);
        cli_print_warnings(c);
        if (st >= 0 && c->verbosity >= 1 && d->writes_folder)
            printf("%-8s %s -> %s/%s/\n", d->name,
                   ran ? "ran" : "up to date", outdir, d->name);
    }
done:
    if (st < 0) st = cli_fail(c, st);
    else st = 0;
    pz_free(c, outdir);
    pz_case_free(c, &cs);
    pz_registry_free(c, &reg);
    return st;
}

int main(int argc, char **argv)
{
    pz_ctx ctx;
    cli_opts o;
    const char *cmd;
    const pz_stage_def *d;
    int i = 1, rc;
    memset(&o, 0, sizeof(o));
    o.verbosity = 1;
    /* global options before the command */
    while (i < argc && argv[i][0] == '-') {
        if (strcmp(argv[i], "--version") == 0) {
            printf("piezoshell %s (build %s)\n", pz_version(), pz_build_id());
            return 0;
        } else if (strcmp(argv[i], "--help") == 0 ||
                   strcmp(argv[i], "-h") == 0) {
            cli_usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "-q") == 0) {
            o.verbosity = 0;
        } else if (strcmp(argv[i], "-v") == 0) {
            o.verbosity = 2;
        } else {
            return cli_error("unknown option '%s' (see 'piezoshell --help')",
                             argv[i]);
        }
        i++;
    }
    if (i >= argc) {
        cli_usage(stderr);
        return 2;
    }
    cmd = argv[i++];
    pz_ctx_init(&ctx);
    pz_suitesparse_install(&ctx);

    if (strcmp(cmd, "help") == 0) {
        if (i < argc && (d = cli_find(argv[i])) != NULL) {
            cli_stage_help(d);
            return 0;
        }
        cli_usage(stdout);
        return 0;
    }
    if (strcmp(cmd, "keys") == 0) {
        if (i < argc && strcmp(argv[i], "--help") == 0) {
            printf("usage: piezoshell keys [SECTION]\n\nLists every "
                   "case-file key the built stages read: path, type, unit, "
                   "default,\nowning stage and meaning.\n");
            return 0;
        }
        ctx.verbosity = o.verbosity;
        return cmd_keys(&ctx, i < argc ? argv[i] : NULL);
    }
    d = cli_find(cmd);
    if (d == NULL && strcmp(cmd, "run") != 0 && strcmp(cmd, "status") != 0 &&
        strcmp(cmd, "check") != 0) {
        const char *const *a;
        for (a = pz_cli_all_stages; *a != NULL; a++)
            if (strcmp(*a, cmd) == 0)
                return cli_error("the '%s' stage is not built in this "
                                 "version (see 'piezoshell --help')", cmd);
        return cli_error("unknown command '%s' (see 'piezoshell --help')",
                         cmd);
    }
    if ((rc = cli_parse(argc, argv, i, &o, 1)) != 0) return rc;
    ctx.verbosity = o.verbosity;
    if (o.verbosity >= 1 && isatty(2)) {
        ctx.log = cli_log;
    } else if (o.verbosity >= 2) {
        ctx.log = cli_log;
    }
    if (o.help) {
        if (d != NULL) {
            cli_stage_help(d);
        } else if (strcmp(cmd, "run") == 0) {
            printf("usage: piezoshell run CASE.yaml [-o OUTDIR] [--set "
                   "key=value]... [--force]\n\nRuns every built stage in "
                   "pipeline order (fe reduce design codegen sim),\nskipping "
                   "each whose input record matches its existing output.\n");
        } else if (strcmp(cmd, "status") == 0) {
            printf("usage: piezoshell status CASE.yaml [-o OUTDIR] [--set "
                   "key=value]...\n\nSays for each built stage whether "
                   "OUTDIR/<stage>/ is up to date, stale (and why)\nor "
                   "missing. Runs nothing.\n");
        } else {
            printf("usage: piezoshell check CASE.yaml [--set key=value]...\n"
                   "\nChecks the case file against every built stage's keys"
                   " (unknown keys, types,\nranges, required keys) and "
                   "reports sections of stages not built. Writes nothing.\n");
        }
        return 0;
    }
    if (strcmp(cmd, "check") == 0) {
        pz_registry *reg = NULL;
        pz_case *cs = NULL;
        char *outdir = NULL;
        int st = cli_load_case(&ctx, &o, &reg, &cs, &outdir);
        cli_print_warnings(&ctx);
        rc = st < 0 ? cli_fail(&ctx, st) : 0;
        if (rc == 0 && o.verbosity >= 1)
            printf("%s: case file is valid\n", o.casepath);
        pz_free(&ctx, outdir);
        pz_case_free(&ctx, &cs);
        pz_registry_free(&ctx, &reg);
        return rc;
    }
    rc = cmd_stage(&ctx, d, &o, strcmp(cmd, "run") == 0,
                   strcmp(cmd, "status") == 0);
    pz_suitesparse_install(NULL);
    return rc;
}
