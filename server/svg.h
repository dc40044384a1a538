/* svg.h: the quality report as a picture: one panel per histogram, the
 * "before" and "after" counts overlaid as translucent bars, with axes,
 * ticks, axis labels, a legend and a title. Hand-written SVG 1.1, valid
 * XML, no scripts, no external resources. */
#ifndef DLS_SVG_H
#define DLS_SVG_H

#include <stdint.h>

#include "buf.h"

typedef struct dls_hist {
    const char *title;       /* panel title, e.g. "Minimum dihedral angle" */
    const char *xlabel;      /* x axis label, e.g. "degrees" */
    double lo, width;        /* bin i covers [lo + i w, lo + (i+1) w) */
    int n;                   /* number of bins */
    const int64_t *before;   /* n counts, or NULL */
    const int64_t *after;    /* n counts, or NULL */
} dls_hist;

/* Appends a complete SVG document: title and subtitle lines (escaped
 * here) over nh panels. [fails: oom (sticky in out)] */
void dls_svg_report(dls_buf *out, const char *title, const char *subtitle,
                    const dls_hist *h, int nh);

/* A "nice" tick step (1, 2 or 5 times a power of ten) giving about n
 * ticks over range. [fails: none] */
double dls_svg_tick_step(double range, int n);

#endif
