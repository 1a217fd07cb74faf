/* yaml.h: a YAML document tree with the line and column of every node.
 *
 * Read with libyaml (the event parser).  Supported: block and flow mappings
 * and sequences, plain and quoted scalars, comments.  Refused with
 * PZ_ERR_INPUT and "file:line:col: ...": syntax errors, anchors and aliases
 * (a case file has no use for them, and they make line numbers ambiguous),
 * tags, duplicate keys in a mapping, non-scalar keys, more than one document.
 *
 * The same tree serves to build documents (manifests): pz_ynode_* builders
 * and pz_yaml_emit, which writes block style in insertion order, scalars
 * quoted only when needed, doubles exactly (the shortest of %.15g, %.16g,
 * %.17g that reads back to the same double): the same tree always gives
 * the same bytes, and emit -> parse -> emit is a fixed point.
 *
 * Scalars and quoting.  A scalar's meaning is its text plus one bit,
 * 'quoted', which says "this is a string even if it reads as a number,
 * boolean or null".  The strict conversions (pz_ynode_real/int/bool) refuse
 * quoted scalars ("10" in quotes is a string, not a number).  The emitter
 * writes a scalar plain when plain style gives back the same text and, for
 * a quoted scalar, when the text does not read as a number, boolean or null;
 * otherwise double-quoted with escapes.  So 'abc', "abc" and abc are the
 * same scalar for emit and canonical, while "10" and 10 differ.  Builders:
 * pz_ynode_new_str makes a quoted (string) scalar, pz_ynode_new_real and
 * pz_ynode_new_int plain ones.
 *
 * Memory: every node and string is allocated with pz_malloc on the ctx
 * given; libyaml's own buffers use plain malloc and are released before
 * return on every path.
 */
#ifndef PZ_YAML_H
#define PZ_YAML_H

#include <stddef.h>
#include <stdint.h>

#include "core/ctx.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { PZ_Y_SCALAR = 0, PZ_Y_MAP = 1, PZ_Y_SEQ = 2 } pz_ykind;

typedef struct pz_ynode pz_ynode;
struct pz_ynode {
    pz_ykind kind;
    char *str;          /* scalar text (NUL-terminated); NULL otherwise     */
    int quoted;         /* scalar was quoted in the source ('...' or "...")
                           or built by pz_ynode_new_str: a string, even if
                           its text reads as a number                      */
    int line, col;      /* 1-based position in the source (col counts
                           characters); 0 if built or set from the
                           command line                                    */
    const char *origin; /* NULL: from the document's file; otherwise a
                           description such as "--set design.R=5"          */
    int n;              /* number of children                              */
    int cap;            /* capacity of keys/vals                            */
    pz_ynode **keys;    /* MAP: n scalar keys, in document order            */
    pz_ynode **vals;    /* MAP: values; SEQ: the n items                    */
};

typedef struct pz_ydoc {
    char *path;         /* file name used in messages                       */
    pz_ynode *root;     /* a mapping for case files and manifests           */
} pz_ydoc;

/* Load a file into a new document (*doc; pz_ydoc_free it).  An empty file
 * (or one with only comments, or an empty document "---") gives an empty
 * mapping; otherwise the root is whatever the document holds.  Errors:
 * PZ_ERR_INPUT "path: cannot open: ..." (missing, unreadable, a folder) and
 * "path:line:col: ..." for the content (see the top of this file),
 * PZ_ERR_IO when reading fails midway, PZ_ERR_NOMEM.  *doc is NULL on
 * error. */
int pz_yaml_load_file(pz_ctx *c, const char *path, pz_ydoc **doc);
/* Parse a buffer of len bytes (need not be NUL-terminated); name is used
 * in messages as the file name.  Same rules and codes as above. */
int pz_yaml_load_string(pz_ctx *c, const char *name, const char *buf,
                        size_t len, pz_ydoc **doc);
/* Parse a value given on the command line ("5", "[9.573, 23.3]",
 * "{a: 1}") into a new tree (*node; pz_ynode_free it) whose nodes all have
 * line = col = 0 and the given origin (kept by pointer: it must outlive
 * the tree), e.g. "--set design.R=5".  An empty text gives an empty plain
 * scalar (a YAML null), not a mapping.  Errors: PZ_ERR_INPUT
 * "origin: <problem> (column N of the value)", PZ_ERR_NOMEM. */
int pz_yaml_load_value(pz_ctx *c, const char *origin, const char *text,
                       pz_ynode **node);
void pz_ydoc_free(pz_ctx *c, pz_ydoc **doc);

/* Child of a mapping by key, or NULL (also when node is not a mapping). */
pz_ynode *pz_ymap_get(const pz_ynode *map, const char *key);
/* Node at a dotted path "a.b.c" below node, or NULL.  A component made of
 * digits indexes a sequence (0-based: "layers.0.thickness"); in a mapping
 * every component is a key. */
pz_ynode *pz_ynode_at(const pz_ynode *node, const char *dotted);

/* "file:line:col" of a node into buf (or "--set k=v" for an override, or
 * the file alone for built nodes).  Returns buf. */
const char *pz_ynode_where(const pz_ydoc *doc, const pz_ynode *node,
                           char *buf, size_t size);

/* Strict scalar conversions; PZ_ERR_INPUT with "where: what ..." naming the
 * node when it is not a plain scalar, when the text is not a number (the
 * whole text must be a decimal number for strtod: no hex, no '_', no
 * YAML's .inf/.nan), not finite (1e999), not an integer or out of the long
 * range, or not one of true/false/yes/no/on/off (also Capitalized or UPPER
 * case).  'what' names the item in messages, e.g. "design.R".  Allocate
 * nothing. */
int pz_ynode_real(pz_ctx *c, const pz_ydoc *doc, const pz_ynode *node,
                  const char *what, double *v);
int pz_ynode_int(pz_ctx *c, const pz_ydoc *doc, const pz_ynode *node,
                 const char *what, long *v);
int pz_ynode_bool(pz_ctx *c, const pz_ydoc *doc, const pz_ynode *node,
                  const char *what, int *v);

/* ---- building and emitting ------------------------------------------ */

/* New empty mapping / sequence, or a scalar with the given text (a quoted
 * scalar: a string).  NULL on failure (PZ_ERR_NOMEM recorded). */
pz_ynode *pz_ynode_new_map(pz_ctx *c);
pz_ynode *pz_ynode_new_seq(pz_ctx *c);
pz_ynode *pz_ynode_new_str(pz_ctx *c, const char *s);
/* A plain number scalar: the shortest of %.15g/%.16g/%.17g that reads back
 * exactly.  NULL with PZ_ERR_NUMERIC recorded when v is not finite. */
pz_ynode *pz_ynode_new_real(pz_ctx *c, double v);
pz_ynode *pz_ynode_new_int(pz_ctx *c, long v);
/* A plain (unquoted) scalar with the given text, for YAML words such as
 * .inf, -.inf, null or true that other readers should see as such; written
 * plain when plain style can carry the text (otherwise quoted). */
pz_ynode *pz_ynode_new_plain(pz_ctx *c, const char *s);
/* Deep copy. */
pz_ynode *pz_ynode_dup(pz_ctx *c, const pz_ynode *n);
void pz_ynode_free(pz_ctx *c, pz_ynode *n);

/* Set map[key] = val (taking ownership of val; replaces an existing value,
 * keeping the key's position).  Returns PZ_OK or PZ_ERR_NOMEM (val freed). */
int pz_ymap_set(pz_ctx *c, pz_ynode *map, const char *key, pz_ynode *val);
/* Set at a dotted path, creating intermediate mappings (PZ_ERR_INPUT when
 * an intermediate exists and is not a mapping; val freed on every error). */
int pz_ymap_set_at(pz_ctx *c, pz_ynode *map, const char *dotted,
                   pz_ynode *val);
/* Convenience setters at a dotted path. */
int pz_ymap_set_str(pz_ctx *c, pz_ynode *map, const char *dotted,
                    const char *s);
int pz_ymap_set_real(pz_ctx *c, pz_ynode *map, const char *dotted, double v);
int pz_ymap_set_int(pz_ctx *c, pz_ynode *map, const char *dotted, long v);
int pz_ymap_set_reals(pz_ctx *c, pz_ynode *map, const char *dotted,
                      const double *v, int n);
/* Append to a sequence (taking ownership). */
int pz_yseq_push(pz_ctx *c, pz_ynode *seq, pz_ynode *val);

/* Emit node as a YAML document into a new NUL-terminated string (*out,
 * pz_free it; len may be NULL).  Block style, two-space indents, keys in
 * insertion order, "{}"/"[]" for empty collections, a final newline.
 * PZ_ERR_INPUT when a string is not valid UTF-8 or a key is longer than
 * 1000 bytes (YAML's limit for simple keys), PZ_ERR_NOMEM. */
int pz_yaml_emit(pz_ctx *c, const pz_ynode *node, char **out, size_t *len);
/* Canonical one-line flow form (used for hashing sections): mapping keys
 * sorted bytewise, scalars written as pz_yaml_emit writes them, no
 * newline.  Comments, layout, key order, and the quoting style of strings
 * do not change it; quotes around text that reads as a number, boolean or
 * null do ("10" and 10 differ), and so does the spelling of numbers (10
 * and 10.0 differ).  Same codes as pz_yaml_emit. */
int pz_yaml_canonical(pz_ctx *c, const pz_ynode *node, char **out,
                      size_t *len);

#ifdef __cplusplus
}
#endif
#endif /* PZ_YAML_H */
