/* json_in.h: reading desliver's JSON wire format, input and output alike.
 * A point set:  {"points": [[x,y,z], ...], "periodic": false,
 *                "box": [lx,ly,lz], "options": {...}}
 * a mesh (the output format, so `stats` can read it) adds
 *               "tetrahedra": [[i,j,k,l], ...] and, when periodic,
 *               "offsets": [[[ox,oy,oz] x 4], ...].
 * The big arrays are scanned in place (no node per number; numbers convert
 * with strtod, which is exact, in the "C" locale); the small rest goes
 * through cJSON. Unknown top-level keys are ignored, unknown options are
 * refused. Messages name the place: "malformed JSON at byte 1234: expected
 * ','" for syntax, a JSON path ("points[17] has 2 coordinates, expected 3")
 * for shape and type. Thread-safe: no global state. */
#ifndef DLJ_JSON_IN_H
#define DLJ_JSON_IN_H

#include <stddef.h>

#include "clean.h"
#include "err.h"
#include "mesh.h"

typedef struct dlj_doc {
    dl_mesh mesh;     /* points (np >= 0), tets when has_tets, periodic and
                         box from the document (box 1,1,1 when absent) */
    int has_tets;     /* 1 when "tetrahedra" was present (a mesh) */
    dl_options opt;   /* dl_options_default(), then "options" applied, then
                         periodic and box copied from the document */
} dlj_doc;

/* Parses len bytes of text (need not be NUL-terminated) into doc, which the
 * caller frees with dlj_doc_free. Checks syntax, shapes and types (finite
 * coordinates, integer indices, offsets in -1..1, option types); geometry and
 * option values are left to dlj_doc_validate. On failure doc is zeroed.
 * [fails: oom|input|range] */
int dlj_parse(const char *text, size_t len, dlj_doc *doc, dl_err *err);

/* Reads the whole file at path ("-": standard input) and parses it as
 * dlj_parse does. [fails: oom|input|range|io] */
int dlj_read_json_file(const char *path, dlj_doc *doc, dl_err *err);

/* Full validation of a parsed document: option values
 * (dl_options_validate), the points (dl_validate_points) and, for meshes,
 * the tets (dl_mesh_validate). [fails: oom|input|geom] */
int dlj_doc_validate(const dlj_doc *doc, dl_err *err);

/* 1 when err holds a JSON syntax error (as opposed to a shape, type or
 * geometry error): the server answers 400 for these, 422 for the rest.
 * [fails: none] */
int dlj_is_syntax_error(const dl_err *err);

/* Frees the arrays and zeroes doc; accepts NULL. [fails: none] */
void dlj_doc_free(dlj_doc *doc);

#endif
