/* report.h: the quality report of a finished job. The report is the
 * result document without its big arrays (points, tetrahedra, offsets):
 * quality before/after with histograms, impact, counts, timings. It is cut
 * out of result.json by a streaming scan (no DOM, constant memory), once,
 * when the job succeeds; /report serves it and /report.svg draws it. */
#ifndef DLS_REPORT_H
#define DLS_REPORT_H

#include <stddef.h>
#include <stdio.h>

#include "buf.h"
#include "err.h"

/* Copies every top-level member of the JSON object read from in, except
 * "points", "tetrahedra", "offsets" and any member whose value exceeds
 * max_member bytes, into out as a JSON object. [fails: oom|input|io] */
int dls_report_scan(FILE *in, size_t max_member, dls_buf *out, dl_err *err);

/* dls_report_scan of the file result, written atomically as
 * dir/report.json (the file synced, not its directory).
 * [fails: oom|input|io] */
int dls_report_extract(const char *result, const char *dir, dl_err *err);

/* Draws the report text (len bytes) of job id as SVG into out: histograms
 * of minimum dihedral angle, normalized sigma and radius-edge ratio.
 * [fails: oom|input] */
int dls_report_svg(const char *report, size_t len, const char *id,
                   dls_buf *out, dl_err *err);

#endif
