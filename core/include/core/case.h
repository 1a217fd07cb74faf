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
 * Paths.  A pz_keydef path is dotted; a component '*' matches one
 * user-chosen mapping key (materials.*.E), a component '[]' one item of a
 * sequence (sim.excitation.[].sine, for a PZ_KEY_LIST).  Intermediate
 * mappings need no definition of their own (declaring materials.*.E makes
 * 'materials' and 'materials.gfrp' mappings), but may have one (PZ_KEY_MAP)
 * to be documented or required.  Keys of a checked section may not contain
 * '.'.  Concrete paths given to the getters index sequences by number:
 * "sections.wall.layers.0.thickness".
 *
 * Overrides "--set section.key=value" are split at the last dot into a
 * parent path and a key; the value is parsed as a YAML flow scalar or
 * collection (so --set design.frequencies=[9.573] works) and replaces or adds
 * that key before checking.  Every getter reports errors as
 * "case.yaml:12:5: design.R = -1 is out of range: must be > 0" or, for an
 * override, "--set design.R=-1: design.R = -1 is out of range: ...".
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
    PZ_KEY_ANY,          /* anything: the stage checks it (e.g. Q: identity
                            or a list); children are not walked             */
    PZ_KEY_LIST          /* a sequence whose items are declared as
                            '<path>.[]' (a scalar type, or PZ_KEY_MAP with
                            keys '<path>.[].<key>'); items not walked when
                            no '<path>.[]' definition exists               */
} pz_keytype;

typedef struct pz_keydef {
    const char *path;    /* "design.R", "materials.*.E"                     */
    pz_keytype type;
    const char *unit;    /* "V^-2", "Hz", "" for none                       */
    const char *dflt;    /* default as YAML text, NULL if none              */
    double min, max;     /* allowed range (inclusive) for REAL/INT/REALS;
                            min == max == 0: no range (but min_open = 1
                            then still means v > 0); use -HUGE_VAL /
                            HUGE_VAL for an open side: {0, HUGE_VAL} is
                            v >= 0                                         */
    int min_open;        /* 1: min excluded (v > min)                       */
    int required;        /* 1: must be present when its parent is (a top-
                            level key: always); the last path component
                            must then be a name, not '*' or '[]'          */
    const char *doc;     /* one line for docs and 'piezoshell keys'        */
} pz_keydef;

/* Sections of the case and the stage that owns each (fixed by the design).
 * pz_section_owner("design") == "design"; "materials" -> "fe";
 * "hardware" -> "codegen"; "" for the top-level scalars anyone may have
 * ("name", "description"); NULL for a section that no stage owns.
 *   fe:      mesh geometry materials sections patches channels supports
 *            shaker measurements damping static
 *   reduce:  reduce calibrate        design: design
 *   codegen: codegen hardware        sim:    sim deploy               */
const char *pz_section_owner(const char *section);

typedef struct pz_registry pz_registry;
/* New empty registry (*r; pz_registry_free it).  PZ_ERR_NOMEM. */
int pz_registry_new(pz_ctx *c, pz_registry **r);
void pz_registry_free(pz_ctx *c, pz_registry **r);
/* Add a stage's table (stage name and table kept by pointer: static
 * storage).  Validates the table: PZ_ERR_INTERNAL naming the definition
 * for an empty or malformed path, a section no stage owns, min > max, a
 * required wildcard, a default that does not parse or has the wrong type
 * or range, or a stage added twice.  A stage may declare keys in sections
 * it does not own (sim reads hardware): a section is checked when its
 * owner is registered, against the keys every registered stage declares. */
int pz_registry_add(pz_ctx *c, pz_registry *r, const char *stage,
                    const pz_keydef *defs, int ndefs);
/* 1 when stage has been added. */
int pz_registry_has_stage(const pz_registry *r, const char *stage);
/* Definition matching a concrete dotted path, or NULL (the most specific
 * match: fewest wildcards, then the first registered). */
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
    char **origins;       /* "--set key=value", the origin of its nodes     */
    const pz_registry *reg;
} pz_case;

/* Load a case file and apply the overrides (may be NULL / 0), each
 * "a.b.key=value": split at the first '=', the path at its last dot; the
 * value parsed as YAML (pz_yaml_load_value) replaces or adds a.b.key, the
 * mappings on the way are created when absent.  Every node of the value
 * gets the origin "--set a.b.key=value", so that messages name it.  Does
 * not check keys (pz_case_check does).  Errors: those of pz_yaml_load_file;
 * PZ_ERR_INPUT when the root is not a mapping, and "--set X: ..." for an
 * override without '=', with an empty key or path component, with a value
 * that does not parse, or whose parent exists and is not a mapping. */
int pz_case_load(pz_ctx *c, const char *path, const char *const *overrides,
                 int noverrides, pz_case **cs);
void pz_case_free(pz_ctx *c, pz_case **cs);
/* Check every section against the registry (unknown keys, types, ranges,
 * required keys).  Remembers reg for the getters.  Returns PZ_OK, or the
 * first error: PZ_ERR_INPUT "file:line:col: unknown key 'design.Rr' in
 * section 'design'; did you mean 'R'?", "unknown section", "... must be a
 * number ...", "... is out of range: must be > 0", "missing required key".
 * A section whose owner stage is not registered is not walked: a warning
 * "section 'codegen' (line N) not checked: the codegen stage is not built"
 * goes to c->warnings (c->status becomes PZ_WARNING) and PZ_OK is
 * returned; likewise "... not checked: the sim stage declares no keys in
 * it" when the owner is registered but no stage declares a key there.
 * "name" and "description" (owner "") must be scalars unless declared. */
int pz_case_check(pz_ctx *c, pz_case *cs, const pz_registry *reg);

/* Typed getters at a full dotted path.  The definition supplies the
 * default (used when the key is absent; PZ_ERR_INPUT "missing required key"
 * when there is none), the range and the type.  Paths with user names
 * (materials.gfrp.E) match their '*' pattern.  PZ_ERR_INTERNAL when
 * pz_case_check has not been called, when the path is not declared, or
 * when the getter does not fit the declared type (pz_case_real also reads
 * INT keys).  STRING defaults are the dflt text verbatim. */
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
