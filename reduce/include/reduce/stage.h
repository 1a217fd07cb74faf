/* stage.h: the reduce stage as the command line sees it
 * (`piezoshell reduce CASE.yaml`, core/pipeline.h).  What it reads and
 * writes: reduce/src/stage.c and docs/reduce.md. */
#ifndef RD_STAGE_H
#define RD_STAGE_H

#include "core/pipeline.h"

#ifdef __cplusplus
extern "C" {
#endif

/* sections {"reduce"}, upstream {"fe"}, the reduce.* keys */
extern const pz_stage_def rd_stage;

/* The stage's run(): read OUTDIR/fe/, write the reduce artifacts into w's
 * folder and the manifest data.  Status codes: see stage.c. */
int rd_stage_run(pz_ctx *c, const pz_case *cs, const char *outdir,
                 pz_stage_writer *w);

#ifdef __cplusplus
}
#endif
#endif /* RD_STAGE_H */
