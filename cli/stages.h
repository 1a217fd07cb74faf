/* stages.h: the stages and commands compiled into this build of the
 * command, in pipeline order.  CMake defines PZ_HAVE_<MODULE> for each
 * module that is built; a module that is not built is simply absent. */
#ifndef PZ_CLI_STAGES_H
#define PZ_CLI_STAGES_H

#include "core/pipeline.h"

/* NULL-terminated list of the stages that are built, in pipeline order. */
const pz_stage_def *const *pz_cli_stages(void);
/* NULL-terminated list of the other commands (static, calibrate, ...). */
const pz_stage_def *const *pz_cli_commands(void);
/* The names of every stage of the design, built or not, in order. */
extern const char *const pz_cli_all_stages[];

#endif
