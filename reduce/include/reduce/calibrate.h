/* calibrate.h: fit case values to measured natural frequencies
 * (`piezoshell calibrate CASE.yaml`, issue 4 item 9).
 *
 * A few declared numbers of the case (calibrate.parameters: materials,
 * section thicknesses, support springs, numbers of the .geo through the
 * geometry section, which makes fe re-mesh) are fitted by least squares to
 * target frequencies (calibrate.targets, Hz):
 *   minimize  sum_i ((f_{m_i}(p) - t_i) / t_i)^2   [+ the band penalty]
 * over p in the box [min, max], by Levenberg-Marquardt in scaled
 * coordinates u in [0, 1] (u = (p - min) / (max - min), or
 * u = log(p / min) / log(max / min) for scale: log), with a
 * forward-difference Jacobian.  Each evaluation applies the values as
 * overrides "key=value" to the case (the file re-read with the run's own
 * overrides first, then the parameters), runs fe in memory (fe_case_model_read,
 * the mesh -- re-meshed with gmsh only when the geometry section changed --
 * and fe_assemble) and the eigen-solve of reduce (rd_modes_compute, the
 * lowest modes, complete by an inertia count).
 *
 * Mode matching: by order in the spectrum.  Target i is matched with mode
 * m_i (calibrate.modes, 1-based, default 1..n): the m_i-th lowest computed
 * frequency, whatever its shape.  The sorted frequencies are continuous in
 * the parameters, so the residual is continuous even when modes cross.
 * With calibrate.exclude_below = F (a band edge, Hz), the band [0, F) must
 * hold exactly the matched modes (then calibrate.modes must be 1..n and
 * every target below F): one more residual, the hinge
 *   max(0, (F - f_{n+1}) / F),
 * penalizes a mode that enters the band (a pair that splits, a mode that
 * comes down); a matched mode that leaves the band moves its own residual.
 * The count below F is proved at the start and at the end by the inertia
 * of K - (2 pi F)^2 M; a final count other than n is reported in
 * fitted.yaml (band_ok: false) and as a warning, not an error.
 *
 * The command writes OUTDIR/calibrate/fitted.yaml (atomically, as a stage
 * folder with a manifest): the fitted and start values, the targets, the
 * start and final frequencies, residuals, iterations, evaluations, the
 * band count, the case file and overrides of the run, and the exact
 * "--set key=value" lines and case-file edits that carry the values.
 */
#ifndef RD_CALIBRATE_H
#define RD_CALIBRATE_H

#include "core/case.h"
#include "core/ctx.h"
#include "core/pipeline.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The command (writes_folder = 1, folder "calibrate"; sections: fe's,
 * reduce, calibrate; keys: rd_calibrate_keys). */
extern const pz_stage_def rd_calibrate_command;
extern const pz_keydef rd_calibrate_keys[];
extern const int rd_calibrate_nkeys;

enum { RD_CAL_LINEAR = 0, RD_CAL_LOG = 1 };

typedef struct rd_cal_param {
    char *key;               /* dotted case path of a number
                                ("materials.gfrp.E", "geometry.mount_pos",
                                "supports.bolts.spring.2")                  */
    double min, max;         /* bounds, min < max (log: min > 0)            */
    int scale;               /* RD_CAL_LINEAR or RD_CAL_LOG                 */
    int geometry;            /* 1: a geometry.* number (fe re-meshes)       */
    double step;             /* forward-difference step in u (0 < step)     */
    double start;            /* the case's value at the start               */
} rd_cal_param;

typedef struct rd_cal_problem {
    int np;                  /* parameters                                  */
    rd_cal_param *p;         /* np                                          */
    int nt;                  /* targets                                     */
    double *target;          /* nt target frequencies [Hz], > 0             */
    int *mode;               /* nt matched mode numbers, 1-based, ascending */
    double exclude_below;    /* band edge [Hz]; 0: none                     */
    int max_iter;            /* Levenberg-Marquardt iterations (>= 1)       */
    double tol;              /* stop when max |relative error| < tol        */
} rd_cal_problem;

/* Read and check the calibrate section of a checked case (*pb new;
 * rd_cal_problem_free it).  PZ_ERR_INPUT "case.yaml:L:C: calibrate...."
 * naming the item for: no calibrate section or parameters, a key that
 * names no number of the case ("unknown parameter key"), min >= max, a
 * log scale with min <= 0, a start value outside [min, max], a parameter
 * twice, a modes list whose length differs from the targets' ("count
 * mismatch") or that is not ascending, a band edge that a target is not
 * below ("no target in band") or with modes other than 1..n. */
int rd_cal_problem_read(pz_ctx *c, const pz_case *cs, rd_cal_problem **pb);
void rd_cal_problem_free(pz_ctx *c, rd_cal_problem **pb);

typedef struct rd_cal_result {
    int np, nt;
    double *start;           /* np start values                             */
    double *value;           /* np fitted values                            */
    int *at_bound;           /* np: -1 at min, 1 at max, 0 inside           */
    double *freq0;           /* nt matched frequencies at the start [Hz]    */
    double *freq;            /* nt matched frequencies at the fit [Hz]      */
    double *resid;           /* nt (freq - target) / target                 */
    double next0, next;      /* first unmatched mode at start / fit [Hz]    */
    int nf;                  /* modes computed per evaluation              */
    double *spectrum0;       /* nf lowest frequencies at the start [Hz]     */
    double *spectrum;        /* nf lowest frequencies at the fit [Hz]       */
    double cost0, cost;      /* 1/2 |r|^2 at start / fit (with the penalty) */
    int iterations;          /* accepted Levenberg-Marquardt steps          */
    int evaluations;         /* fe + eigen-solve runs                       */
    int remeshes;            /* gmsh runs                                   */
    int converged;           /* 1: max |resid| < tol                        */
    char reason[160];        /* why the iteration stopped                   */
    long below0, below;      /* modes below exclude_below (inertia count)
                                at start / fit; -1 when no band edge        */
} rd_cal_result;

/* Fit (see the file comment).  cs: the checked case (its file and
 * overrides are re-applied at every evaluation); workdir: an existing
 * folder for gmsh's mesh.msh and gmsh.log.  *res new (rd_cal_result_free).
 * Progress through pz_log (level 1 per iteration, 2 per evaluation).
 * Status: PZ_OK; PZ_WARNING when the band count at the fit is not nt or
 * the fit did not converge (res is complete); PZ_ERR_INPUT for the faults
 * of rd_cal_problem_read, for a band edge with no mode below it at the
 * start ("no mode in band") and for the case's own faults (fe's and
 * reduce's messages, with the parameter values in force); PZ_ERR_NUMERIC
 * when the eigen-solve fails at the start or in a Jacobian column;
 * PZ_ERR_NOMEM.  A trial step whose evaluation fails is rejected. */
int rd_calibrate(pz_ctx *c, const pz_case *cs, const rd_cal_problem *pb,
                 const char *workdir, rd_cal_result **res);
void rd_cal_result_free(pz_ctx *c, rd_cal_result **res);

/* The lowest nf frequencies [Hz] of the case with the np values applied as
 * overrides key[j]=value[j] (fe in memory, mesh in workdir, eigen-solve as
 * in rd_calibrate).  For tests: targets from known values.  freq: nf.
 * Status as rd_calibrate's evaluations. */
int rd_calibrate_frequencies(pz_ctx *c, const pz_case *cs, int np,
                             const char *const *key, const double *value,
                             int nf, const char *workdir, double *freq);

/* Write the result as YAML to path (fitted.yaml; see the file comment).
 * PZ_ERR_IO, PZ_ERR_NOMEM. */
int rd_cal_result_write(pz_ctx *c, const char *path, const pz_case *cs,
                        const rd_cal_problem *pb, const rd_cal_result *res);

#ifdef __cplusplus
}
#endif
#endif /* RD_CALIBRATE_H */
