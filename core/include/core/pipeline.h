/* pipeline.h: how a stage (or a command such as 'static') plugs into the
 * piezoshell command line and the pipeline driver.
 *
 * Each module exports one pz_stage_def per subcommand.  The command line
 * (cli/) lists the ones compiled in: a stage that is not built is not
 * listed.  pz_stage_execute runs a stage with the guarantees of the design:
 * the input record (case sections it declares, overrides touching them, the
 * upstream manifests, extra files it names, the build id) is computed first;
 * when it matches the record in the existing folder's manifest the stage is
 * skipped (unless forced); otherwise the stage writes into a fresh
 * <stage>.tmp/ and the folder is committed atomically.  On any error the tmp
 * folder is removed and the previous folder is left as it was.
 */
#ifndef PZ_PIPELINE_H
#define PZ_PIPELINE_H

#include "core/case.h"
#include "core/ctx.h"
#include "core/stage.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct pz_stage_def pz_stage_def;
struct pz_stage_def {
    const char *name;                 /* subcommand, and folder for stages */
    const char *summary;              /* one line for 'piezoshell --help'   */
    const char *help;                 /* more text for '<name> --help'      */
    int writes_folder;                /* 1: a stage writing OUTDIR/<name>/ */
    const char *const *sections;      /* case sections read; NULL-ended    */
    const char *const *upstream;      /* stage folders read; NULL-ended    */
    const pz_keydef *keys;            /* the keys this stage declares      */
    int nkeys;
    /* Add the files the stage will read besides the case and upstream
     * folders (the mesh, say) to rec.  May be NULL. */
    int (*record)(pz_ctx *c, const pz_case *cs, const char *outdir,
                  pz_record *rec);
    /* Do the work.  For a stage, write every artifact into w's folder and
     * add manifest data (pz_stage_manifest(w)); do not commit.  For a
     * command (writes_folder == 0) w is NULL. */
    int (*run)(pz_ctx *c, const pz_case *cs, const char *outdir,
               pz_stage_writer *w);
};

/* Run a stage (see above).  force: run even when fresh.  *ran (may be NULL)
 * gets 1 when the stage ran, 0 when it was fresh and skipped. */
int pz_stage_execute(pz_ctx *c, const pz_stage_def *def, const pz_case *cs,
                     const char *outdir, int force, int *ran);

/* The input record the stage would have now. */
int pz_stage_record(pz_ctx *c, const pz_stage_def *def, const pz_case *cs,
                    const char *outdir, pz_record **rec);

#ifdef __cplusplus
}
#endif
#endif /* PZ_PIPELINE_H */
