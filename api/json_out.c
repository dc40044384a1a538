/* json_out.c: see json_out.h. Every number goes through put_double or
 * fprintf("%lld"), so the one rule (%.17g, null for non-finite) lives
 * here. */
#include "json_out.h"

#include <math.h>
#include <string.h>

#include "fileio.h"

static void put_double(FILE *f, double v)
{
    if (isfinite(v))
        fprintf(f, "%.17g", v);
    else
        fputs("null", f);
}

static void put_points(FILE *f, const double *xyz, int32_t np)
{
    fputs("  \"points\": [", f);
    for (int32_t i = 0; i < np; i++) {
        const double *p = xyz + 3 * (int64_t)i;
        if (isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2])) {
            fprintf(f, "%s\n    [%.17g, %.17g, %.17g]", i ? "," : "",
                    p[0], p[1], p[2]);
            continue;
        }
        fprintf(f, "%s\n    [", i ? "," : "");
        for (int j = 0; j < 3; j++) {
            put_double(f, p[j]);
            fputs(j < 2 ? ", " : "]", f);
        }
    }
    fputs(np ? "\n  ],\n" : "],\n", f);
}

/* Decimal digits of v at the end of buf (which ends at end); returns the
 * first. printf costs more than the geometry it prints at a million tets. */
static char *fmt_int(char *end, int32_t v)
{
    uint32_t u = v < 0 ? 0u - (uint32_t)v : (uint32_t)v;
    do {
        *--end = (char)('0' + u % 10);
        u /= 10;
    } while (u != 0);
    if (v < 0)
        *--end = '-';
    return end;
}

/* Appends the ints as "[a, b, ...]" to p. */
static char *put_ints(char *p, const int32_t *v, int n)
{
    *p++ = '[';
    for (int k = 0; k < n; k++) {
        char tmp[12], *s = fmt_int(tmp + sizeof tmp, v[k]);
        size_t len = (size_t)(tmp + sizeof tmp - s);
        memcpy(p, s, len);
        p += len;
        if (k + 1 < n) {
            *p++ = ',';
            *p++ = ' ';
        }
    }
    *p++ = ']';
    return p;
}

static void put_tets(FILE *f, const dl_mesh *m)
{
    char line[160];
    fputs("  \"tetrahedra\": [", f);
    for (int32_t t = 0; t < m->nt; t++) {
        char *p = line;
        if (t)
            *p++ = ',';
        memcpy(p, "\n    ", 5);
        p = put_ints(p + 5, m->tet + 4 * (int64_t)t, 4);
        fwrite(line, 1, (size_t)(p - line), f);
    }
    fputs(m->nt ? "\n  ],\n" : "],\n", f);
    if (!m->periodic || m->offset == NULL)
        return;
    fputs("  \"offsets\": [", f);
    for (int32_t t = 0; t < m->nt; t++) {
        const int8_t *o = m->offset + 12 * (int64_t)t;
        char *p = line;
        if (t)
            *p++ = ',';
        memcpy(p, "\n    [", 6);
        p += 6;
        for (int k = 0; k < 4; k++) {
            int32_t w[3] = {o[3 * k], o[3 * k + 1], o[3 * k + 2]};
            p = put_ints(p, w, 3);
            if (k < 3) {
                *p++ = ',';
                *p++ = ' ';
            }
        }
        *p++ = ']';
        fwrite(line, 1, (size_t)(p - line), f);
    }
    fputs(m->nt ? "\n  ],\n" : "],\n", f);
}

/* "periodic" and "box", the last members of a point set or mesh. */
static void put_frame(FILE *f, int periodic, const double box[3], int last)
{
    fprintf(f, "  \"periodic\": %s,\n  \"box\": [", periodic ? "true"
                                                             : "false");
    for (int j = 0; j < 3; j++) {
        put_double(f, box[j]);
        fputs(j < 2 ? ", " : "]", f);
    }
    fputs(last ? "\n" : ",\n", f);
}

int dlj_write_points(FILE *f, const double *xyz, int32_t np, int periodic,
                     const double box[3], dl_err *err)
{
    fputs("{\n", f);
    put_points(f, xyz, np);
    put_frame(f, periodic, box, 1);
    fputs("}\n", f);
    return dlj_check_write(f, err);
}

int dlj_write_mesh(FILE *f, const dl_mesh *m, dl_err *err)
{
    fputs("{\n", f);
    put_points(f, m->xyz, m->np);
    put_tets(f, m);
    put_frame(f, m->periodic, m->box, 1);
    fputs("}\n", f);
    return dlj_check_write(f, err);
}

static void put_stat(FILE *f, const char *name, const dl_stat *s,
                     const char *pad)
{
    fprintf(f, "%s\"%s\": {\"min\": ", pad, name);
    put_double(f, s->min);
    fputs(", \"max\": ", f);
    put_double(f, s->max);
    fputs(", \"mean\": ", f);
    put_double(f, s->mean);
    fputs("},\n", f);
}

static void put_hist(FILE *f, const char *name, double width,
                     const int64_t *counts, int n, const char *pad, int last)
{
    fprintf(f, "%s  \"%s\": {\"bin_width\": ", pad, name);
    put_double(f, width);
    fputs(", \"lo\": 0, \"counts\": [", f);
    for (int i = 0; i < n; i++)
        fprintf(f, "%s%lld", i ? ", " : "", (long long)counts[i]);
    fputs(last ? "]}\n" : "]},\n", f);
}

/* Q, indented by pad; the caller writes what follows the closing brace. */
static void put_quality(FILE *f, const dl_quality *q, const char *pad)
{
    fprintf(f, "{\n%s\"tets\": %lld,\n", pad, (long long)q->n_tets);
    put_stat(f, "min_dihedral", &q->min_dihedral, pad);
    put_stat(f, "max_dihedral", &q->max_dihedral, pad);
    put_stat(f, "sigma", &q->sigma, pad);
    put_stat(f, "sigma_normalized", &q->sigma_norm, pad);
    put_stat(f, "radius_edge", &q->rho, pad);
    fprintf(f, "%s\"below\": {", pad);
    for (int i = 0; i < DL_N_THRESHOLDS; i++)
        fprintf(f, "%s\"%g\": %lld", i ? ", " : "", dl_quality_threshold(i),
                (long long)q->below[i]);
    fprintf(f, "},\n%s\"histograms\": {\n", pad);
    put_hist(f, "min_dihedral", 90.0 / DL_HIST_DIHEDRAL, q->hist_dihedral,
             DL_HIST_DIHEDRAL, pad, 0);
    put_hist(f, "sigma_normalized", DL_HIST_SIGMA_WIDTH, q->hist_sigma,
             DL_HIST_SIGMA, pad, 0);
    put_hist(f, "radius_edge", 5.0 / DL_HIST_RHO, q->hist_rho, DL_HIST_RHO,
             pad, 1);
    fprintf(f, "%s}\n%.*s}", pad, (int)strlen(pad) - 2, pad);
}

int dlj_write_quality(FILE *f, const dl_quality *q, dl_err *err)
{
    put_quality(f, q, "  ");
    fputc('\n', f);
    return dlj_check_write(f, err);
}

/* Everything of a result after the mesh arrays. */
static void put_summary(FILE *f, const dl_result *r)
{
    fputs("  \"quality\": {\n    \"before\": ", f);
    put_quality(f, &r->before, "      ");
    fputs(",\n    \"after\": ", f);
    put_quality(f, &r->after, "      ");
    fputs("\n  },\n  \"max_impact_used\": ", f);
    put_double(f, r->max_impact_used);
    fprintf(f, ",\n  \"moved_points\": %d,\n  \"peeled\": %d,\n"
            "  \"repair_rounds\": %d,\n  \"repair_moves\": %d,\n"
            "  \"repair_pair_moves\": %d,\n"
            "  \"repair_stopped\": \"%s\",\n  \"reverted\": %s,\n"
            "  \"threads\": %d,\n  \"timings\": {", (int)r->n_moved,
            (int)r->n_peeled, (int)r->repair_rounds, (int)r->repair_moves,
            (int)r->repair_pairs,
            r->repair_stop ? r->repair_stop : "none",
            r->reverted ? "true" : "false", r->threads);
    for (int i = 0; i < DL_N_PHASES; i++) {
        fprintf(f, "\"%s\": ", dl_phase_name(i));
        put_double(f, r->seconds[i]);
        fputs(", ", f);
    }
    fputs("\"total\": ", f);
    put_double(f, r->seconds_total);
    fputs("}\n", f);
}

int dlj_write_result(FILE *f, const dl_result *r, dl_err *err)
{
    const dl_mesh *m = &r->mesh;
    fputs("{\n", f);
    put_points(f, m->xyz, m->np);
    put_tets(f, m);
    put_frame(f, m->periodic, m->box, 0);
    put_summary(f, r);
    fputs("}\n", f);
    return dlj_check_write(f, err);
}

int dlj_write_report(FILE *f, const dl_result *r, dl_err *err)
{
    fputs("{\n", f);
    put_summary(f, r);
    fputs("}\n", f);
    return dlj_check_write(f, err);
}
