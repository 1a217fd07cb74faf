/* stages.c: which stages are compiled in (see stages.h). */
#include "stages.h"

#include <stddef.h>

#ifdef PZ_HAVE_FE
extern const pz_stage_def fe_stage;
extern const pz_stage_def fe_static_command;
#endif
#ifdef PZ_HAVE_REDUCE
extern const pz_stage_def rd_stage;
#endif
#ifdef PZ_HAVE_REDUCE_CALIBRATE
extern const pz_stage_def rd_calibrate_command;
#endif
#ifdef PZ_HAVE_DESIGN
extern const pz_stage_def dsn_stage;
#endif
#ifdef PZ_HAVE_CODEGEN
extern const pz_stage_def cg_stage;
#endif
#ifdef PZ_HAVE_SIM
extern const pz_stage_def rt_sim_stage;
#endif

const char *const pz_cli_all_stages[] = {"fe", "reduce", "design", "codegen",
                                         "sim", NULL};

static const pz_stage_def *const pz_stages[] = {
#ifdef PZ_HAVE_FE
    &fe_stage,
#endif
#ifdef PZ_HAVE_REDUCE
    &rd_stage,
#endif
#ifdef PZ_HAVE_DESIGN
    &dsn_stage,
#endif
#ifdef PZ_HAVE_CODEGEN
    &cg_stage,
#endif
#ifdef PZ_HAVE_SIM
    &rt_sim_stage,
#endif
    NULL};

static const pz_stage_def *const pz_commands[] = {
#ifdef PZ_HAVE_FE_STATIC
    &fe_static_command,
#endif
#ifdef PZ_HAVE_REDUCE_CALIBRATE
    &rd_calibrate_command,
#endif
    NULL};

const pz_stage_def *const *pz_cli_stages(void) { return pz_stages; }
const pz_stage_def *const *pz_cli_commands(void) { return pz_commands; }
