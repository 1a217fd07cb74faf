/* fz_targets.h: the fuzz targets as plain functions, for the replay
 * driver (fz_replay.c) and the regression test (tests/fuzz/test_replay.c).
 *
 * In the normal build each harness fz_<name>.c is compiled with its
 * LLVMFuzzerTestOneInput renamed to fz_entry_<name> (fuzz/CMakeLists.txt),
 * so that all of them link into one program built by any C compiler. */
#ifndef FZ_TARGETS_H
#define FZ_TARGETS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef int (*fz_entry)(const uint8_t *data, size_t size);

typedef struct fz_target {
    const char *name;    /* "mm_dense": corpus in fuzz/corpus/<name>/    */
    fz_entry run;        /* its LLVMFuzzerTestOneInput                   */
} fz_target;

/* The targets of this build, ending with {NULL, NULL}. */
extern const fz_target fz_targets[];
/* The target called name, or NULL. */
const fz_target *fz_target_find(const char *name);

/* Read a whole file into a new malloc'ed buffer (*len bytes).  0 ok, -1
 * when it cannot be read. */
int fz_read_file(const char *path, uint8_t **buf, size_t *len);
/* The regular files of a folder, sorted by name, as new malloc'ed paths
 * "dir/name" in *paths (free each and the array); *n may be 0 (a missing
 * folder has no files).  0 ok, -1 on allocation failure. */
int fz_list_dir(const char *dir, char ***paths, int *n);

#ifdef __cplusplus
}
#endif
#endif /* FZ_TARGETS_H */
