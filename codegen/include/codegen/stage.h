/* stage.h: the 'codegen' stage of the piezoshell pipeline.
 *
 * Reads OUTDIR/design/ (THE CONTROLLER FORM: Ac Bc Cc Dc Bcu, Phi Gamma
 * Eps, manifest data T, partition, tones, sensors) and OUTDIR/reduce/
 * (C.mtx and the channel names), the case sections 'codegen' and
 * 'hardware', and writes OUTDIR/codegen/<prefix>/ (cg_emit) with manifest
 * data: prefix, numeric, word lengths, equivalence error, closed-loop
 * spectral radii, scales and bounds, quantized tones.  Keys: codegen.numeric
 * (double|float|fixed), codegen.coef_bits, codegen.state_bits (16|32),
 * codegen.prefix, codegen.vectors; hardware.dac.range/bits,
 * hardware.amplifier.gain/limit, hardware.sensor_conditioning.gain,
 * hardware.adc.range/bits/noise_rms, hardware.disturbance.amplitude_max
 * (docs/codegen.md).  A word length too short for the design is refused
 * with PZ_ERR_INPUT (exit 2) naming the key.
 */
#ifndef CG_STAGE_H
#define CG_STAGE_H

#include "core/pipeline.h"

#ifdef __cplusplus
extern "C" {
#endif

extern const pz_stage_def cg_stage;
extern const pz_keydef cg_keys[];
extern const int cg_nkeys;

#ifdef __cplusplus
}
#endif
#endif /* CG_STAGE_H */
