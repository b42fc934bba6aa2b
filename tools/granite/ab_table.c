/* granite ab: from the runs' result files to the comparison. Per observable and variant the
 * mean over seeds with its 95 % interval (Student's t over the replicates; with one seed
 * the run's own batch-means interval, marked so); per variant against the first the mean
 * paired difference over the replicates both finished, its interval, the p-values of the
 * paired t-test and of the exact sign-flip permutation test (gr_observe_paired), and the
 * verdict at 5 % by the t-test. Nothing here prints NaN: a value that does not exist is '-'
 * in Markdown and empty in CSV. */
#include "ab.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define ALPHA 0.05

typedef struct obs_row {
    char name[AB_OBS_NAME], label[160];
    const char *unit;
    double *x, *within;                 /* [variant * seeds + seed]; NaN: none */
    gr_interval mean[AB_MAX_VARIANTS];  /* over seeds (half NaN: fewer than 2) */
    double within_half[AB_MAX_VARIANTS];   /* the mean within-run interval */
    gr_paired diff[AB_MAX_VARIANTS];    /* against variant 0 */
} obs_row;

typedef struct table {
    const ab_config *c;
    const ab_result *res, *packs;
    obs_row rows[AB_MAX_ROWS];
    int nrows;
} table;

static int ok(const ab_result *r)
{
    return r->done && r->rc == 0;
}

static obs_row *row_of(table *t, const char *name)
{
    for (int k = 0; k < t->nrows; k++)
        if (!strcmp(t->rows[k].name, name))
            return &t->rows[k];
    if (t->nrows == AB_MAX_ROWS)
        return NULL;
    obs_row *r = &t->rows[t->nrows];
    size_t n = (size_t)t->c->nv * (size_t)t->c->seeds;
    r->x = malloc(n * sizeof *r->x);
    r->within = malloc(n * sizeof *r->within);
    if (!r->x || !r->within) {
        free(r->x);
        free(r->within);
        return NULL;
    }
    for (size_t k = 0; k < n; k++)
        r->x[k] = r->within[k] = NAN;
    snprintf(r->name, sizeof r->name, "%s", name);
    ab_obs_label(t->c, name, r->label, sizeof r->label, &r->unit);
    t->nrows++;
    return r;
}

/* the rows in the order the runs report them (variant-major, then seed) */
static int collect(table *t)
{
    const ab_config *c = t->c;
    for (int v = 0; v < c->nv; v++)
        for (int k = 0; k < c->seeds; k++) {
            const ab_result *r = &t->res[v * c->seeds + k];
            for (int q = 0; ok(r) && q < r->nval; q++) {
                obs_row *row = row_of(t, r->val[q].name);
                if (!row)
                    return EXIT_NOMEM;
                row->x[v * c->seeds + k] = r->val[q].value;
                row->within[v * c->seeds + k] = r->val[q].half;
            }
        }
    return EXIT_OK;
}

/* the finite values of variant v (and, for pairs, of the reference on the same seeds) */
static int finite_values(const table *t, const obs_row *r, int v, int paired, double *a,
                         double *b)
{
    int n = 0, S = t->c->seeds;
    for (int k = 0; k < S; k++) {
        double x = r->x[v * S + k], ref = r->x[k];
        if (!isfinite(x) || (paired && !isfinite(ref)))
            continue;
        if (paired)
            a[n] = ref;
        b[n++] = x;
    }
    return n;
}

static void row_stats(table *t, obs_row *r)
{
    int S = t->c->seeds;
    double *a = malloc((size_t)S * sizeof *a), *b = malloc((size_t)S * sizeof *b);
    for (int v = 0; a && b && v < t->c->nv; v++) {
        int n = finite_values(t, r, v, 0, a, b);
        r->mean[v] = gr_observe_interval(b, n);
        double sum = 0;
        int nw = 0;
        for (int k = 0; k < S; k++)
            if (isfinite(r->within[v * S + k])) {
                sum += r->within[v * S + k];
                nw++;
            }
        r->within_half[v] = nw ? sum / nw : NAN;
        n = finite_values(t, r, v, 1, a, b);
        r->diff[v] = gr_observe_paired(a, b, n);
    }
    free(a);
    free(b);
}

/* ---- formatting -------------------------------------------------------------------------- */

static void fmt(char *buf, size_t n, double x)
{
    if (isfinite(x))
        snprintf(buf, n, "%.4g", x);
    else
        snprintf(buf, n, "-");
}

/* mean ± interval; with one replicate its own batch-means interval, said so; a variant
 * with replicates missing says how many it has */
static void fmt_mean(char *buf, size_t n, const obs_row *r, int v, int seeds)
{
    char m[32], h[48] = "", of[32] = "";
    fmt(m, sizeof m, r->mean[v].mean);
    if (isfinite(r->mean[v].half))
        snprintf(h, sizeof h, " ± %.2g", r->mean[v].half);
    else if (r->mean[v].n == 1 && isfinite(r->within_half[v]))
        snprintf(h, sizeof h, " ± %.2g (within run)", r->within_half[v]);
    if (r->mean[v].n && r->mean[v].n < seeds)
        snprintf(of, sizeof of, " [%d of %d]", r->mean[v].n, seeds);
    snprintf(buf, n, "%s%s%s", m, h, of);
}

static void fmt_p(char *buf, size_t n, double p)
{
    if (!isfinite(p))
        snprintf(buf, n, "-");
    else if (p < 1e-4)
        snprintf(buf, n, "< 0.0001");
    else
        snprintf(buf, n, "%.4f", p);
}

static const char *verdict(const gr_paired *p)
{
    if (p->n < 2)
        return p->n ? "needs 2+ seeds" : "-";
    return p->p_t < ALPHA ? "**yes**" : "no";
}

/* ---- Markdown ----------------------------------------------------------------------------- */

static void md_setup(FILE *f, const table *t)
{
    const ab_config *c = t->c;
    fprintf(f, "# granite ab: %s\n\n", c->scenario);
    fprintf(f, "- replicates: %d per variant; replicate k moves every particle generator's "
            "seed by k (k = 0..%d) and is paired across the variants\n", c->seeds,
            c->seeds - 1);
    if (c->packing_stage >= 0)
        fprintf(f, "- packing: stage '%s' (cache = true), made once per replicate with the "
                "base scenario's laws (the scenario with the --set values) and shared by "
                "the variants marked so below; replicate k of each starts from packing k\n",
                c->stage_name[0]);
    else
        fprintf(f, "- packing: the scenario has no packing stage (cache = true); every run "
                "starts from its generators' placement, which is the same for the variants "
                "marked shared\n");
    fprintf(f, "- measured: the last stage, '%s' (%g s), sampled at %d instants; time "
            "averages over its steady window (after %g %% of it), each run's own interval "
            "from batch means longer than twice its walls' correlation time\n",
            c->stage_name[1], c->last_duration, c->samples, 100 * c->steady_from);
    for (int k = 0; k < c->ncommon; k++)
        fprintf(f, "- every variant: `%s`\n", c->common[k]);
    fprintf(f, "\n| variant | overrides | start | runs |\n|---|---|---|---|\n");
    for (int v = 0; v < c->nv; v++) {
        int n = 0;
        for (int k = 0; k < c->seeds; k++)
            n += ok(&t->res[v * c->seeds + k]);
        fprintf(f, "| %s |", c->v[v].name);
        for (int s = 0; s < c->v[v].nsets; s++)
            fprintf(f, " `%s`", c->v[v].sets[s]);
        fprintf(f, "%s | %s | %d of %d |\n", c->v[v].nsets ? "" : " (the scenario as it is)",
                c->v[v].why, n, c->seeds);
    }
}

static void md_failures(FILE *f, const table *t)
{
    const ab_config *c = t->c;
    int any = 0;
    for (int v = 0; v < c->nv; v++)
        for (int k = 0; k < c->seeds; k++) {
            const ab_result *r = &t->res[v * c->seeds + k];
            if (ok(r))
                continue;
            fprintf(f, "%s- %s, seed %d: %s (exit %d)\n", any ? "" : "\nFailed runs:\n\n",
                    c->v[v].name, k, r->error[0] ? r->error : "did not run", r->rc);
            any = 1;
        }
}

static void md_means(FILE *f, const table *t)
{
    const ab_config *c = t->c;
    fprintf(f, "\n## Means over %d seed%s (95 %% interval)\n\n| observable | unit |", c->seeds,
            c->seeds > 1 ? "s" : "");
    for (int v = 0; v < c->nv; v++)
        fprintf(f, " %s |", c->v[v].name);
    fprintf(f, "\n|---|---|");
    for (int v = 0; v < c->nv; v++)
        fprintf(f, "---:|");
    fprintf(f, "\n");
    for (int k = 0; k < t->nrows; k++) {
        const obs_row *r = &t->rows[k];
        fprintf(f, "| %s | %s |", r->label, r->unit);
        for (int v = 0; v < c->nv; v++) {
            char buf[128];
            fmt_mean(buf, sizeof buf, r, v, c->seeds);
            fprintf(f, " %s |", buf);
        }
        fprintf(f, "\n");
    }
}

static void md_diffs(FILE *f, const table *t)
{
    const ab_config *c = t->c;
    fprintf(f, "\n## Paired differences against %s\n\nOver the replicates both finished: "
            "the mean difference with its 95 %% interval, the p-values of the paired t-test "
            "and of the exact sign-flip permutation test (over all 2^n sign patterns; it "
            "cannot go below 2^-(n-1): 0.0625 for n = 5), and whether the t-test finds it "
            "significant at 5 %%.\n\n| observable | variant | n | difference | relative | "
            "p (t) | p (sign-flip) | significant |\n|---|---|---:|---:|---:|---:|---:|---|\n",
            c->v[0].name);
    for (int k = 0; k < t->nrows; k++)
        for (int v = 1; v < c->nv; v++) {
            const obs_row *r = &t->rows[k];
            const gr_paired *p = &r->diff[v];
            char m[32], h[32], rel[32], pt[32], pp[32];
            fmt(m, sizeof m, p->mean);
            h[0] = 0;
            if (isfinite(p->half))
                snprintf(h, sizeof h, " ± %.2g", p->half);
            double ref = r->mean[0].mean;
            if (isfinite(p->mean) && isfinite(ref) && ref != 0)
                snprintf(rel, sizeof rel, "%+.3g %%", 100 * p->mean / fabs(ref));
            else
                snprintf(rel, sizeof rel, "-");
            fmt_p(pt, sizeof pt, p->p_t);
            fmt_p(pp, sizeof pp, p->p_perm);
            fprintf(f, "| %s | %s | %d | %s%s | %s | %s | %s | %s |\n", r->label, c->v[v].name,
                    p->n, m, h, rel, pt, pp, verdict(p));
        }
}

static void write_md(FILE *f, const table *t)
{
    md_setup(f, t);
    md_failures(f, t);
    md_means(f, t);
    md_diffs(f, t);
    fprintf(f, "\nData: ab.csv (this table), runs.csv (every run's values), cost.csv (every "
            "run's time); picture: ab.png.\n");
}

/* ---- CSV ----------------------------------------------------------------------------------- */

static void csv_num(FILE *f, double x)
{
    if (isfinite(x))
        fprintf(f, ",%.9g", x);
    else
        fprintf(f, ",");
}

static void write_csv(FILE *f, const table *t)
{
    const ab_config *c = t->c;
    fprintf(f, "observable,label,unit,variant,n,mean,half,within_half,n_pairs,diff,diff_half,"
            "p_t,p_sign_flip,significant\n");
    for (int k = 0; k < t->nrows; k++)
        for (int v = 0; v < c->nv; v++) {
            const obs_row *r = &t->rows[k];
            const gr_paired *p = &r->diff[v];
            fprintf(f, "%s,\"%s\",%s,%s,%d", r->name, r->label, r->unit, c->v[v].name,
                    r->mean[v].n);
            csv_num(f, r->mean[v].mean);
            csv_num(f, r->mean[v].half);
            csv_num(f, r->within_half[v]);
            if (!v) {
                fprintf(f, ",,,,,,\n");
                continue;
            }
            fprintf(f, ",%d", p->n);
            csv_num(f, p->mean);
            csv_num(f, p->half);
            csv_num(f, p->p_t);
            csv_num(f, p->p_perm);
            fprintf(f, ",%s\n", p->n < 2 ? "" : p->p_t < ALPHA ? "yes" : "no");
        }
}

static void write_runs(FILE *f, const table *t)
{
    const ab_config *c = t->c;
    fprintf(f, "variant,seed,observable,value,within_half,batches\n");
    for (int v = 0; v < c->nv; v++)
        for (int k = 0; k < c->seeds; k++) {
            const ab_result *r = &t->res[v * c->seeds + k];
            for (int q = 0; ok(r) && q < r->nval; q++) {
                fprintf(f, "%s,%d,%s", c->v[v].name, k, r->val[q].name);
                csv_num(f, r->val[q].value);
                csv_num(f, r->val[q].half);
                fprintf(f, ",%d\n", r->val[q].nb);
            }
        }
}

/* what each job took: a run includes building its scene and loading its packing */
static void write_cost(FILE *f, const table *t)
{
    const ab_config *c = t->c;
    fprintf(f, "job,variant,seed,wall_s,cpu_s,steps,particle_steps,start_s\n");
    for (int k = 0; k < c->seeds; k++)
        if (t->packs[k].done) {
            const ab_result *r = &t->packs[k];
            fprintf(f, "packing,,%d", k);
            csv_num(f, r->wall_s);
            csv_num(f, r->cpu_s);
            csv_num(f, r->steps);
            csv_num(f, r->psteps);
            fprintf(f, ",\n");
        }
    for (int v = 0; v < c->nv; v++)
        for (int k = 0; k < c->seeds; k++) {
            const ab_result *r = &t->res[v * c->seeds + k];
            if (!ok(r))
                continue;
            fprintf(f, "run,%s,%d", c->v[v].name, k);
            csv_num(f, r->wall_s);
            csv_num(f, r->cpu_s);
            csv_num(f, r->steps);
            csv_num(f, r->psteps);
            csv_num(f, r->pack_s);
            fprintf(f, "\n");
        }
}

/* ---- the picture --------------------------------------------------------------------------- */

static int plot(const table *t)
{
    const ab_config *c = t->c;
    ab_series *s = calloc((size_t)t->nrows + 1, sizeof *s);
    if (!s)
        return EXIT_NOMEM;
    for (int k = 0; k < t->nrows; k++) {
        const obs_row *r = &t->rows[k];
        snprintf(s[k].label, sizeof s[k].label, "%s", r->label);
        s[k].unit = r->unit;
        s[k].nv = c->nv;
        for (int v = 0; v < c->nv; v++) {
            s[k].vname[v] = c->v[v].name;
            s[k].mean[v] = r->mean[v].mean;
            s[k].half[v] = isfinite(r->mean[v].half) ? r->mean[v].half
                           : r->mean[v].n == 1 ? r->within_half[v] : NAN;
            s[k].points[v] = r->x + v * c->seeds;
            s[k].npoints[v] = c->seeds;
        }
    }
    char path[4200], title[600];
    snprintf(path, sizeof path, "%s/ab.png", c->out_dir);
    snprintf(title, sizeof title, "granite ab: %s, %d seed%s (bars: 95 %% interval%s)",
             c->scenario, c->seeds, c->seeds > 1 ? "s" : "",
             c->seeds > 1 ? " over seeds" : " within the run");
    int rc = ab_plot(path, s, t->nrows, title);
    free(s);
    return rc;
}

/* ---- files ------------------------------------------------------------------------------- */

static int write_file(const table *t, const char *name, void (*fn)(FILE *, const table *))
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", t->c->out_dir, name);
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "granite ab: cannot write %s\n", path);
        return EXIT_IO;
    }
    fn(f, t);
    if (fclose(f)) {
        fprintf(stderr, "granite ab: error writing %s\n", path);
        return EXIT_IO;
    }
    return EXIT_OK;
}

int ab_write_tables(const ab_config *c, const ab_result *res, const ab_result *packs)
{
    static table t;
    memset(&t, 0, sizeof t);
    t.c = c;
    t.res = res;
    t.packs = packs;
    int rc = collect(&t);
    for (int k = 0; !rc && k < t.nrows; k++)
        row_stats(&t, &t.rows[k]);
    if (!rc) {
        write_md(stdout, &t);
        fflush(stdout);
        rc = write_file(&t, "ab.md", write_md);
    }
    if (!rc)
        rc = write_file(&t, "ab.csv", write_csv);
    if (!rc)
        rc = write_file(&t, "runs.csv", write_runs);
    if (!rc)
        rc = write_file(&t, "cost.csv", write_cost);
    if (!rc && t.nrows)
        rc = plot(&t);
    for (int k = 0; k < t.nrows; k++) {
        free(t.rows[k].x);
        free(t.rows[k].within);
    }
    return rc;
}
