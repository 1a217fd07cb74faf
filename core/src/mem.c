/* mem.c: the memory budget of a run (see mem.h). */
#include "core/mem.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

int pz_mem_parse_size(const char *s, uint64_t *bytes)
{
    uint64_t v = 0, mul = 1;
    const char *p = s;
    if (s == NULL || !isdigit((unsigned char)*p)) return -1;
    for (; isdigit((unsigned char)*p); p++) {
        unsigned d = (unsigned)(*p - '0');
        if (v > (UINT64_MAX - d) / 10) return -1;
        v = 10 * v + d;
    }
    switch (*p) {
    case 'k': case 'K': mul = 1ull << 10; p++; break;
    case 'm': case 'M': mul = 1ull << 20; p++; break;
    case 'g': case 'G': mul = 1ull << 30; p++; break;
    case 't': case 'T': mul = 1ull << 40; p++; break;
    default: break;
    }
    if (mul > 1 && *p == 'i') p++;
    if (*p == 'B' || *p == 'b') p++;
    if (*p != '\0') return -1;
    if (v > UINT64_MAX / mul) return -1;
    *bytes = v * mul;
    return 0;
}

const char *pz_mem_format(uint64_t bytes, char *buf, size_t size)
{
    static const char *unit[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
    double v = (double)bytes;
    int u = 0;
    while (v >= 1024.0 && u < 6) {
        v /= 1024.0;
        u++;
    }
    if (u == 0) snprintf(buf, size, "%llu B", (unsigned long long)bytes);
    else snprintf(buf, size, "%.3g %s", v, unit[u]);
    return buf;
}

/* The first number after "key" in a file of "key value" lines (kB when
 * the line says so); -1 when the file or the key is missing. */
static int mem_read_key(const char *path, const char *key, uint64_t *v)
{
    char line[256];
    size_t kl = strlen(key);
    int found = -1;
    FILE *f = fopen(path, "r");
    if (f == NULL) return -1;
    while (fgets(line, sizeof line, f) != NULL) {
        unsigned long long x;
        if (strncmp(line, key, kl) != 0) continue;
        if (sscanf(line + kl, " %llu", &x) == 1) {
            *v = (uint64_t)x;
            if (strstr(line + kl, "kB") != NULL) *v *= 1024u;
            found = 0;
        }
        break;
    }
    fclose(f);
    return found;
}

/* A file holding one number ("max" means unlimited: -1). */
static int mem_read_num(const char *path, uint64_t *v)
{
    char buf[64];
    size_t n;
    unsigned long long x;
    FILE *f = fopen(path, "r");
    if (f == NULL) return -1;
    n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    if (sscanf(buf, "%llu", &x) != 1) return -1;
    *v = (uint64_t)x;
    return 0;
}

static void mem_take(pz_mem_budget *b, uint64_t avail, const char *src)
{
    if (avail < b->avail) {
        b->avail = avail;
        snprintf(b->source, sizeof b->source, "%s", src);
    }
}

/* The cgroup of this process: v2 ("0::/path") or v1 ("N:memory:/path"). */
static void mem_cgroup(pz_mem_budget *b)
{
    char line[512], path[700];
    FILE *f = fopen("/proc/self/cgroup", "r");
    if (f == NULL) return;
    while (fgets(line, sizeof line, f) != NULL) {
        char *cg, *nl;
        uint64_t max, cur;
        int v2 = strncmp(line, "0::", 3) == 0;
        if (v2) cg = line + 3;
        else if ((cg = strstr(line, ":memory:")) != NULL) cg += 8;
        else continue;
        nl = strchr(cg, '\n');
        if (nl != NULL) *nl = '\0';
        if (strcmp(cg, "/") == 0) cg = "";
        if (v2) {
            snprintf(path, sizeof path, "/sys/fs/cgroup%s/memory.max", cg);
            if (mem_read_num(path, &max) != 0) continue;   /* "max" */
            snprintf(path, sizeof path, "/sys/fs/cgroup%s/memory.current",
                     cg);
            if (mem_read_num(path, &cur) != 0) cur = 0;
            mem_take(b, max > cur ? max - cur : 0,
                     "the cgroup's memory.max less memory.current");
        } else {
            snprintf(path, sizeof path,
                     "/sys/fs/cgroup/memory%s/memory.limit_in_bytes", cg);
            if (mem_read_num(path, &max) != 0) continue;
            if (max >= (1ull << 62)) continue;             /* unlimited */
            snprintf(path, sizeof path,
                     "/sys/fs/cgroup/memory%s/memory.usage_in_bytes", cg);
            if (mem_read_num(path, &cur) != 0) cur = 0;
            mem_take(b, max > cur ? max - cur : 0,
                     "the cgroup's memory.limit_in_bytes less its usage");
        }
    }
    fclose(f);
}

int pz_mem_budget_get(pz_ctx *c, pz_mem_budget *b)
{
    const char *env = getenv("PIEZOSHELL_MEM_LIMIT");
    uint64_t v, live = c->live_bytes;
    struct rlimit rl;

    b->avail = UINT64_MAX;
    snprintf(b->source, sizeof b->source, "no limit found");
    if (c->mem_limit > 0)
        mem_take(b, c->mem_limit > live ? c->mem_limit - live : 0,
                 "the limit set by the caller (ctx.mem_limit)");
    if (env != NULL && *env != '\0') {
        char src[96];
        if (pz_mem_parse_size(env, &v) != 0 || v == 0)
            return PZ_ERROR(c, PZ_ERR_INPUT, "environment variable "
                            "PIEZOSHELL_MEM_LIMIT='%.40s' is not a size "
                            "(bytes, or with a suffix k, M, G, T)", env);
        snprintf(src, sizeof src, "PIEZOSHELL_MEM_LIMIT=%.40s", env);
        mem_take(b, v > live ? v - live : 0, src);
    }
    if (mem_read_key("/proc/meminfo", "MemAvailable:", &v) == 0)
        mem_take(b, v, "MemAvailable in /proc/meminfo");
    mem_cgroup(b);
    if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
        uint64_t used = 0;
        long page = sysconf(_SC_PAGESIZE);
        if (mem_read_num("/proc/self/statm", &used) == 0 && page > 0)
            used *= (uint64_t)page;
        v = (uint64_t)rl.rlim_cur;
        mem_take(b, v > used ? v - used : 0,
                 "RLIMIT_AS (ulimit -v) less the address space in use");
    }
    return PZ_OK;
}

int pz_mem_require_at(pz_ctx *c, const char *func, const char *file,
                      int line, uint64_t need, const char *what,
                      const char *hint)
{
    pz_mem_budget b;
    char s1[32], s2[32];
    int st = pz_mem_budget_get(c, &b);
    if (st != PZ_OK) return st;
    if (need > b.avail)
        return pz_error_at(c, PZ_ERR_INPUT, func, file, line,
                           "%s needs about %s, more than the "
                        "%s available (%s)%s%s", what,
                        pz_mem_format(need, s1, sizeof s1),
                        pz_mem_format(b.avail, s2, sizeof s2), b.source,
                        hint != NULL && *hint ? "; " : "",
                        hint != NULL ? hint : "");
    if (need > SIZE_MAX - c->mem_approved) c->mem_approved = SIZE_MAX;
    else c->mem_approved += (size_t)need;
    return PZ_OK;
}
