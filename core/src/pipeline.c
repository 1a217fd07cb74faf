/* pipeline.c: the stage driver -- input record, freshness, atomic commit
 * (see core/pipeline.h). */
#include "core/pipeline.h"
#include "core/mem.h"

#include <string.h>

int pz_stage_record(pz_ctx *c, const pz_stage_def *def, const pz_case *cs,
                    const char *outdir, pz_record **recp)
{
    pz_record *rec = NULL;
    const char *const *s;
    int st = pz_record_new(c, &rec);
    *recp = NULL;
    for (s = def->sections; st == PZ_OK && s != NULL && *s != NULL; s++)
        st = pz_record_section(c, rec, cs, *s);
    if (st == PZ_OK) st = pz_record_overrides(c, rec, cs, def->sections);
    for (s = def->upstream; st == PZ_OK && s != NULL && *s != NULL; s++)
        st = pz_record_upstream(c, rec, outdir, *s);
    if (st == PZ_OK && def->record != NULL)
        st = def->record(c, cs, outdir, rec);
    if (st != PZ_OK) {
        pz_record_free(c, &rec);
        return st;
    }
    *recp = rec;
    return PZ_OK;
}

int pz_stage_execute(pz_ctx *c, const pz_stage_def *def, const pz_case *cs,
                     const char *outdir, int force, int *ran)
{
    pz_record *rec = NULL;
    pz_stage_writer *w = NULL;
    int st, state = PZ_STAGE_MISSING;
    char why[512];
    if (ran) *ran = 0;
    if (!def->writes_folder) {
        st = def->run(c, cs, outdir, NULL);
        if (ran) *ran = 1;
        return st;
    }
    st = pz_stage_record(c, def, cs, outdir, &rec);
    if (st != PZ_OK) return st;
    if (!force) {
        st = pz_stage_freshness(c, outdir, def->name, rec, &state, why,
                                sizeof(why));
        if (st == PZ_OK && state == PZ_STAGE_FRESH) {
            /* a run killed while rewriting a fresh folder leaves its
             * <stage>.tmp/ behind: remove it */
            char *tmp = pz_asprintf(c, "%s/%s.tmp", outdir, def->name);
            st = tmp ? pz_rmtree(c, tmp) : PZ_ERR_NOMEM;
            pz_free(c, tmp);
            if (st == PZ_OK) pz_log(c, 1, "%s: up to date", def->name);
            pz_record_free(c, &rec);
            return st;
        }
        if (st == PZ_OK)
            pz_log(c, 1, "%s: running (%s)", def->name, why);
    } else {
        pz_log(c, 1, "%s: running (forced)", def->name);
    }
    if (st == PZ_OK) st = pz_stage_begin(c, outdir, def->name, &w);
    if (st == PZ_OK) {
        size_t live0 = c->live_bytes, peak0 = c->peak_bytes;
        size_t appr0 = c->mem_approved;
        char s1[32], s2[32];
        c->peak_bytes = live0;
        st = def->run(c, cs, outdir, w);
        /* how good the estimates of core/mem.h are: -v shows both */
        pz_log(c, 2, "%s: peak memory %s through the context, estimates "
               "checked against the budget %s", def->name,
               pz_mem_format(c->peak_bytes - live0, s1, sizeof s1),
               pz_mem_format(c->mem_approved - appr0, s2, sizeof s2));
        if (peak0 > c->peak_bytes) c->peak_bytes = peak0;
        if (st < 0) {
            pz_stage_abort(c, &w);
        } else {
            int warn = st;
            st = pz_stage_commit(c, &w, cs->name, rec);
            if (st == PZ_OK) {
                st = warn;
                if (ran) *ran = 1;
            }
        }
    }
    pz_record_free(c, &rec);
    return st;
}
