/* stage.h: the 'design' stage of the pipeline (paper section 2).
 *
 * Reads OUTDIR/reduce/ (A B E C D F .mtx and the manifest's channel names)
 * and the case file's design section, runs dsn_design_run and writes
 * OUTDIR/design/: Phi Gamma Eps (2.2), Phi_a Gamma_a (2.4 or rotation
 * blocks), Phi_d Gamma_d (2.7), L (2.9), Lest (2.11), Ac Bc Cc Dc Bcu (the
 * controller), P M (the Riccati solutions) .mtx, analysis.yaml, and the
 * manifest data (T, frequencies, channels, state partition, exact tones,
 * solver checks).  When reduce/ has truth/, the controller is closed with
 * the truth model (truth.h) and its spectral radius recorded (data.truth,
 * analysis.yaml truth); an unstable loop is PZ_ERR_INPUT unless
 * design.truth_check is warn or off.  Keys: docs/design.md.
 */
#ifndef DSN_STAGE_H
#define DSN_STAGE_H

#include "core/pipeline.h"

#ifdef __cplusplus
extern "C" {
#endif

extern const pz_stage_def dsn_stage;

/* The key table of the design section (also in dsn_stage.keys). */
extern const pz_keydef dsn_keys[];
extern const int dsn_nkeys;

#ifdef __cplusplus
}
#endif
#endif /* DSN_STAGE_H */
