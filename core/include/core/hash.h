/* hash.h: content hashes for manifests and input records (XXH3, 64 bit,
 * from libxxhash), written as 16 lower-case hex digits. */
#ifndef PZ_HASH_H
#define PZ_HASH_H

#include <stddef.h>
#include <stdint.h>

#include "core/ctx.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { PZ_HASH_HEX = 17 };   /* 16 hex digits and the NUL */

uint64_t pz_hash_bytes(const void *buf, size_t len);
void pz_hash_hex(uint64_t h, char hex[PZ_HASH_HEX]);
/* Hash of a file's bytes (streamed).  PZ_ERR_IO with the path on failure;
 * *bytes (may be NULL) gets the file size. */
int pz_hash_file(pz_ctx *c, const char *path, uint64_t *h, uint64_t *bytes);
/* Hash identifying this build of the program: of the executable's bytes
 * (/proc/self/exe), computed once. */
const char *pz_build_id(void);
/* Version string of piezoshell ("0.1.0"). */
const char *pz_version(void);

#ifdef __cplusplus
}
#endif
#endif /* PZ_HASH_H */
