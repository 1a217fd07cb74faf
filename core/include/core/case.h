/* case.h: the case file, its overrides, and the key registry.
 *
 * A case is one YAML mapping (see docs/case-file.md).  Each stage declares
 * the keys it reads in a table of pz_keydef: a dotted path, where '*' stands
 * for one user-chosen name (materials.*.E), its type, unit, default, range
 * and a line of documentation.  The registry collects the tables of the
 * stages that are built.  pz_case_check then walks every declared section of
 * the case and refuses an unknown key with its line and the closest known
 * key; a section owned by a stage that is not built is listed in
 * ctx->warnings as not checked and does not fail.
 *
 * Overrides "--set section.key=value" are split at the last dot into a
 * parent path and a key; the value is parsed as a YAML flow scalar or
 * collection (so --set design.frequencies=[9.573] works) and replaces or adds
 * that key before checking.  Every getter reports errors as
 * "case.yaml:12:5: design.R = -1 is out of range (0, inf)" or, for an
 * override, "--set design.R=-1: ...".
 */
#ifndef PZ_CASE_H
#define PZ_CASE_H

#include "core/ctx.h"
#include "core/yaml.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    PZ_KEY_REAL = 0,     /* a number                                        */
    PZ_KEY_INT,          /* an integer                                      */
    PZ_KEY_BOOL,         /* true/false                                      */
    PZ_KEY_STRING,       /* a scalar string                                 */
    PZ_KEY_REALS,        /* a sequence of numbers                           */
    PZ_KEY_STRINGS,      /* a sequence of strings                           */
    PZ_KEY_MAP,          /* a mapping whose keys are declared separately    */
    PZ_KEY_ANY           /* anything: the stage checks it (e.g. Q: identity
                            or a list); children are not walked             */
} pz_keytype;

typedef struct pz_keydef {
    const char *path;    /* "design.R", "materials.*.E"                     */
    pz_keytype type;
    const char *unit;    /* "V^-2", "Hz", "" for none                       */
    const char *dflt;    /* default as YAML text, NULL if none              */
    double min, max;     /* allowed range (inclusive) for REAL/INT/REALS    */
    int min_open;        /* 1: min excluded (v > min)                       */
    int required;        /* 1: must be present when its parent is          */
    const char *doc;     /* one line for docs and 'piezoshell keys'        */
} pz_keydef;

/* Sections of the case and the stage that owns each (fixed by the design).
 * pz_section_owner("design") == "design"; "materials" -> "fe";
 * "hardware" -> "codegen"; NULL for a section that no stage owns. */
const char *pz_section_owner(const char *section);

typedef struct pz_registry pz_registry;
int pz_registry_new(pz_ctx *c, pz_registry **r);
void pz_registry_free(pz_ctx *c, pz_registry **r);
/* Add a stage's table (kept by pointer: static storage). */
int pz_registry_add(pz_ctx *c, pz_registry *r, const char *stage,
                    const pz_keydef *defs, int ndefs);
/* Definition matching a concrete dotted path, or NULL. */
const pz_keydef *pz_registry_find(const pz_registry *r, const char *path);
/* Iterate: the k-th definition (k from 0) and its stage, or NULL at end. */
const pz_keydef *pz_registry_get(const pz_registry *r, int k,
                                 const char **stage);

typedef struct pz_case {
    pz_ydoc *doc;         /* the case tree, overrides applied               */
    char *path;           /* as given                                       */
    char *dir;            /* folder of the case file (for relative paths)   */
    char *name;           /* file name without folder and extension         */
    int noverrides;
    char **overrides;     /* "key=value" as given, in order                 */
    const pz_registry *reg;
} pz_case;

/* Load a case file and apply the overrides (may be NULL / 0).  Does not
 * check keys (pz_case_check does). */
int pz_case_load(pz_ctx *c, const char *path, const char *const *overrides,
                 int noverrides, pz_case **cs);
void pz_case_free(pz_ctx *c, pz_case **cs);
/* Check every section against the registry (unknown keys, types, ranges,
 * required keys).  Remembers reg for the getters. */
int pz_case_check(pz_ctx *c, pz_case *cs, const pz_registry *reg);

/* Typed getters at a full dotted path.  The definition supplies the
 * default (used when the key is absent; PZ_ERR_INPUT "missing required key"
 * when there is none), the range and the type.  Paths with user names
 * (materials.gfrp.E) match their '*' pattern. */
int pz_case_real(pz_ctx *c, const pz_case *cs, const char *path, double *v);
int pz_case_int(pz_ctx *c, const pz_case *cs, const char *path, long *v);
int pz_case_bool(pz_ctx *c, const pz_case *cs, const char *path, int *v);
/* The string stays owned by the case (or is the static default). */
int pz_case_string(pz_ctx *c, const pz_case *cs, const char *path,
                   const char **v);
/* A new array of n numbers (pz_free it). */
int pz_case_reals(pz_ctx *c, const pz_case *cs, const char *path, double **v,
                  int *n);
/* The node itself (NULL when absent), for PZ_KEY_ANY/MAP keys. */
const pz_ynode *pz_case_node(const pz_case *cs, const char *path);
/* "file:line:col" of the node at path (or of the section, or the file). */
const char *pz_case_where(const pz_case *cs, const char *path, char *buf,
                          size_t size);
/* A path relative to the case file's folder made usable (new string). */
char *pz_case_resolve(pz_ctx *c, const pz_case *cs, const char *relpath);

/* Levenshtein distance, for "did you mean" suggestions. */
int pz_edit_distance(const char *a, const char *b);

#ifdef __cplusplus
}
#endif
#endif /* PZ_CASE_H */
