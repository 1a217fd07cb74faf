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
 * quoted only when needed, doubles as %.17g: the same tree always gives the
 * same bytes.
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
    int quoted;         /* scalar was quoted in the source ('...' or "...") */
    int line, col;      /* 1-based position in the source; 0 if built or
                           set from the command line                       */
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

/* Load a file.  An empty file gives an empty mapping. */
int pz_yaml_load_file(pz_ctx *c, const char *path, pz_ydoc **doc);
/* Parse a buffer; name is used in messages. */
int pz_yaml_load_string(pz_ctx *c, const char *name, const char *buf,
                        size_t len, pz_ydoc **doc);
void pz_ydoc_free(pz_ctx *c, pz_ydoc **doc);

/* Child of a mapping by key, or NULL (also when node is not a mapping). */
pz_ynode *pz_ymap_get(const pz_ynode *map, const char *key);
/* Node at a dotted path "a.b.c" below node (mappings only), or NULL. */
pz_ynode *pz_ynode_at(const pz_ynode *node, const char *dotted);

/* "file:line:col" of a node into buf (or "--set k=v" for an override, or
 * the file alone for built nodes).  Returns buf. */
const char *pz_ynode_where(const pz_ydoc *doc, const pz_ynode *node,
                           char *buf, size_t size);

/* Strict scalar conversions; PZ_ERR_INPUT with "where: what" naming the
 * node when the text is not a number, not finite, out of the int range, or
 * not one of true/false/yes/no/on/off.  'what' names the item in messages,
 * e.g. "design.R". */
int pz_ynode_real(pz_ctx *c, const pz_ydoc *doc, const pz_ynode *node,
                  const char *what, double *v);
int pz_ynode_int(pz_ctx *c, const pz_ydoc *doc, const pz_ynode *node,
                 const char *what, long *v);
int pz_ynode_bool(pz_ctx *c, const pz_ydoc *doc, const pz_ynode *node,
                  const char *what, int *v);

/* ---- building and emitting ------------------------------------------ */

/* New empty mapping / sequence, or a scalar with the given text. */
pz_ynode *pz_ynode_new_map(pz_ctx *c);
pz_ynode *pz_ynode_new_seq(pz_ctx *c);
pz_ynode *pz_ynode_new_str(pz_ctx *c, const char *s);
pz_ynode *pz_ynode_new_real(pz_ctx *c, double v);   /* %.17g */
pz_ynode *pz_ynode_new_int(pz_ctx *c, long v);
/* Deep copy. */
pz_ynode *pz_ynode_dup(pz_ctx *c, const pz_ynode *n);
void pz_ynode_free(pz_ctx *c, pz_ynode *n);

/* Set map[key] = val (taking ownership of val; replaces an existing value,
 * keeping the key's position).  Returns PZ_OK or PZ_ERR_NOMEM (val freed). */
int pz_ymap_set(pz_ctx *c, pz_ynode *map, const char *key, pz_ynode *val);
/* Set at a dotted path, creating intermediate mappings. */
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

/* Emit node as a YAML document into a new NUL-terminated string. */
int pz_yaml_emit(pz_ctx *c, const pz_ynode *node, char **out, size_t *len);
/* Canonical one-line flow form (used for hashing sections: comments,
 * layout and quoting style do not change it). */
int pz_yaml_canonical(pz_ctx *c, const pz_ynode *node, char **out,
                      size_t *len);

#ifdef __cplusplus
}
#endif
#endif /* PZ_YAML_H */
