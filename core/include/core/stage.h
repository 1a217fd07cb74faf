/* stage.h: stage folders, manifests and input records.
 *
 * A stage writes into OUTDIR/<stage>.tmp/, then pz_stage_commit hashes every
 * file there, writes manifest.yaml last, fsyncs, and swaps the folder into
 * place with renameat2(RENAME_EXCHANGE) (a plain rename when there is no old
 * folder), then deletes the old one.  An interrupted run leaves either the
 * old folder or the new one, never a mix and never none; a stray
 * <stage>.tmp/ or <stage>.old/ from an interrupted run is removed at the next
 * begin.
 *
 * manifest.yaml (fixed keys; stages add their own under 'data'):
 *   piezoshell_manifest: 1
 *   stage: reduce
 *   case: funnel
 *   tool: {version: 0.1.0, build_id: <16 hex>}
 *   inputs:                       # the input record
 *     build_id: <16 hex>
 *     sections: {reduce: <hash>, ...}     # canonical YAML of each section
 *     overrides: [ "reduce.modes=4" ]     # those touching read sections
 *     files: {<path>: <hash>}             # every other file read
 *     upstream: {fe: <hash of fe/manifest.yaml>}
 *   files: {A.mtx: {xxh3: <hash>, bytes: N}, ...}
 *   data: {...}                            # stage-specific
 *
 * pz_stage_open verifies a stage folder before a later stage reads it:
 * manifest present and well formed, every listed file present with its
 * hash, no file missing from the list.  A folder that fails is refused with
 * PZ_ERR_INPUT naming the file.
 */
#ifndef PZ_STAGE_H
#define PZ_STAGE_H

#include "core/case.h"
#include "core/ctx.h"
#include "core/mm.h"
#include "core/yaml.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the input record ------------------------------------------------ */

/* What a stage read: built by the stage driver before running the stage,
 * stored in the manifest, compared with the present to decide re-runs. */
typedef struct pz_record {
    pz_ynode *map;      /* the 'inputs' mapping, as it will be written */
} pz_record;

int pz_record_new(pz_ctx *c, pz_record **r);
void pz_record_free(pz_ctx *c, pz_record **r);
/* Hash the canonical form of case section 'section' (absent: "absent"). */
int pz_record_section(pz_ctx *c, pz_record *r, const pz_case *cs,
                      const char *section);
/* Hash a file the stage reads (name as recorded: the path as given). */
int pz_record_file(pz_ctx *c, pz_record *r, const char *path);
/* Hash OUTDIR/<stage>/manifest.yaml (PZ_ERR_INPUT if it is missing). */
int pz_record_upstream(pz_ctx *c, pz_record *r, const char *outdir,
                       const char *stage);
/* Record the overrides of cs whose path starts with one of the sections. */
int pz_record_overrides(pz_ctx *c, pz_record *r, const pz_case *cs,
                        const char *const *sections);

/* ---- writing a stage folder ------------------------------------------ */

typedef struct pz_stage_writer pz_stage_writer;

/* Create OUTDIR (and parents) and an empty OUTDIR/<stage>.tmp/. */
int pz_stage_begin(pz_ctx *c, const char *outdir, const char *stage,
                   pz_stage_writer **w);
/* The tmp folder, and a path inside it (new string, pz_free it). */
const char *pz_stage_dir(const pz_stage_writer *w);
char *pz_stage_path(pz_ctx *c, const pz_stage_writer *w, const char *name);
/* Write a matrix as name (a path inside the tmp folder, "truth/A.mtx")
 * with the comment line (core/mm.h).  PZ_ERR_NOMEM, the writer's codes. */
int pz_stage_write_dense(pz_ctx *c, const pz_stage_writer *w,
                         const char *name, const pz_mat *A,
                         const char *comment);
int pz_stage_write_sparse(pz_ctx *c, const pz_stage_writer *w,
                          const char *name, const pz_sparse *A,
                          const char *comment);
/* The manifest under construction: stages add keys under "data." (e.g.
 * pz_ymap_set_real(c, pz_stage_manifest(w), "data.T", 1e-3)). */
pz_ynode *pz_stage_manifest(pz_stage_writer *w);
/* Hash the files, write the manifest with case name and record (the record
 * is copied), swap into place, delete the old folder; frees *w. */
int pz_stage_commit(pz_ctx *c, pz_stage_writer **w, const char *casename,
                    const pz_record *rec);
/* Remove the tmp folder and free *w (NULL fine). */
void pz_stage_abort(pz_ctx *c, pz_stage_writer **w);

/* ---- reading a stage folder ------------------------------------------ */

typedef struct pz_stage_in {
    char *dir;          /* OUTDIR/<stage>                                  */
    pz_ydoc *manifest;  /* the parsed manifest                             */
} pz_stage_in;

/* Open and verify OUTDIR/<stage>/ (see above). */
int pz_stage_open(pz_ctx *c, const char *outdir, const char *stage,
                  pz_stage_in **in);
/* Open and verify a stage folder at an explicit path (tests/data/...). */
int pz_stage_open_dir(pz_ctx *c, const char *dir, const char *stage,
                      pz_stage_in **in);
void pz_stage_in_free(pz_ctx *c, pz_stage_in **in);
/* Path of a file in the folder (new string); PZ_ERR_INPUT naming the
 * manifest when the manifest does not list it. */
int pz_stage_in_path(pz_ctx *c, const pz_stage_in *in, const char *name,
                     char **path);
/* The manifest's data.<dotted> node, or NULL. */
const pz_ynode *pz_stage_in_data(const pz_stage_in *in, const char *dotted);

/* ---- freshness ------------------------------------------------------- */

enum { PZ_STAGE_FRESH = 0, PZ_STAGE_STALE = 1, PZ_STAGE_MISSING = 2 };

/* Compare OUTDIR/<stage>/manifest.yaml's input record with rec.  *state
 * gets one of the values above; why (may be NULL) gets a short reason
 * ("section design changed", "fe/manifest.yaml changed", ...). */
int pz_stage_freshness(pz_ctx *c, const char *outdir, const char *stage,
                       const pz_record *rec, int *state, char *why,
                       size_t whysize);

/* ---- file-system helpers --------------------------------------------- */

/* mkdir -p */
int pz_mkdirs(pz_ctx *c, const char *path);
/* rm -rf (refuses "", "/" and paths with ".." components). */
int pz_rmtree(pz_ctx *c, const char *path);
/* Read a whole file into a new buffer (NUL-terminated; len excludes it). */
int pz_read_file(pz_ctx *c, const char *path, char **buf, size_t *len);
/* Write a buffer to path via path.part + fsync + rename. */
int pz_write_file(pz_ctx *c, const char *path, const char *buf, size_t len);

/* Test hook: when the environment variable PIEZOSHELL_KILL_AT names a
 * point ("commit:before-manifest", "commit:before-swap",
 * "commit:after-swap"), the process raises SIGKILL there.  Used by the
 * interruption tests; unset in normal runs. */
void pz_kill_point(const char *name);

#ifdef __cplusplus
}
#endif
#endif /* PZ_STAGE_H */
