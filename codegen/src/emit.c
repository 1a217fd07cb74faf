/* emit.c: writes the generated controller folder <dir>/<prefix>/.
 *
 * Plain emitters (cg_emit_* below: fprintf-style of %.17g doubles, %.9g
 * floats, integers with their real value in a comment) fill the tables and
 * test vectors; the fixed sources come from the templates (codegen/
 * templates, embedded at build time), whose @NAME@ placeholders are
 * replaced by text and nothing else.  The output is deterministic: no
 * timestamps, the tool version and the caller's input hash instead.
 * Test vectors: a closed loop of the host emulation (impl.c) with the
 * plant, a deterministic noise generator, and a stretch where the applied
 * u is half the computed one (to exercise the anti-windup path).
 * Failure modes: PZ_ERR_IO naming the path; PZ_ERR_INPUT for a bad prefix.
 */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "codegen/cg.h"
#include "cg_internal.h"

/* ---- a growing string ------------------------------------------------- */

typedef struct sbuf {
    pz_ctx *c;
    char *p;
    size_t n, cap;
    int err;
} sbuf;

static void sb_init(sbuf *b, pz_ctx *c)
{
    memset(b, 0, sizeof *b);
    b->c = c;
}

static void sb_free(sbuf *b)
{
    pz_free(b->c, b->p);
    b->p = NULL;
    b->n = b->cap = 0;
}

static void sb_add(sbuf *b, const char *s, size_t len)
{
    if (b->err)
        return;
    if (b->n + len + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        char *q;
        while (cap < b->n + len + 1)
            cap *= 2;
        q = pz_realloc(b->c, b->p, cap, 1);
        if (!q) {
            b->err = PZ_ERR_NOMEM;
            return;
        }
        b->p = q;
        b->cap = cap;
    }
    memcpy(b->p + b->n, s, len);
    b->n += len;
    b->p[b->n] = '\0';
}

static void sb_printf(sbuf *b, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void sb_printf(sbuf *b, const char *fmt, ...)
{
    char tmp[1024];
    va_list ap;
    int k;
    va_start(ap, fmt);
    k = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (k < 0) {
        b->err = PZ_ERR_INTERNAL;
        return;
    }
    if ((size_t)k < sizeof tmp) {
        sb_add(b, tmp, (size_t)k);
    } else {
        char *big = pz_malloc(b->c, (size_t)k + 1, 1);
        if (!big) {
            b->err = PZ_ERR_NOMEM;
            return;
        }
        va_start(ap, fmt);
        vsnprintf(big, (size_t)k + 1, fmt, ap);
        va_end(ap);
        sb_add(b, big, (size_t)k);
        pz_free(b->c, big);
    }
}

/* ---- number formats --------------------------------------------------- */

/* A C literal of v: %.17g (double) or %.9g with an f suffix (float), with
 * a decimal point so that it is a floating constant. */
static void fmt_real(char *buf, size_t size, double v, int isfloat)
{
    size_t len;
    if (isfloat)
        snprintf(buf, size, "%.9g", (double)(float)v);
    else
        snprintf(buf, size, "%.17g", v);
    if (!strpbrk(buf, ".eEn"))
        strncat(buf, ".0", size - strlen(buf) - 1);
    len = strlen(buf);
    if (isfloat && len + 1 < size) {
        buf[len] = 'f';
        buf[len + 1] = '\0';
    }
}

/* Emit n doubles as a brace list (one line, or wrapped). */
static void cg_emit_array_f64(sbuf *b, const double *v, int n, int isfloat,
                              const char *indent)
{
    int j;
    char num[64];
    sb_add(b, "{", 1);
    for (j = 0; j < n; j++) {
        fmt_real(num, sizeof num, v[j], isfloat);
        if (j)
            sb_printf(b, j % 2 == 0 ? ",\n%s " : ", ", indent);
        sb_printf(b, "%s", num);
    }
    sb_add(b, "}", 1);
}

/* Emit n integers of a row, then the real values v[j] = q[j] 2^-f in a
 * comment. */
static void cg_emit_array_q(sbuf *b, const int64_t *q, int n, int f,
                            const char *indent)
{
    int j;
    sb_add(b, "{", 1);
    for (j = 0; j < n; j++) {
        if (j)
            sb_printf(b, j % 4 == 0 ? ",\n%s " : ", ", indent);
        sb_printf(b, "%lld", (long long)q[j]);
    }
    sb_printf(b, "}");
    if (n > 2)
        sb_printf(b, "\n%s", indent);
    sb_printf(b, " /* x 2^-%d:", f);
    for (j = 0; j < n && j < 4; j++)
        sb_printf(b, " %.6g", ldexp((double)q[j], -f));
    sb_printf(b, "%s */", n > 4 ? " ..." : "");
}

/* ---- templates -------------------------------------------------------- */

typedef struct kv {
    const char *k[64];
    char *v[64];
    int n;
} kv;

static void kv_free(pz_ctx *c, kv *t)
{
    int i;
    for (i = 0; i < t->n; i++)
        pz_free(c, t->v[i]);
    t->n = 0;
}

static int kv_set(pz_ctx *c, kv *t, const char *key, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 4, 5)))
#endif
    ;
static int kv_set(pz_ctx *c, kv *t, const char *key, const char *fmt, ...)
{
    char tmp[512];
    va_list ap;
    if (t->n >= 64)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "too many template keys");
    va_start(ap, fmt);
    vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    t->k[t->n] = key;
    t->v[t->n] = pz_strdup(c, tmp);
    if (!t->v[t->n])
        return PZ_ERR_NOMEM;
    t->n++;
    return PZ_OK;
}

/* Set key to a long text (taken over: freed with the table). */
static int kv_take(pz_ctx *c, kv *t, const char *key, sbuf *b)
{
    if (b->err)
        return b->err;
    if (t->n >= 64)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "too many template keys");
    t->k[t->n] = key;
    t->v[t->n] = b->p ? b->p : pz_strdup(c, "");
    b->p = NULL;
    b->n = b->cap = 0;
    if (!t->v[t->n])
        return PZ_ERR_NOMEM;
    t->n++;
    return PZ_OK;
}

static const char *tpl_get(const char *name)
{
    const cg_template *t;
    for (t = cg_templates; t->name; t++)
        if (!strcmp(t->name, name))
            return t->text;
    return NULL;
}

/* Replace every @KEY@ (KEY of letters, digits, _) of template name. */
static int tpl_fill(pz_ctx *c, const char *name, const kv *t, sbuf *out)
{
    const char *s = tpl_get(name), *q;
    if (!s)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "template %s is not built in",
                        name);
    while (*s) {
        const char *at = strchr(s, '@');
        size_t len;
        int i, found = 0;
        if (!at) {
            sb_add(out, s, strlen(s));
            break;
        }
        sb_add(out, s, (size_t)(at - s));
        q = at + 1;
        while (isalnum((unsigned char)*q) || *q == '_')
            q++;
        len = (size_t)(q - at - 1);
        if (*q != '@' || len == 0) {
            sb_add(out, "@", 1);
            s = at + 1;
            continue;
        }
        for (i = 0; i < t->n; i++)
            if (strlen(t->k[i]) == len && !strncmp(t->k[i], at + 1, len)) {
                sb_add(out, t->v[i], strlen(t->v[i]));
                found = 1;
                break;
            }
        if (!found)
            return PZ_ERROR(c, PZ_ERR_INTERNAL, "template %s: no value for "
                            "@%.*s@", name, (int)len, at + 1);
        s = q + 1;
    }
    return out->err;
}

static int write_file(pz_ctx *c, const char *dir, const char *name,
                      const sbuf *b)
{
    char *path = pz_asprintf(c, "%s/%s", dir, name);
    FILE *f;
    int st = PZ_OK;
    if (!path)
        return PZ_ERR_NOMEM;
    f = fopen(path, "wb");
    if (!f) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot write: %s", path,
                      strerror(errno));
        goto done;
    }
    if ((b->n && fwrite(b->p, 1, b->n, f) != b->n) || fclose(f) != 0) {
        if (f)
            st = PZ_ERROR(c, PZ_ERR_IO, "%s: write failed", path);
    }
done:
    pz_free(c, path);
    return st;
}

static int fill_write(pz_ctx *c, const char *tpl, const kv *t,
                      const char *dir, const char *name)
{
    sbuf b;
    int st;
    sb_init(&b, c);
    st = tpl_fill(c, tpl, t, &b);
    if (!st)
        st = write_file(c, dir, name, &b);
    sb_free(&b);
    return st;
}

/* ---- test vectors ----------------------------------------------------- */

static uint64_t rng_next(uint64_t *s)
{
    /* xorshift64* (Vigna 2016) */
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return *s * 2685821657736338717ULL;
}

static double rng_gauss(uint64_t *s)
{
    double u1 = ((double)(rng_next(s) >> 11) + 0.5) / 9007199254740992.0;
    double u2 = ((double)(rng_next(s) >> 11) + 0.5) / 9007199254740992.0;
    return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}

/* vy (nvec x ny), vua (nvec x nu), vu (nvec x nu) in signal units (fixed:
 * integers as doubles). */
static int make_vectors(pz_ctx *c, const cg_impl *im, const cg_real *r,
                        const cg_plant *p, const cg_hw *hw, int nvec,
                        double *vy, double *vua, double *vu)
{
    cg_emu *e = NULL;
    int st, np = p ? p->Phi->m : 0, ny = im->ny, nu = im->nu, k, i, j, t;
    int fixed = im->numeric == CG_NUM_FIXED, isf = im->numeric == CG_NUM_FLOAT;
    double *x = NULL, *xn = NULL, yd[64], ud[64], ua[64];
    int64_t yq[64], uq[64], uaq[64];
    double Ku = hw->amp_gain * hw->u_fs, one = fixed ? (double)im->xmax : 1.0;
    uint64_t seed = 0x9e3779b97f4a7c15ULL;
    int ntone = 0;
    double th[16];

    if (ny > 64 || nu > 64)
        return PZ_ERROR(c, PZ_ERR_INPUT, "more than 64 inputs or outputs");
    for (k = 0; k < r->nblk && ntone < 16; k++)
        if (r->bkind[k] == CG_BLK_RESONATOR)
            th[ntone++] = r->theta[k];
    if (!ntone)
        th[ntone++] = 0.05;
    if ((st = cg_emu_new(c, im, &e)))
        return st;
    x = pz_calloc(c, (size_t)np + 1, sizeof(double));
    xn = pz_calloc(c, (size_t)np + 1, sizeof(double));
    if (!x || !xn) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    cg_emu_reset(e);
    for (k = 0; k < nvec; k++) {
        double w = 0.0;
        for (t = 0; t < ntone; t++)
            w += sin(th[t] * (k + 1) + t) / ntone;
        /* y */
        for (j = 0; j < ny; j++) {
            double v = hw->noise_rms * rng_gauss(&seed), yn;
            if (p)
                for (i = 0; i < np; i++)
                    v += PZ_AT(p->C, j, i) * x[i];
            else
                v += 0.3 * hw->y_fs * w;
            yn = v / hw->y_fs;
            if (yn > 1.0)
                yn = 1.0;
            if (yn < -1.0)
                yn = -1.0;
            if (fixed) {
                yq[j] = (int64_t)llround(yn * one);
                vy[(size_t)k * ny + j] = (double)yq[j];
            } else {
                yd[j] = isf ? (double)(float)yn : yn;
                vy[(size_t)k * ny + j] = yd[j];
            }
        }
        /* u, u_app (half of u over a stretch) */
        if (fixed) {
            if ((st = cg_emu_output_q(e, yq, uq)))
                goto done;
            for (j = 0; j < nu; j++) {
                uaq[j] = (k >= nvec / 2 && k < nvec / 2 + nvec / 10) ? uq[j] / 2 : uq[j];
                vu[(size_t)k * nu + j] = (double)uq[j];
                vua[(size_t)k * nu + j] = (double)uaq[j];
                ua[j] = (double)uaq[j] / one;
            }
            if ((st = cg_emu_update_q(e, yq, uaq)))
                goto done;
        } else {
            cg_emu_output(e, yd, ud);
            for (j = 0; j < nu; j++) {
                ua[j] = (k >= nvec / 2 && k < nvec / 2 + nvec / 10) ? 0.5 * ud[j] : ud[j];
                if (isf) {
                    ua[j] = (double)(float)ua[j];
                    vu[(size_t)k * nu + j] = (double)(float)ud[j];
                } else
                    vu[(size_t)k * nu + j] = ud[j];
                vua[(size_t)k * nu + j] = ua[j];
            }
            cg_emu_update(e, yd, ua);
        }
        /* plant */
        if (p) {
            for (i = 0; i < np; i++) {
                double v = 0.0;
                for (j = 0; j < np; j++)
                    v += PZ_AT(p->Phi, i, j) * x[j];
                for (j = 0; j < nu; j++)
                    v += PZ_AT(p->Gamma, i, j) * ua[j] * Ku;
                for (j = 0; j < p->Eps->n; j++)
                    v += PZ_AT(p->Eps, i, j) * 0.5 * hw->w_max * w;
                xn[i] = v;
            }
            memcpy(x, xn, (size_t)np * sizeof(double));
        }
    }
    st = PZ_OK;
done:
    cg_emu_free(c, &e);
    pz_free(c, x);
    pz_free(c, xn);
    return st;
}

/* ---- the folder ------------------------------------------------------- */

static const char *kind_name(int k)
{
    return k == CG_BLK_REAL ? "real pole" : k == CG_BLK_PAIR ? "normal pair"
           : k == CG_BLK_CLUSTER ? "cluster" : "resonator";
}

/* Row i belongs to a resonator block. */
static int im_row_resonator(const cg_impl *im, int i)
{
    int k;
    for (k = 0; k < im->nblk; k++)
        if (i >= im->bstart[k] && i < im->bstart[k + 1])
            return im->bkind[k] == CG_BLK_RESONATOR;
    return 0;
}

/* The resonator coefficient of row i (row 1: +E on x2, row 2: -E on x1). */
static int64_t resonator_E(const cg_impl *im, int i)
{
    const int64_t *q = im->qa + (size_t)i * im->amax;
    return q[0] != 0 ? q[0] : q[1];
}

/* E = hi 2^esplit + lo with 0 <= lo < 2^esplit (floor division, no
 * shifts of negative values). */
static void resonator_split(const cg_impl *im, int i, int64_t *hi, int64_t *lo)
{
    int64_t E = resonator_E(im, i), M = (int64_t)1 << im->esplit;
    *lo = ((E % M) + M) % M;
    *hi = (E - *lo) / M;
}

static int check_prefix(pz_ctx *c, const char *prefix)
{
    const char *q;
    if (!prefix || !*prefix || strlen(prefix) > 40
        || !(islower((unsigned char)prefix[0])))
        return PZ_ERROR(c, PZ_ERR_INPUT, "codegen.prefix = '%s': must be a "
                        "lower-case C identifier of at most 40 characters",
                        prefix ? prefix : "");
    for (q = prefix; *q; q++)
        if (!(islower((unsigned char)*q) || isdigit((unsigned char)*q)
              || *q == '_'))
            return PZ_ERROR(c, PZ_ERR_INPUT, "codegen.prefix = '%s': must be"
                            " a lower-case C identifier", prefix);
    return PZ_OK;
}

/* ---- unrolled fixed-point step ----------------------------------------- */

/* Append "+ (int64_t)TB-><tab>[row][j] * <src>" for the nonzero q[j];
 * returns the number of terms. */
static int emit_terms(sbuf *b, const char *tab, int row, const int64_t *q,
                      int n, const char *const *src, int *first)
{
    int j, k = 0;
    for (j = 0; j < n; j++) {
        if (q[j] == 0)
            continue;
        sb_printf(b, "%s(int64_t)TB->%s[%d][%d] * %s",
                  *first ? "\n            " : "\n            + ", tab, row, j,
                  src[j]);
        *first = 0;
        k++;
    }
    return k;
}

/* "acc" or "acc * 2^sh" (a multiplication, never a shift of a possibly
 * negative value), with "+ " unless first. */
static void emit_aligned(sbuf *b, const char *acc, int sh, int first)
{
    sb_printf(b, "%s%s", first ? "" : "\n              + ", acc);
    if (sh > 0)
        sb_printf(b, " * INT64_C(%lld)", (long long)((int64_t)1 << sh));
}

/* One row's increment into variable dv: the groups, aligned by constant
 * powers of two, one rounding. */
static void emit_row(sbuf *b, const cg_impl *im, int i, const char *dv,
                     const char *x0, const char *x1, int resonator,
                     const char *coeft, int i0, int sz)
{
    const char *sa[CG_MAX_BLOCK], *sg[64];
    char gbuf[64][16], xb[CG_MAX_BLOCK][16];
    int64_t qa[CG_MAX_BLOCK];
    int j, first, na, nb = 0, ng, F = im->F[i], nat;
    int ny = im->ny, nu = im->nu;
    for (j = 0; j < nu && j < 64; j++) {
        snprintf(gbuf[j], sizeof gbuf[j], "du[%d]", j);
        sg[j] = gbuf[j];
    }
    if (resonator) {
        int64_t hi, lo;
        resonator_split(im, i, &hi, &lo);
        qa[0] = hi;
        qa[1] = lo;
        sa[0] = x0;
        sa[1] = x1;
        nat = 2;
    } else {
        for (j = 0; j < sz; j++) {
            qa[j] = im->qa[(size_t)i * im->amax + j];
            snprintf(xb[j], sizeof xb[j], "x[%d]", i0 + j);
            sa[j] = xb[j];
        }
        nat = sz;
    }
    sb_printf(b, "    {   /* row %d: F = %d */\n", i, F);
    first = 1;
    sb_printf(b, "        int64_t aa =");
    na = emit_terms(b, "a", i, qa, nat, sa, &first);
    sb_printf(b, "%s;\n", na ? "" : " 0");
    {
        /* y group: the row of b, or of bs while the internal model is held
         * (one exponent for both) */
        int64_t qy[64];
        for (j = 0; j < ny && j < 64; j++)
            qy[j] = im->qb[(size_t)i * ny + j] | im->qs[(size_t)i * ny + j];
        (void)coeft;
        sb_printf(b, "        int64_t ab =");
        first = 1;
        nb = 0;
        for (j = 0; j < ny && j < 64; j++) {
            if (qy[j] == 0)
                continue;
            sb_printf(b, "%s(int64_t)bt[%d][%d] * y[%d]",
                      first ? "\n            " : "\n            + ", i, j, j);
            first = 0;
            nb++;
        }
        sb_printf(b, "%s;\n", nb ? "" : " 0");
    }
    first = 1;
    sb_printf(b, "        int64_t ag =");
    ng = emit_terms(b, "g", i, im->qg + (size_t)i * nu, nu, sg, &first);
    sb_printf(b, "%s;\n", ng ? "" : " 0");
    sb_printf(b, "        %s = (", dv);
    emit_aligned(b, "aa", F - im->fa[i], 1);
    emit_aligned(b, "ab", F - im->fb[i], 0);
    if (ng)
        emit_aligned(b, "ag", F - im->fg[i], 0);
    else
        sb_printf(b, "\n              + ag");
    sb_printf(b, "\n              + INT64_C(%lld)) >> %d;\n    }\n",
              (long long)((int64_t)1 << (F - 1)), F);
}

static void emit_fixed_bodies(sbuf *ob, sbuf *ub, const cg_impl *im,
                              const char *up, const char *statet,
                              const char *sigt, const char *coeft)
{
    int m, k, j, nz = im->nz, ny = im->ny;
    const char *sx[256], *sy[64];
    char xbuf[256][16], ybuf[64][16];
    for (j = 0; j < nz && j < 256; j++) {
        snprintf(xbuf[j], sizeof xbuf[j], "x[%d]", j);
        sx[j] = xbuf[j];
    }
    for (j = 0; j < ny && j < 64; j++) {
        snprintf(ybuf[j], sizeof ybuf[j], "y[%d]", j);
        sy[j] = ybuf[j];
    }
    for (m = 0; m < im->nu; m++) {
        int first = 1, F = im->Fu[m];
        sb_printf(ob, "    {   /* output %d: Fu = %d */\n        int64_t ac =",
                  m, F);
        if (!emit_terms(ob, "c", m, im->qc + (size_t)m * nz, nz, sx, &first))
            sb_printf(ob, " 0");
        sb_printf(ob, ";\n        int64_t ad =");
        first = 1;
        if (!emit_terms(ob, "d", m, im->qd + (size_t)m * ny, ny, sy, &first))
            sb_printf(ob, " 0");
        sb_printf(ob, ";\n        v = (");
        emit_aligned(ob, "ac", F - im->fc[m], 1);
        emit_aligned(ob, "ad", F - im->fd[m], 0);
        sb_printf(ob, "\n              + INT64_C(%lld)) >> %d;\n"
                  "        v = sat_(v, WIDE, &none, 0u);\n"
                  "        s->ulin[%d] = v;\n"
                  "        u[%d] = (%s)sat_(v, TB->ulim, &s->status,\n"
                  "                          %s_ST_SAT_U | %s_ST_SAT_U_ANY);\n"
                  "    }\n",
                  (long long)((int64_t)1 << (F - 1)), F, m, m, sigt, up, up);
    }
    for (k = 0; k < im->nblk; k++) {
        int i = im->bstart[k], sz = im->bstart[k + 1] - i, r2;
        char a0[48], a1[48], b0[48], dv[16];
        snprintf(a0, sizeof a0, "x[%d]", i);
        snprintf(a1, sizeof a1, "x[%d]", i + 1);
        if (im->bkind[k] != CG_BLK_RESONATOR) {
            sb_printf(ub, "    /* block %d: %s, states %d..%d */\n", k + 1,
                      kind_name(im->bkind[k]), i, i + sz - 1);
            for (r2 = 0; r2 < sz; r2++) {
                snprintf(dv, sizeof dv, "d[%d]", r2);
                emit_row(ub, im, i + r2, dv, NULL, NULL, 0, coeft, i, sz);
            }
            for (r2 = 0; r2 < sz; r2++)
                sb_printf(ub, "    x[%d] = (%s)sat_(x[%d] + d[%d], XMAX, &s->status,"
                          "\n                     %s_ST_SAT_X);\n", i + r2,
                          statet, i + r2, r2, up);
        } else {
            sb_printf(ub, "    /* block %d: resonator (magic circle), states "
                      "%d, %d;\n       row 2 uses the new x1 */\n", k + 1, i,
                      i + 1);
            snprintf(b0, sizeof b0, "((int64_t)x[%d] * INT64_C(%lld))", i + 1,
                     (long long)((int64_t)1 << im->esplit));
            emit_row(ub, im, i, "d[0]", im->esplit ? b0 : a1, a1, 1, coeft, i, 2);
            sb_printf(ub, "    x[%d] = (%s)sat_(x[%d] + d[0], XMAX, &s->status,"
                      "\n                     %s_ST_SAT_X);\n", i, statet, i, up);
            snprintf(b0, sizeof b0, "((int64_t)x[%d] * INT64_C(%lld))", i,
                     (long long)((int64_t)1 << im->esplit));
            emit_row(ub, im, i + 1, "d[1]", im->esplit ? b0 : a0, a0, 1, coeft,
                     i, 2);
            sb_printf(ub, "    x[%d] = (%s)sat_(x[%d] + d[1], XMAX, &s->status,"
                      "\n                     %s_ST_SAT_X);\n", i + 1, statet,
                      i + 1, up);
        }
    }
}

/* ---- unrolled float/double step ---------------------------------------- */

/* A table entry is emitted when it is nonzero in the variant's type. */
static int real_nz(const cg_impl *im, double v)
{
    return im->numeric == CG_NUM_FLOAT ? (float)v != 0.0f : v != 0.0;
}

/* "TB-><tab>[row][j] * <src>" for the nonzero entries (same order as the
 * emulation: states, then y, then du); returns the number of terms. */
static int emit_rterms(sbuf *b, const cg_impl *im, const char *tab, int row,
                       const double *v, const double *v2, int n,
                       const char *srcfmt, int j0, int *first)
{
    int j, k = 0;
    for (j = 0; j < n; j++) {
        if (!real_nz(im, v[j]) && !(v2 && real_nz(im, v2[j])))
            continue;
        sb_printf(b, "%s%s[%d][%d] * ", *first ? "" : "\n            + ",
                  tab, row, j);
        sb_printf(b, srcfmt, j0 + j);
        *first = 0;
        k++;
    }
    return k;
}

/* The sum of row i: the block's states from x0 (n of them, or only the
 * other state of a resonator), y through bt, du. */
static void emit_rrow(sbuf *b, const cg_impl *im, int i, int i0, int n)
{
    int first = 1, ny = im->ny, nu = im->nu;
    emit_rterms(b, im, "TB->a", i, im->a + (size_t)i * im->amax, NULL, n,
                "x[%d]", i0, &first);
    emit_rterms(b, im, "bt", i, im->b + (size_t)i * ny, im->bs + (size_t)i * ny,
                ny, "y[%d]", 0, &first);
    emit_rterms(b, im, "TB->g", i, im->g + (size_t)i * nu, NULL, nu, "du[%d]",
                0, &first);
    if (first)
        sb_printf(b, "0");
}

static void emit_real_bodies(sbuf *ob, sbuf *ub, const cg_impl *im,
                             const char *up, const char *realt)
{
    int m, k, r2, nz = im->nz, ny = im->ny;
    for (m = 0; m < im->nu; m++) {
        int first = 1;
        sb_printf(ob, "    v = ");
        emit_rterms(ob, im, "TB->c", m, im->cm + (size_t)m * nz, NULL, nz,
                    "x[%d]", 0, &first);
        emit_rterms(ob, im, "TB->d", m, im->dm + (size_t)m * ny, NULL, ny,
                    "y[%d]", 0, &first);
        sb_printf(ob, "%s;\n    s->ulin[%d] = v;\n"
                  "    u[%d] = sat_(v, TB->ulim, &s->status,\n"
                  "                %s_ST_SAT_U | %s_ST_SAT_U_ANY);\n",
                  first ? "0" : "", m, m, up, up);
    }
    for (k = 0; k < im->nblk; k++) {
        int i = im->bstart[k], sz = im->bstart[k + 1] - i;
        if (im->bkind[k] == CG_BLK_RESONATOR) {
            sb_printf(ub, "    /* block %d: resonator (magic circle), states "
                      "%d, %d */\n", k + 1, i, i + 1);
            /* row 1: a[i] = [0, e] on the old x2; row 2: a[i + 1] = [-e, 0]
             * on the new x1 */
            sb_printf(ub, "    x[%d] = sat_(x[%d] + (", i, i);
            emit_rrow(ub, im, i, i, 2);
            sb_printf(ub, "),\n                 (%s)1, &s->status, "
                      "%s_ST_SAT_X);\n", realt, up);
            sb_printf(ub, "    x[%d] = sat_(x[%d] + (", i + 1, i + 1);
            emit_rrow(ub, im, i + 1, i, 2);
            sb_printf(ub, "),\n                 (%s)1, &s->status, "
                      "%s_ST_SAT_X);\n", realt, up);
        } else {
            sb_printf(ub, "    /* block %d: %s, states %d..%d */\n", k + 1,
                      kind_name(im->bkind[k]), i, i + sz - 1);
            for (r2 = 0; r2 < sz; r2++) {
                sb_printf(ub, "    d[%d] = ", r2);
                emit_rrow(ub, im, i + r2, i, sz);
                sb_printf(ub, ";\n");
            }
            for (r2 = 0; r2 < sz; r2++)
                sb_printf(ub, "    x[%d] = sat_(x[%d] + d[%d], (%s)1, "
                          "&s->status,\n                 %s_ST_SAT_X);\n",
                          i + r2, i + r2, r2, realt, up);
        }
    }
}

int cg_emit(pz_ctx *c, const cg_impl *im, const cg_real *r,
            const cg_scale *s, const cg_plant *p, const cg_hw *hw,
            const cg_emit_info *info, const char *dir)
{
    kv t;
    sbuf b, doc;
    char *fdir = NULL, up[64], num[64], name[128];
    const char *pre;
    int st, i, j, k, m, nz = im->nz, ny = im->ny, nu = im->nu;
    int fixed = im->numeric == CG_NUM_FIXED, isf = im->numeric == CG_NUM_FLOAT;
    int nvec = info && info->nvec > 0 ? info->nvec : 1000;
    double *vy = NULL, *vua = NULL, *vu = NULL;
    const char *numname = fixed ? "fixed" : isf ? "float" : "double";
    const char *realt = isf ? "float" : "double";
    char sigt[16], coeft[16];

    memset(&t, 0, sizeof t);
    sb_init(&b, c);
    sb_init(&doc, c);
    if (!info || !im || !r || !s || !hw || !dir)
        return PZ_ERROR(c, PZ_ERR_INTERNAL, "missing argument");
    if ((st = check_prefix(c, info->prefix)))
        return st;
    if (im->nblk > 255 || nz > 255)
        return PZ_ERROR(c, PZ_ERR_INPUT, "controller of %d states: at most "
                        "255 are supported", nz);
    pre = info->prefix;
    for (i = 0; pre[i] && i < 63; i++)
        up[i] = (char)toupper((unsigned char)pre[i]);
    up[i] = '\0';
    snprintf(sigt, sizeof sigt, "%s", fixed ? (im->state_bits == 16 ? "int16_t" : "int32_t") : realt);
    snprintf(coeft, sizeof coeft, "%s", im->coef_bits == 16 ? "int16_t" : "int32_t");
    fdir = pz_asprintf(c, "%s/%s", dir, pre);
    if (!fdir)
        return PZ_ERR_NOMEM;
    if (mkdir(fdir, 0777) != 0 && errno != EEXIST) {
        st = PZ_ERROR(c, PZ_ERR_IO, "%s: cannot create: %s", fdir,
                      strerror(errno));
        goto done;
    }

    /* ---- keys ---- */
    st = PZ_OK;
#define SET(...) do { if (!st) st = kv_set(c, &t, __VA_ARGS__); } while (0)
    SET("prefix", "%s", pre);
    SET("PREFIX", "%s", up);
    SET("VERSION", "%s", CG_TOOL_VERSION);
    SET("CASE", "%s", info->casename ? info->casename : "(none)");
    SET("HASH", "%s", info->input_hash ? info->input_hash : "0000000000000000");
    SET("NUMERIC", "%s", numname);
    SET("NUMERIC_UC", "%s", fixed ? "FIXED" : isf ? "FLOAT" : "DOUBLE");
    SET("T", "%.9g", info->T);
    SET("T_US", "%ld", (long)llround(info->T * 1e6));
    SET("NY", "%d", ny);
    SET("NU", "%d", nu);
    SET("NX", "%d", nz);
    SET("NBLK", "%d", im->nblk);
    SET("YFS_MV", "%ld", (long)llround(hw->y_fs * 1e3));
    SET("UFS_MV", "%ld", (long)llround(hw->u_fs * 1e3));
    SET("YFS", "%.6g", hw->y_fs);
    SET("UFS", "%.6g", hw->u_fs);
    SET("UPATCH", "%.6g", hw->u_fs * hw->amp_gain);
    SET("GAIN", "%.6g", hw->amp_gain);
    SET("ALIM", "%.6g", hw->amp_limit);
    SET("ULIM", "%.6g", im->ulim);
    SET("SIG_T", "%s", sigt);
    SET("STATE_T", "%s", sigt);
    SET("WIDE_T", "%s", fixed ? "int64_t" : realt);
    SET("COEF_T", "%s", coeft);
    SET("REAL_T", "%s", realt);
    SET("ONE", "%s", fixed ? (im->state_bits == 16 ? "32767" : "2147483647")
                           : (isf ? "1.0f" : "1.0"));
    SET("QS", "%d", fixed ? im->state_bits - 1 : 0);
    SET("SB", "%d", fixed ? im->state_bits : 0);
    SET("XMAX", "%lld", (long long)im->xmax);
    SET("ESPLIT", "%d", fixed ? im->esplit : 0);
    SET("AMAX", "%d", im->amax);
    SET("ACC_BOUND", "2^%.2f", im->acc_bound > 0 ? log2(im->acc_bound) : 0.0);
    SET("NVEC", "%d", nvec);
    SET("VEC_TOL", "%s", fixed ? "0.0" : isf ? "1e-5" : "1e-9");
    {
        sbuf tn;
        int first = 1;
        sb_init(&tn, c);
        for (k = 0; k < r->nblk; k++)
            if (r->bkind[k] == CG_BLK_RESONATOR) {
                sb_printf(&tn, "%s%.6g Hz", first ? "" : ", ",
                          r->theta[k] / (2.0 * M_PI * info->T));
                first = 0;
            }
        if (first)
            sb_printf(&tn, "(none)");
        if (!st)
            st = kv_take(c, &t, "TONES", &tn);
        sb_free(&tn);
        sb_init(&tn, c);
        for (j = 0; j < ny; j++)
            sb_printf(&tn, "%sy%d: %s", j ? ", " : "", j + 1,
                      info->ynames && info->ynames[j] ? info->ynames[j] : "?");
        if (!st)
            st = kv_take(c, &t, "YNAMES", &tn);
        sb_free(&tn);
        sb_init(&tn, c);
        for (j = 0; j < nu; j++)
            sb_printf(&tn, "%su%d: %s", j ? ", " : "", j + 1,
                      info->unames && info->unames[j] ? info->unames[j] : "?");
        if (!st)
            st = kv_take(c, &t, "UNAMES", &tn);
        sb_free(&tn);
    }
    /* signal and scaling paragraphs (header comment lines) */
    if (fixed) {
        sb_printf(&doc, " *   y[j], u[m]: %s, Q%d fractions of the full scale\n"
                  " *   (%s_ONE = 2^%d - 1; a 16-bit ADC code left-aligned "
                  "is Q%d).\n *   The states are Q%d fractions "
                  "of their power-of-two scales.", sigt,
                  im->state_bits - 1, up, im->state_bits - 1,
                  im->state_bits - 1, im->state_bits - 1);
    } else {
        sb_printf(&doc, " *   y[j], u[m]: %s fractions of the ADC / DAC full "
                  "scale (%s_ONE = 1).\n *   The states are fractions of "
                  "their power-of-two scales (README.md).", realt, up);
    }
    if (!st)
        st = kv_take(c, &t, "SIGNAL_DOC", &doc);
    if (fixed)
        sb_printf(&doc,
                  " *   Coefficients %s with per-row, per-group exponents;\n"
                  " *   int64_t accumulators; every partial sum is bounded by\n"
                  " *   2^%.2f < 2^63 by construction.  One rounding per state\n"
                  " *   update; states and outputs saturate (status bits).\n"
                  " *   Closed-loop L1 bounds of the states (x%g headroom) set\n"
                  " *   the scales.", coeft,
                  log2(im->acc_bound > 0 ? im->acc_bound : 1.0),
                  s->headroom > 0 ? s->headroom : 2.0);
    else
        sb_printf(&doc, " *   States saturate at +-1 (their scale is %s "
                  "the closed-loop L1 bound);\n *   the output at the "
                  "actuator limit; each sets a status bit.",
                  s->headroom > 2.0 ? "four times" : "twice");
    if (!st)
        st = kv_take(c, &t, "SCALING_DOC", &doc);
    for (k = 0; k < r->nblk; k++) {
        int i0 = r->bstart[k];
        double bd = 0.0;
        for (i = i0; i < r->bstart[k + 1]; i++)
            bd = fmax(bd, s->bound[i]);
        if (r->bstart[k + 1] - i0 >= 2)
            sb_printf(&doc, "%s *   x[%d..%d]: ", k ? "\n" : "", i0,
                      r->bstart[k + 1] - 1);
        else
            sb_printf(&doc, "%s *   x[%d]: ", k ? "\n" : "", i0);
        sb_printf(&doc, "%s, scale 2^%d, bound %.4g", kind_name(r->bkind[k]),
                  (int)lround(log2(s->S[i0])), bd);
        if (r->bkind[k] == CG_BLK_RESONATOR)
            sb_printf(&doc, ", %.6g Hz", r->theta[k] / (2.0 * M_PI * info->T));
        else if (r->bunstable[k])
            sb_printf(&doc, ", unstable");
    }
    for (j = 0; j < ny; j++)
        sb_printf(&doc, "\n *   y[%d]: bound %.4g V (ADC full scale %.4g V)", j,
                  s->ybound[j], hw->y_fs);
    for (m = 0; m < nu; m++)
        sb_printf(&doc, "\n *   u[%d]: bound %.4g V at the patch (limit %.4g V)",
                  m, s->ubound[m], hw->amp_limit);
    if (!st)
        st = kv_take(c, &t, "BLOCK_DOC", &doc);
    /* README parts */
    if (fixed)
        sb_printf(&doc, "y and u are `%s` Q%d fractions of full scale: y = "
                  "round(V_adc / %.6g * %s_ONE), V_dac = u / %s_ONE * %.6g.",
                  sigt, im->state_bits - 1, hw->y_fs, up, up, hw->u_fs);
    else
        sb_printf(&doc, "y and u are `%s` fractions of full scale: y = V_adc "
                  "/ %.6g, V_dac = u * %.6g.", realt, hw->y_fs, hw->u_fs);
    if (!st)
        st = kv_take(c, &t, "SIGNALS", &doc);
    sb_printf(&doc, "Real block-diagonal (modal) form, delta form per block"
              " (x += (A_blk - I) x + ...), internal-model blocks as "
              "magic-circle resonators (x1 += e x2; x2 -= e x1_new, e = 2 "
              "sin(theta/2): poles exactly on the unit circle for any "
              "quantized e).\n");
    if (p)
        sb_printf(&doc, "Closed-loop spectral radius with the plant %.9f "
                  "(quantized %.9f).\n", im->rho_d, im->rho_q);
    sb_printf(&doc, "\n| block | kind | states | scale S | L1 bound |"
              " note |\n|---|---|---|---|---|---|\n");
    for (k = 0; k < r->nblk; k++) {
        int i0 = r->bstart[k];
        double bd = 0.0;
        for (i = i0; i < r->bstart[k + 1]; i++)
            bd = fmax(bd, s->bound[i]);
        sb_printf(&doc, "| %d | %s | %d..%d | 2^%d | %.4g | ", k + 1,
                  kind_name(r->bkind[k]), i0, r->bstart[k + 1] - 1,
                  (int)lround(log2(s->S[i0])), bd);
        if (r->bkind[k] == CG_BLK_RESONATOR)
            sb_printf(&doc, "%.9g Hz, quantized %.9g Hz |\n",
                      r->theta[k] / (2 * M_PI * info->T),
                      im->theta_q[k] / (2 * M_PI * info->T));
        else if (r->bkind[k] == CG_BLK_PAIR)
            sb_printf(&doc, "|z| = %.9f, %.6g Hz%s |\n",
                      hypot(PZ_AT(r->A, i0, i0), PZ_AT(r->A, i0, i0 + 1)),
                      atan2(PZ_AT(r->A, i0, i0 + 1), PZ_AT(r->A, i0, i0))
                          / (2 * M_PI * info->T),
                      r->bunstable[k] ? ", unstable" : "");
        else
            sb_printf(&doc, "z = %.9f%s |\n", PZ_AT(r->A, i0, i0),
                      r->bunstable[k] ? ", unstable" : "");
    }
    if (fixed)
        sb_printf(&doc, "\nFixed point: coefficients `%s`, states `%s`, "
                  "int64_t accumulators; row i: d = (ka (a.x) + kb (b.y) + "
                  "kg (g.du) + 2^(F-1)) >> F, x = sat(x + d); every partial "
                  "sum below 2^%.2f. Rounding noise at the sensors: ",
                  coeft, sigt, log2(im->acc_bound > 0 ? im->acc_bound : 1));
    for (j = 0; fixed && j < ny; j++)
        sb_printf(&doc, "%s%.3g V RMS", j ? ", " : "", im->ynoise[j]);
    if (fixed)
        sb_printf(&doc, " (ADC noise %.3g V RMS).\n", hw->noise_rms);
    if (!st)
        st = kv_take(c, &t, "REALIZATION", &doc);
    SET("VECSRC", "%s", p ? "a closed loop with the plant model"
                           : "open-loop inputs (no plant given)");
    if (!st) {
        sbuf ob, ub;
        sb_init(&ob, c);
        sb_init(&ub, c);
        if (fixed)
            emit_fixed_bodies(&ob, &ub, im, up, sigt, sigt, coeft);
        else
            emit_real_bodies(&ob, &ub, im, up, realt);
        st = kv_take(c, &t, "OUTPUT_BODY", &ob);
        if (!st)
            st = kv_take(c, &t, "UPDATE_BODY", &ub);
        sb_free(&ob);
        sb_free(&ub);
    }
    SET("VECCHECK", "%s", fixed ? "bit-exact." : isf
        ? "within 1e-5 of the RMS of u (double reference)."
        : "within 1e-9 of the RMS of u.");
#undef SET
    if (st)
        goto done;

    /* ---- fixed sources from templates ---- */
    snprintf(name, sizeof name, "%s.h", pre);
    if ((st = fill_write(c, "ctrl.h.in", &t, fdir, name)))
        goto done;
    snprintf(name, sizeof name, "%s.c", pre);
    if ((st = fill_write(c, fixed ? "ctrl_fixed.c.in" : "ctrl_real.c.in", &t,
                         fdir, name)))
        goto done;
    snprintf(name, sizeof name, "%s_internal.h", pre);
    if ((st = fill_write(c, fixed ? "ctrl_fixed_internal.h.in"
                                  : "ctrl_real_internal.h.in", &t, fdir, name)))
        goto done;
    snprintf(name, sizeof name, "%s_vectors.h", pre);
    if ((st = fill_write(c, "vectors.h.in", &t, fdir, name))
        || (st = fill_write(c, "main.c.in", &t, fdir, "main.c"))
        || (st = fill_write(c, "CMakeLists.txt.in", &t, fdir, "CMakeLists.txt"))
        || (st = fill_write(c, "Makefile.in", &t, fdir, "Makefile"))
        || (st = fill_write(c, "README.md.in", &t, fdir, "README.md")))
        goto done;

    /* ---- tables ---- */
    sb_printf(&b, "/* %s_data.c: the tables of \"%s\"\n * (generated by "
              "piezoshell %s, inputs hash %s;\n * do not edit). */\n"
              "#include <stdint.h>\n\n#include \"%s_internal.h\"\n\n"
              "const struct %s_tables %s_tables = {\n", pre, pre,
              CG_TOOL_VERSION, info->input_hash ? info->input_hash : "-", pre,
              pre, pre);
    sb_printf(&b, "    /* bkind: 0 real pole, 1 normal pair, 2 resonator */\n    {");
    for (k = 0; k < im->nblk; k++)
        sb_printf(&b, "%d%s", im->bkind[k], k + 1 < im->nblk ? ", " : "},\n");
    sb_printf(&b, "    /* bstart */\n    {");
    for (k = 0; k < im->nblk; k++)
        sb_printf(&b, "%d%s", im->bstart[k], k + 1 < im->nblk ? ", " : "},\n");
#define QROW(arr, qarr, fexp, row, len) do { \
        if (fixed) \
            cg_emit_array_q(&b, im->qarr + (size_t)(row) * (len), (len), \
                            im->fexp[row], "       "); \
        else \
            cg_emit_array_f64(&b, im->arr + (size_t)(row) * (len), (len), isf, \
                              "       "); \
    } while (0)
    sb_printf(&b, "    /* a: delta-form coefficients on the block's states */\n    {\n");
    for (i = 0; i < nz; i++) {
        sb_printf(&b, "     ");
        if (fixed && im_row_resonator(im, i)) {
            int64_t hi, lo;
            resonator_split(im, i, &hi, &lo);
            sb_printf(&b, "{%lld, %lld", (long long)hi, (long long)lo);
            for (j = 2; j < im->amax; j++)
                sb_printf(&b, ", 0");
            sb_printf(&b, "} /* e = %lld 2^-%d = %.10g */",
                      (long long)resonator_E(im, i), im->fa[i],
                      ldexp((double)resonator_E(im, i), -im->fa[i]));
        } else
            QROW(a, qa, fa, i, im->amax);
        sb_printf(&b, "%s\n", i + 1 < nz ? "," : "");
    }
    sb_printf(&b, "    },\n    /* b: y coefficients */\n    {\n");
    for (i = 0; i < nz; i++) {
        sb_printf(&b, "     ");
        QROW(b, qb, fb, i, ny);
        sb_printf(&b, "%s\n", i + 1 < nz ? "," : "");
    }
    sb_printf(&b, "    },\n    /* bs: y coefficients while the internal model is held */\n    {\n");
    for (i = 0; i < nz; i++) {
        sb_printf(&b, "     ");
        QROW(bs, qs, fs, i, ny);
        sb_printf(&b, "%s\n", i + 1 < nz ? "," : "");
    }
    sb_printf(&b, "    },\n    /* g: anti-windup coefficients (u_app - u) */\n    {\n");
    for (i = 0; i < nz; i++) {
        sb_printf(&b, "     ");
        QROW(g, qg, fg, i, nu);
        sb_printf(&b, "%s\n", i + 1 < nz ? "," : "");
    }
    sb_printf(&b, "    },\n    /* c: output coefficients */\n    {\n");
    for (m = 0; m < nu; m++) {
        sb_printf(&b, "     ");
        QROW(cm, qc, fc, m, nz);
        sb_printf(&b, "%s\n", m + 1 < nu ? "," : "");
    }
    sb_printf(&b, "    },\n    /* d: direct feedthrough */\n    {\n");
    for (m = 0; m < nu; m++) {
        sb_printf(&b, "     ");
        QROW(dm, qd, fd, m, ny);
        sb_printf(&b, "%s\n", m + 1 < nu ? "," : "");
    }
#undef QROW
    sb_printf(&b, "    },\n");
    if (fixed) {
        sb_printf(&b, "    /* ulim: %.9g of full scale */\n    INT64_C(%lld)\n",
                  im->ulim, (long long)im->ulimq);
    } else {
        fmt_real(num, sizeof num, im->ulim, isf);
        sb_printf(&b, "    /* ulim: output clamp, fraction of full scale */\n    %s\n", num);
    }
    sb_printf(&b, "};\n");
    snprintf(name, sizeof name, "%s_data.c", pre);
    if ((st = b.err) || (st = write_file(c, fdir, name, &b)))
        goto done;
    sb_free(&b);
    sb_init(&b, c);

    /* ---- vectors ---- */
    vy = pz_calloc(c, (size_t)nvec * ny, sizeof(double));
    vua = pz_calloc(c, (size_t)nvec * nu, sizeof(double));
    vu = pz_calloc(c, (size_t)nvec * nu, sizeof(double));
    if (!vy || !vua || !vu) {
        st = PZ_ERR_NOMEM;
        goto done;
    }
    if ((st = make_vectors(c, im, r, p, hw, nvec, vy, vua, vu)))
        goto done;
    sb_printf(&b, "/* %s_vectors.c: test vectors of \"%s\"\n * (generated by "
              "piezoshell %s; do not edit). */\n#include \"%s_vectors.h\"\n",
              pre, pre, CG_TOOL_VERSION, pre);
    {
        const char *vn[3] = {"y", "uapp", "u"};
        const double *va[3];
        int wid[3];
        int a;
        va[0] = vy;
        va[1] = vua;
        va[2] = vu;
        wid[0] = ny;
        wid[1] = nu;
        wid[2] = nu;
        for (a = 0; a < 3; a++) {
            sb_printf(&b, "\nconst %s_sig %s_vec_%s[%s_NVEC][%s_%s] = {\n",
                      pre, pre, vn[a], up, up, a == 0 ? "NY" : "NU");
            for (k = 0; k < nvec; k++) {
                sb_printf(&b, "    {");
                for (j = 0; j < wid[a]; j++) {
                    double v = va[a][(size_t)k * wid[a] + j];
                    if (fixed) {
                        sb_printf(&b, "%lld", (long long)v);
                    } else {
                        fmt_real(num, sizeof num, v, isf);
                        sb_printf(&b, "%s", num);
                    }
                    sb_printf(&b, "%s", j + 1 < wid[a] ? ", " : "");
                }
                sb_printf(&b, "}%s\n", k + 1 < nvec ? "," : "");
            }
            sb_printf(&b, "};\n");
        }
    }
    snprintf(name, sizeof name, "%s_vectors.c", pre);
    if ((st = b.err) || (st = write_file(c, fdir, name, &b)))
        goto done;
    sb_free(&b);
    sb_init(&b, c);

    /* ---- model.txt: the tables and vectors for independent models ---- */
    sb_printf(&b, "piezoshell-codegen-model 1\nnumeric %s\ncoef_bits %d\n"
              "state_bits %d\nesplit %d\namax %d\nnx %d\nny %d\nnu %d\n"
              "nblk %d\n", numname, im->coef_bits, im->state_bits,
              fixed ? im->esplit : 0, im->amax, nz, ny, nu, im->nblk);
    for (k = 0; k < im->nblk; k++)
        sb_printf(&b, "block %d %d\n", im->bkind[k], im->bstart[k]);
    for (i = 0; i < nz; i++) {
        if (fixed) {
            sb_printf(&b, "row %d %d %d %d", im->F[i], im->F[i] - im->fa[i],
                      im->F[i] - im->fb[i], im->F[i] - im->fg[i]);
            if (im_row_resonator(im, i)) {
                int64_t hi, lo;
                resonator_split(im, i, &hi, &lo);
                sb_printf(&b, " %lld %lld", (long long)hi, (long long)lo);
                for (j = 2; j < im->amax; j++)
                    sb_printf(&b, " 0");
            } else
                for (j = 0; j < im->amax; j++)
                    sb_printf(&b, " %lld", (long long)im->qa[(size_t)i * im->amax + j]);
            for (j = 0; j < ny; j++)
                sb_printf(&b, " %lld", (long long)im->qb[(size_t)i * ny + j]);
            for (j = 0; j < nu; j++)
                sb_printf(&b, " %lld", (long long)im->qg[(size_t)i * nu + j]);
            sb_printf(&b, " %d", im->F[i] - im->fs[i]);
            for (j = 0; j < ny; j++)
                sb_printf(&b, " %lld", (long long)im->qs[(size_t)i * ny + j]);
        } else {
            sb_printf(&b, "row 0 0 0 0");
            for (j = 0; j < im->amax; j++)
                sb_printf(&b, " %.17g", im->a[(size_t)i * im->amax + j]);
            for (j = 0; j < ny; j++)
                sb_printf(&b, " %.17g", im->b[(size_t)i * ny + j]);
            for (j = 0; j < nu; j++)
                sb_printf(&b, " %.17g", im->g[(size_t)i * nu + j]);
            sb_printf(&b, " 0");
            for (j = 0; j < ny; j++)
                sb_printf(&b, " %.17g", im->bs[(size_t)i * ny + j]);
        }
        sb_printf(&b, "\n");
    }
    for (m = 0; m < nu; m++) {
        if (fixed) {
            sb_printf(&b, "out %d %d %d", im->Fu[m], im->Fu[m] - im->fc[m],
                      im->Fu[m] - im->fd[m]);
            for (j = 0; j < nz; j++)
                sb_printf(&b, " %lld", (long long)im->qc[(size_t)m * nz + j]);
            for (j = 0; j < ny; j++)
                sb_printf(&b, " %lld", (long long)im->qd[(size_t)m * ny + j]);
        } else {
            sb_printf(&b, "out 0 0 0");
            for (j = 0; j < nz; j++)
                sb_printf(&b, " %.17g", im->cm[(size_t)m * nz + j]);
            for (j = 0; j < ny; j++)
                sb_printf(&b, " %.17g", im->dm[(size_t)m * ny + j]);
        }
        sb_printf(&b, "\n");
    }
    if (fixed)
        sb_printf(&b, "xmax %lld\nulim %lld\nwide %lld\n", (long long)im->xmax,
                  (long long)im->ulimq, (long long)((int64_t)1 << im->state_bits));
    else
        sb_printf(&b, "xmax 1\nulim %.17g\nwide 2\n", im->ulim);
    sb_printf(&b, "nvec %d\n", nvec);
    for (k = 0; k < nvec; k++) {
        sb_printf(&b, "vec");
        for (j = 0; j < ny; j++)
            sb_printf(&b, " %.17g", vy[(size_t)k * ny + j]);
        for (j = 0; j < nu; j++)
            sb_printf(&b, " %.17g", vua[(size_t)k * nu + j]);
        for (j = 0; j < nu; j++)
            sb_printf(&b, " %.17g", vu[(size_t)k * nu + j]);
        sb_printf(&b, "\n");
    }
    snprintf(name, sizeof name, "%s_model.txt", pre);
    if ((st = b.err) || (st = write_file(c, fdir, name, &b)))
        goto done;
    st = PZ_OK;
done:
    kv_free(c, &t);
    sb_free(&b);
    sb_free(&doc);
    pz_free(c, vy);
    pz_free(c, vua);
    pz_free(c, vu);
    pz_free(c, fdir);
    return st;
}
