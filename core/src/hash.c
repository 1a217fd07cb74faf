/* hash.c: XXH3 64-bit content hashes (libxxhash) for manifests and input
 * records, and the build id of the running program. */
#include "core/hash.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include <xxhash.h>

#ifndef PZ_VERSION
#define PZ_VERSION "0.0.0"
#endif

uint64_t pz_hash_bytes(const void *buf, size_t len)
{
    return (uint64_t)XXH3_64bits(buf, len);
}

void pz_hash_hex(uint64_t h, char hex[PZ_HASH_HEX])
{
    snprintf(hex, PZ_HASH_HEX, "%016llx", (unsigned long long)h);
}

int pz_hash_file(pz_ctx *c, const char *path, uint64_t *h, uint64_t *bytes)
{
    FILE *f;
    XXH3_state_t *s;
    unsigned char buf[1 << 16];
    size_t n;
    uint64_t total = 0;
    int st = PZ_OK;
    f = fopen(path, "rb");
    if (f == NULL)
        return PZ_ERROR(c, PZ_ERR_IO, "%s: cannot open: %s", path,
                        strerror(errno));
    s = XXH3_createState();
    if (s == NULL) {
        fclose(f);
        return PZ_ERROR(c, PZ_ERR_NOMEM, "out of memory hashing %s", path);
    }
    XXH3_64bits_reset(s);
    while ((n = fread(buf, 1, sizeof(buf), f)) > 0) {
        XXH3_64bits_update(s, buf, n);
        total += n;
    }
    if (ferror(f))
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: read error: %s", path,
                      strerror(errno));
    *h = (uint64_t)XXH3_64bits_digest(s);
    if (bytes != NULL) *bytes = total;
    XXH3_freeState(s);
    fclose(f);
    return st;
}

const char *pz_build_id(void)
{
    static char id[PZ_HASH_HEX];
    static int done;
    if (!done) {
        pz_ctx c;
        uint64_t h;
        pz_ctx_init(&c);
        if (pz_hash_file(&c, "/proc/self/exe", &h, NULL) == PZ_OK)
            pz_hash_hex(h, id);
        else
            snprintf(id, sizeof(id), "unknown");
        done = 1;
    }
    return id;
}

const char *pz_version(void) { return PZ_VERSION; }
