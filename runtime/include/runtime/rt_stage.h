/* rt_stage.h: the 'sim' stage -- `piezoshell sim CASE.yaml`.
 *
 * Reads OUTDIR/reduce/ (the truth model in truth/, channel names),
 * OUTDIR/design/ (T, the channels used, Ac Bc Cc Dc for the closed-loop
 * spectral radius) and OUTDIR/codegen/<prefix>/ (the emitted controller,
 * compiled with cc and loaded: runtime/rt_gen.h), and the case sections
 * 'sim' and 'hardware'.  Runs the target-side loop with the generated code
 * against the plant simulator: control off, then on at sim.control_on
 * (runtime/rt_sim.h), and writes OUTDIR/sim/:
 *   log.csv        t, shaker force, every sensor (ADC V), the controller's
 *                  actuators (applied patch V), every measurement point,
 *                  the loop's flags, one row per control period;
 *   metrics.yaml   the metrics fixed in the sim issue (rt_sim.h), fault
 *                  counters and the closed-loop spectral radius;
 *   spectrum.csv   amplitude spectra of the feedback sensor over the 2 s
 *                  before switch-on and over [t_on + 1, t_on + 3) s;
 *   plot.gp, sensor.png, control.png, measurements.png, spectrum.png
 *                  (gnuplot; skipped with a warning when it is missing).
 * Keys: docs/sim.md and `piezoshell keys`.
 */
#ifndef RT_STAGE_H
#define RT_STAGE_H

#include "core/pipeline.h"

#ifdef __cplusplus
extern "C" {
#endif

extern const pz_stage_def rt_sim_stage;

#ifdef __cplusplus
}
#endif
#endif /* RT_STAGE_H */
