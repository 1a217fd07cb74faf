/* rt_paper_run.h: one of the paper's experiments (issue 7, item 4) in a
 * test, through the real stages design -> codegen -> sim
 * (pz_stage_execute, as the command runs them), shared by test_paper.c
 * (the synthetic stand-in) and test_funnel.c (the funnel case), so that
 * both compare the same quantity the same way.
 *
 * The metric is the sim stage's own, fixed in issue 7 (item 3) before any
 * result: RMS over [t_on - 2, t_on) against [t_on + 1, t_on + 3) at all
 * measurement points together (sim/manifest.yaml
 * data.metrics.measurement_ratio); the feedback sensor's ratio
 * (amplitude_ratio) and the truth-model closed-loop spectral radius are
 * read beside it for the messages. */
#ifndef RT_PAPER_RUN_H
#define RT_PAPER_RUN_H

#include "core/case.h"
#include "core/ctx.h"

typedef struct rt_paper_metrics {
    double measurement_ratio;   /* all measurement points together      */
    double amplitude_ratio;     /* the feedback sensor                   */
    double spectral_radius;     /* truth model with the controller       */
} rt_paper_metrics;

/* The registry of the design, codegen and sim stages' keys (new; free
 * with pz_registry_free).  Sections of other stages (fe, reduce) are not
 * walked by pz_case_check then (a warning, cleared). */
void rt_paper_registry(pz_ctx *c, pz_registry **reg);

/* Run one experiment: copy MODEL/reduce (and MODEL/fe when it exists)
 * into DIR/NAME, load the case CASEP with the NSETS overrides SETS, run
 * design, codegen and sim there and read sim's metrics.  Fails the test
 * (cmocka) on any stage error. */
rt_paper_metrics rt_paper_run(pz_ctx *c, const pz_registry *reg,
                              const char *casep, const char *model,
                              const char *dir, const char *name,
                              const char *const *sets, int nsets);

#endif /* RT_PAPER_RUN_H */
