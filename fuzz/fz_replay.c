/* fz_replay.c: run fuzz inputs through a harness without libFuzzer.
 *
 *   pz_fuzz_replay TARGET PATH...     each PATH a file or a folder (its
 *                                     regular files, sorted)
 *   pz_fuzz_replay --list             the targets of this build
 *
 * Built with the normal compiler (and so under ASan/UBSan in the sanitizer
 * build).  Prints each file before running it, so that the last line
 * before a crash names the input; exits 0 when every input ran (a broken
 * contract aborts), 2 on a usage error or an unreadable path.  This is how
 * a crash found by scripts/fuzz.sh is reproduced and debugged:
 *   build/bin/pz_fuzz_replay yaml fuzz/regressions/yaml/crash-...
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fz_targets.h"

static int fz_run_file(const fz_target *t, const char *path)
{
    uint8_t *buf = NULL;
    size_t len = 0;
    if (fz_read_file(path, &buf, &len) != 0) {
        fprintf(stderr, "pz_fuzz_replay: cannot read %s\n", path);
        return -1;
    }
    fprintf(stderr, "pz_fuzz_replay: %s: %s (%zu bytes)\n", t->name, path,
            len);
    t->run(buf, len);
    free(buf);
    return 0;
}

int main(int argc, char **argv)
{
    const fz_target *t;
    int a, n = 0, bad = 0;
    if (argc == 2 && strcmp(argv[1], "--list") == 0) {
        for (t = fz_targets; t->name != NULL; t++) printf("%s\n", t->name);
        return 0;
    }
    if (argc < 3 || (t = fz_target_find(argv[1])) == NULL) {
        fprintf(stderr, "usage: pz_fuzz_replay TARGET FILE|FOLDER...  "
                        "(targets: pz_fuzz_replay --list)\n");
        return 2;
    }
    for (a = 2; a < argc; a++) {
        struct stat sb;
        if (stat(argv[a], &sb) != 0) {
            fprintf(stderr, "pz_fuzz_replay: %s: no such file\n", argv[a]);
            bad = 1;
        } else if (S_ISDIR(sb.st_mode)) {
            char **paths = NULL;
            int k, np = 0;
            if (fz_list_dir(argv[a], &paths, &np) != 0) return 1;
            for (k = 0; k < np; k++) {
                if (fz_run_file(t, paths[k]) == 0) n++;
                else bad = 1;
                free(paths[k]);
            }
            free(paths);
        } else if (fz_run_file(t, argv[a]) == 0) {
            n++;
        } else {
            bad = 1;
        }
    }
    printf("pz_fuzz_replay: %s: %d inputs ran\n", t->name, n);
    return bad ? 2 : 0;
}
