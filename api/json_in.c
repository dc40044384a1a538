/* json_in.c: the JSON reader; see json_in.h.
 * DESIGN: one pass of a small recursive-descent scanner over the whole
 * document checks the syntax (byte offsets in messages), converts the three
 * big arrays ("points", "tetrahedra", "offsets") straight into flat buffers,
 * and only records where the small values ("periodic", "box", "options")
 * are; those spans go to cJSON afterwards. A 1M-point file thus costs one
 * strtod per number and no allocation per number. */
#include "json_in.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fileio.h"
#include "validate.h"

#define MAX_DEPTH 256        /* nesting limit: the scanner recurses */
#define MAX_ITEMS (1 << 29)  /* points or tets: keeps 4*n+3 in int32 */
#define KEY_CAP 64           /* longer keys are unknown keys anyway */
#define ECHO_CAP 32          /* echoed tokens are cut to this length */

typedef struct scan {
    const char *s;
    size_t n, i;
    int depth;
    dl_err *err;
} scan;

static int syntax(scan *sc, const char *what)
{
    return dl_err_set(sc->err, DL_EINPUT, "malformed JSON at byte %zu: %s",
                      sc->i, what);
}

static void ws(scan *sc)
{
    while (sc->i < sc->n) {
        char c = sc->s[sc->i];
        if (c != ' ' && c != '\t' && c != '\n' && c != '\r')
            break;
        sc->i++;
    }
}

static int peek(const scan *sc)
{
    return sc->i < sc->n ? (unsigned char)sc->s[sc->i] : -1;
}

static int is_digit(int c)
{
    return c >= '0' && c <= '9';
}

static int hexval(int c)
{
    if (is_digit(c))
        return c - '0';
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

/* Appends code point cp as UTF-8 to out (if it fits). */
static void put_utf8(char *out, size_t cap, size_t *len, unsigned cp)
{
    char b[4];
    size_t k;
    if (cp < 0x80) {
        b[0] = (char)cp;
        k = 1;
    } else if (cp < 0x800) {
        b[0] = (char)(0xC0 | (cp >> 6));
        b[1] = (char)(0x80 | (cp & 0x3F));
        k = 2;
    } else if (cp < 0x10000) {
        b[0] = (char)(0xE0 | (cp >> 12));
        b[1] = (char)(0x80 | ((cp >> 6) & 0x3F));
        b[2] = (char)(0x80 | (cp & 0x3F));
        k = 3;
    } else {
        b[0] = (char)(0xF0 | (cp >> 18));
        b[1] = (char)(0x80 | ((cp >> 12) & 0x3F));
        b[2] = (char)(0x80 | ((cp >> 6) & 0x3F));
        b[3] = (char)(0x80 | (cp & 0x3F));
        k = 4;
    }
    for (size_t j = 0; j < k; j++) {
        if (*len + 1 < cap)
            out[*len] = b[j];
        (*len)++;
    }
}

/* Reads 4 hex digits after "\u". */
static int read_hex4(scan *sc, unsigned *cp)
{
    unsigned v = 0;
    for (int k = 0; k < 4; k++) {
        int h = hexval(peek(sc));
        if (h < 0)
            return syntax(sc, "invalid \\u escape");
        v = v * 16 + (unsigned)h;
        sc->i++;
    }
    *cp = v;
    return DL_OK;
}

/* One escape sequence after the backslash; decoded into out. */
static int scan_escape(scan *sc, char *out, size_t cap, size_t *len)
{
    static const char from[] = "\"\\/bfnrt", to[] = "\"\\/\b\f\n\r\t";
    int c = peek(sc);
    const char *p = c > 0 ? strchr(from, c) : NULL;
    if (p != NULL) {
        sc->i++;
        put_utf8(out, cap, len, (unsigned char)to[p - from]);
        return DL_OK;
    }
    if (c != 'u')
        return syntax(sc, "invalid escape in string");
    sc->i++;
    unsigned cp, lo;
    int rc = read_hex4(sc, &cp);
    if (rc != DL_OK)
        return rc;
    /* a surrogate pair stands for one code point; a lone surrogate is kept
     * as is (JSON's grammar allows it) */
    if (cp >= 0xD800 && cp < 0xDC00 && sc->i + 1 < sc->n
        && sc->s[sc->i] == '\\' && sc->s[sc->i + 1] == 'u') {
        sc->i += 2;
        if ((rc = read_hex4(sc, &lo)) != DL_OK)
            return rc;
        if (lo >= 0xDC00 && lo < 0xE000) {
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
        } else {
            put_utf8(out, cap, len, cp);
            cp = lo;
        }
    }
    put_utf8(out, cap, len, cp);
    return DL_OK;
}

/* A string at sc->i (which holds '"'); decoded into out[cap] when out is
 * not NULL (*len: the full decoded length, may exceed cap - 1). */
static int scan_string(scan *sc, char *out, size_t cap, size_t *len)
{
    size_t l = 0;
    sc->i++;
    for (;;) {
        int c = peek(sc);
        if (c < 0)
            return syntax(sc, "unterminated string");
        if (c < 0x20)
            return syntax(sc, "control character in string");
        if (c == '"')
            break;
        if (c == '\\') {
            sc->i++;
            int rc = scan_escape(sc, out, cap, &l);
            if (rc != DL_OK)
                return rc;
            continue;
        }
        if (l + 1 < cap)
            out[l] = (char)c;
        l++;
        sc->i++;
    }
    sc->i++;
    if (out != NULL)
        out[l < cap ? l : cap - 1] = '\0';
    if (len != NULL)
        *len = l;
    return DL_OK;
}

/* A number at sc->i, by JSON's grammar; *integer: no fraction, no
 * exponent. */
static int scan_number(scan *sc, int *integer)
{
    int isint = 1;
    if (peek(sc) == '-')
        sc->i++;
    if (peek(sc) == '0') {
        sc->i++;
    } else if (is_digit(peek(sc))) {
        while (is_digit(peek(sc)))
            sc->i++;
    } else {
        return syntax(sc, "invalid number");
    }
    if (peek(sc) == '.') {
        isint = 0;
        sc->i++;
        if (!is_digit(peek(sc)))
            return syntax(sc, "invalid number: expected a digit after '.'");
        while (is_digit(peek(sc)))
            sc->i++;
    }
    if (peek(sc) == 'e' || peek(sc) == 'E') {
        isint = 0;
        sc->i++;
        if (peek(sc) == '+' || peek(sc) == '-')
            sc->i++;
        if (!is_digit(peek(sc)))
            return syntax(sc, "invalid number: expected an exponent");
        while (is_digit(peek(sc)))
            sc->i++;
    }
    if (integer != NULL)
        *integer = isint;
    return DL_OK;
}

static int literal(scan *sc, const char *word)
{
    size_t k = strlen(word);
    if (sc->n - sc->i < k || memcmp(sc->s + sc->i, word, k) != 0)
        return syntax(sc, "invalid literal");
    sc->i += k;
    return DL_OK;
}

static int skip_value(scan *sc);

/* After '[' or '{': the nesting guard (the scanner recurses). */
static int enter(scan *sc)
{
    if (++sc->depth > MAX_DEPTH)
        return syntax(sc, "nesting deeper than 256 levels");
    sc->i++;
    return DL_OK;
}

static int skip_array(scan *sc)
{
    int rc = enter(sc);
    if (rc != DL_OK)
        return rc;
    ws(sc);
    if (peek(sc) == ']') {
        sc->i++;
        sc->depth--;
        return DL_OK;
    }
    for (;;) {
        if ((rc = skip_value(sc)) != DL_OK)
            return rc;
        ws(sc);
        int c = peek(sc);
        sc->i++;
        if (c == ']')
            break;
        if (c != ',') {
            sc->i--;
            return syntax(sc, "expected ',' or ']'");
        }
    }
    sc->depth--;
    return DL_OK;
}

/* ws, then ':' after an object key. */
static int colon(scan *sc)
{
    ws(sc);
    if (peek(sc) != ':')
        return syntax(sc, "expected ':'");
    sc->i++;
    return DL_OK;
}

static int skip_object(scan *sc)
{
    int rc = enter(sc);
    if (rc != DL_OK)
        return rc;
    ws(sc);
    if (peek(sc) == '}') {
        sc->i++;
        sc->depth--;
        return DL_OK;
    }
    for (;;) {
        ws(sc);
        if (peek(sc) != '"')
            return syntax(sc, "expected a string key");
        if ((rc = scan_string(sc, NULL, 0, NULL)) != DL_OK
            || (rc = colon(sc)) != DL_OK || (rc = skip_value(sc)) != DL_OK)
            return rc;
        ws(sc);
        int c = peek(sc);
        sc->i++;
        if (c == '}')
            break;
        if (c != ',') {
            sc->i--;
            return syntax(sc, "expected ',' or '}'");
        }
    }
    sc->depth--;
    return DL_OK;
}

static int skip_value(scan *sc)
{
    ws(sc);
    int c = peek(sc);
    switch (c) {
    case '{': return skip_object(sc);
    case '[': return skip_array(sc);
    case '"': return scan_string(sc, NULL, 0, NULL);
    case 't': return literal(sc, "true");
    case 'f': return literal(sc, "false");
    case 'n': return literal(sc, "null");
    case -1: return syntax(sc, "unexpected end of input");
    default:
        if (c == '-' || is_digit(c))
            return scan_number(sc, NULL);
        return syntax(sc, "expected a value");
    }
}

/* ---- the big arrays ---------------------------------------------------- */

typedef enum { K_COORD, K_INDEX, K_OFFSET } kind;

typedef struct shape {
    const char *name;      /* top-level key */
    kind k;
    int ndim;              /* nesting below one item: 1 or 2 */
    int dims[2];           /* entries per level */
    const char *noun[2];   /* what the entries of each level are called */
} shape;

static const shape SH_POINTS = {"points", K_COORD, 1, {3, 0},
                                {"coordinates", NULL}};
static const shape SH_TETS = {"tetrahedra", K_INDEX, 1, {4, 0},
                              {"indices", NULL}};
static const shape SH_OFFSETS = {"offsets", K_OFFSET, 2, {4, 3},
                                 {"vectors", "components"}};

typedef struct array {
    void *p;          /* double, int32_t or int8_t values */
    size_t n, cap;    /* values stored and allocated */
    size_t items;     /* top-level entries */
    int present;
} array;

typedef struct bigscan {
    scan *sc;
    const shape *sh;
    array *a;
    size_t idx[3];    /* path of the entry being read */
    double vals[12];  /* the entry being read */
    int nv;
} bigscan;

/* "points[17][2]" up to level (inclusive count of indices). */
static void path(const bigscan *b, int levels, char *buf, size_t cap)
{
    int len = snprintf(buf, cap, "%s", b->sh->name);
    for (int l = 0; l < levels && len >= 0 && (size_t)len < cap; l++)
        len += snprintf(buf + len, cap - (size_t)len, "[%zu]", b->idx[l]);
}

/* Token text for messages: cut, control characters replaced. */
static void echo(const char *s, size_t len, char *out)
{
    size_t k = len < ECHO_CAP ? len : ECHO_CAP;
    for (size_t j = 0; j < k; j++)
        out[j] = (s[j] < 0x20 || s[j] == 0x7f) ? '?' : s[j];
    strcpy(out + k, len > ECHO_CAP ? "..." : "");
}

/* Converts the validated number token s[0..len) to a double, exactly
 * (strtod on a NUL-terminated copy, so it cannot read past the token). */
static int to_double(const char *s, size_t len, double *v)
{
    char small[128];
    char *buf = len < sizeof small ? small : malloc(len + 1);
    if (buf == NULL)
        return DL_ENOMEM;
    memcpy(buf, s, len);
    buf[len] = '\0';
    *v = strtod(buf, NULL);
    if (buf != small)
        free(buf);
    return DL_OK;
}

/* Value checks per kind; the message echoes the token. */
static int check_value(const bigscan *b, const char *tok, size_t len,
                       double v)
{
    char e[ECHO_CAP + 4], p[96];
    const char *why = NULL;
    if (!isfinite(v))
        why = "not a finite number";
    else if (b->sh->k == K_INDEX && v != floor(v))
        why = "not an integer index";
    else if (b->sh->k == K_INDEX && v < 0)
        why = "negative index";
    else if (b->sh->k == K_INDEX && v > INT32_MAX)
        why = "index too large";
    else if (b->sh->k == K_OFFSET && v != -1 && v != 0 && v != 1)
        why = "offset must be -1, 0 or 1";
    if (why == NULL)
        return DL_OK;
    echo(tok, len, e);
    path(b, b->sh->ndim + 1, p, sizeof p);
    return dl_err_set(b->sc->err, DL_EINPUT, "%s = %s: %s", p, e, why);
}

/* One scalar entry of an item. */
static int read_scalar(bigscan *b)
{
    scan *sc = b->sc;
    int c = peek(sc);
    if (c != '-' && !is_digit(c)) {
        int rc = skip_value(sc);
        if (rc != DL_OK)
            return rc;
        char p[96];
        path(b, b->sh->ndim + 1, p, sizeof p);
        return dl_err_set(sc->err, DL_EINPUT, "%s: not a number", p);
    }
    size_t start = sc->i;
    int isint;
    int rc = scan_number(sc, &isint);
    if (rc != DL_OK)
        return rc;
    const char *tok = sc->s + start;
    size_t len = sc->i - start;
    double v = 0;
    if (isint && len <= 10 && tok[0] != '-') {
        /* plain small integers (indices, offsets): no strtod needed */
        for (size_t j = 0; j < len; j++)
            v = v * 10 + (tok[j] - '0');
    } else if ((rc = to_double(tok, len, &v)) != DL_OK) {
        return dl_err_set(sc->err, rc, "out of memory reading %s",
                          b->sh->name);
    }
    if ((rc = check_value(b, tok, len, v)) != DL_OK)
        return rc;
    b->vals[b->nv++] = v;
    return DL_OK;
}

/* Entries beyond the expected count are only counted, for the message. */
static int count_rest(scan *sc, int *have)
{
    for (;;) {
        int rc = skip_value(sc);
        if (rc != DL_OK)
            return rc;
        (*have)++;
        ws(sc);
        if (peek(sc) == ']')
            return DL_OK;
        if (peek(sc) != ',')
            return syntax(sc, "expected ',' or ']'");
        sc->i++;
    }
}

/* Reads one array of nesting level `level` (0: the item itself). */
static int read_level(bigscan *b, int level)
{
    scan *sc = b->sc;
    int want = b->sh->dims[level], have = 0, rc;
    const char *noun = b->sh->noun[level];
    char p[96];
    ws(sc);
    if (peek(sc) != '[') {
        if ((rc = skip_value(sc)) != DL_OK)
            return rc;
        path(b, level + 1, p, sizeof p);
        return dl_err_set(sc->err, DL_EINPUT,
                          "%s: expected an array of %d %s", p, want, noun);
    }
    if ((rc = enter(sc)) != DL_OK)
        return rc;
    ws(sc);
    while (peek(sc) != ']') {
        if (have == want) {
            if ((rc = count_rest(sc, &have)) != DL_OK)
                return rc;
            break;
        }
        b->idx[level + 1] = (size_t)have;
        rc = level + 1 == b->sh->ndim ? read_scalar(b)
                                      : read_level(b, level + 1);
        if (rc != DL_OK)
            return rc;
        have++;
        ws(sc);
        if (peek(sc) == ']')
            break;
        if (peek(sc) != ',')
            return syntax(sc, "expected ',' or ']'");
        sc->i++;
        ws(sc);
    }
    sc->i++;
    sc->depth--;
    if (have != want) {
        path(b, level + 1, p, sizeof p);
        return dl_err_set(sc->err, DL_EINPUT, "%s has %d %s, expected %d", p,
                          have, noun, want);
    }
    return DL_OK;
}

/* Appends the nv values of one entry, converted to the array's type. */
static int append(array *a, kind k, const double *v, int nv)
{
    size_t esize = k == K_COORD ? sizeof(double)
                 : k == K_INDEX ? sizeof(int32_t) : sizeof(int8_t);
    if (a->n + (size_t)nv > a->cap) {
        size_t cap = a->cap ? 2 * a->cap : 3 * 4096;
        void *p = realloc(a->p, cap * esize);
        if (p == NULL)
            return DL_ENOMEM;
        a->p = p;
        a->cap = cap;
    }
    for (int j = 0; j < nv; j++) {
        if (k == K_COORD)
            ((double *)a->p)[a->n + (size_t)j] = v[j];
        else if (k == K_INDEX)
            ((int32_t *)a->p)[a->n + (size_t)j] = (int32_t)v[j];
        else
            ((int8_t *)a->p)[a->n + (size_t)j] = (int8_t)v[j];
    }
    a->n += (size_t)nv;
    return DL_OK;
}

/* One of the big arrays, the value of key sh->name. */
static int read_big(scan *sc, const shape *sh, array *a)
{
    int rc;
    if (a->present)
        return dl_err_set(sc->err, DL_EINPUT, "%s: duplicate key", sh->name);
    a->present = 1;
    ws(sc);
    if (peek(sc) != '[') {
        if ((rc = skip_value(sc)) != DL_OK)
            return rc;
        return dl_err_set(sc->err, DL_EINPUT, "%s: expected an array",
                          sh->name);
    }
    if ((rc = enter(sc)) != DL_OK)
        return rc;
    bigscan b = {sc, sh, a, {0, 0, 0}, {0}, 0};
    ws(sc);
    while (peek(sc) != ']') {
        if (a->items >= MAX_ITEMS)
            return dl_err_set(sc->err, DL_ERANGE, "%s: more than %d entries",
                              sh->name, MAX_ITEMS);
        b.idx[0] = a->items;
        b.nv = 0;
        if ((rc = read_level(&b, 0)) != DL_OK)
            return rc;
        if (append(a, sh->k, b.vals, b.nv) != DL_OK)
            return dl_err_set(sc->err, DL_ENOMEM, "out of memory reading %s",
                              sh->name);
        a->items++;
        ws(sc);
        if (peek(sc) == ']')
            break;
        if (peek(sc) != ',')
            return syntax(sc, "expected ',' or ']'");
        sc->i++;
        ws(sc);
        if (peek(sc) == ']')
            return syntax(sc, "expected a value");
    }
    sc->i++;
    sc->depth--;
    return DL_OK;
}

/* ---- the document ------------------------------------------------------ */

typedef struct span {
    size_t start, end;
    int present;
} span;

typedef struct parse_state {
    array pts, tets, offs;
    span periodic, box, options;
} parse_state;

/* A small value: its place is kept for cJSON, its syntax checked now. */
static int keep_span(scan *sc, span *sp, const char *key)
{
    if (sp->present)
        return dl_err_set(sc->err, DL_EINPUT, "%s: duplicate key", key);
    sp->present = 1;
    sp->start = sc->i;
    int rc = skip_value(sc);
    sp->end = sc->i;
    return rc;
}

static int read_member(scan *sc, parse_state *st)
{
    char key[KEY_CAP];
    size_t klen;
    int rc;
    ws(sc);
    if (peek(sc) != '"')
        return syntax(sc, "expected a string key");
    if ((rc = scan_string(sc, key, sizeof key, &klen)) != DL_OK
        || (rc = colon(sc)) != DL_OK)
        return rc;
    ws(sc);
    if (klen != strlen(key))   /* too long or holding a NUL: unknown */
        return skip_value(sc);
    if (strcmp(key, "points") == 0)
        return read_big(sc, &SH_POINTS, &st->pts);
    if (strcmp(key, "tetrahedra") == 0)
        return read_big(sc, &SH_TETS, &st->tets);
    if (strcmp(key, "offsets") == 0)
        return read_big(sc, &SH_OFFSETS, &st->offs);
    if (strcmp(key, "periodic") == 0)
        return keep_span(sc, &st->periodic, key);
    if (strcmp(key, "box") == 0)
        return keep_span(sc, &st->box, key);
    if (strcmp(key, "options") == 0)
        return keep_span(sc, &st->options, key);
    return skip_value(sc);
}

static int read_top(scan *sc, parse_state *st)
{
    int rc;
    if (sc->n >= 3 && memcmp(sc->s, "\xEF\xBB\xBF", 3) == 0)
        sc->i = 3;   /* a UTF-8 byte order mark: RFC 8259 lets us skip it */
    ws(sc);
    if (peek(sc) < 0)
        return syntax(sc, "empty document");
    if (peek(sc) != '{')
        return syntax(sc, "expected '{' (the document must be an object)");
    if ((rc = enter(sc)) != DL_OK)
        return rc;
    ws(sc);
    if (peek(sc) == '}') {
        sc->i++;
    } else {
        for (;;) {
            if ((rc = read_member(sc, st)) != DL_OK)
                return rc;
            ws(sc);
            int c = peek(sc);
            if (c == '}') {
                sc->i++;
                break;
            }
            if (c != ',')
                return syntax(sc, "expected ',' or '}'");
            sc->i++;
        }
    }
    ws(sc);
    if (sc->i < sc->n)
        return syntax(sc, "unexpected data after the top-level object");
    return DL_OK;
}

/* ---- the small values, through cJSON ----------------------------------- */

static const char *const OPTION_NAMES[] = {
    "max_impact", "target_dihedral", "time_limit", "seed", "threads", "peel",
    "snap_box", "pass"
};
#define N_OPTIONS 8

static int opt_number(const cJSON *it, const char *name, double *v,
                      dl_err *err)
{
    if (!cJSON_IsNumber(it))
        return dl_err_set(err, DL_EINPUT, "options.%s: expected a number",
                          name);
    if (!isfinite(it->valuedouble))
        return dl_err_set(err, DL_EINPUT,
                          "options.%s: not a finite number", name);
    *v = it->valuedouble;
    return DL_OK;
}

/* An integer-valued number in [0, hi]. */
static int opt_count(const cJSON *it, const char *name, double hi,
                     const char *range, double *v, dl_err *err)
{
    if (!cJSON_IsNumber(it) || it->valuedouble != floor(it->valuedouble)
        || it->valuedouble < 0 || it->valuedouble > hi)
        return dl_err_set(err, DL_EINPUT,
                          "options.%s: expected an integer in %s", name,
                          range);
    *v = it->valuedouble;
    return DL_OK;
}

static int apply_option(const cJSON *it, dl_options *o, unsigned *seen,
                        dl_err *err)
{
    const char *key = it->string != NULL ? it->string : "";
    int k = 0;
    while (k < N_OPTIONS && strcmp(key, OPTION_NAMES[k]) != 0)
        k++;
    if (k == N_OPTIONS) {
        char e[ECHO_CAP + 4];
        echo(key, strlen(key), e);
        return dl_err_set(err, DL_EINPUT, "options.%s: unknown option "
                          "(known: max_impact, target_dihedral, time_limit,"
                          " seed, threads, peel, snap_box, pass)", e);
    }
    if (*seen & (1u << k))
        return dl_err_set(err, DL_EINPUT, "options.%s: duplicate key", key);
    *seen |= 1u << k;
    double v = 0;
    int rc = DL_OK;
    switch (k) {
    case 0: rc = opt_number(it, key, &o->max_impact, err); break;
    case 1: rc = opt_number(it, key, &o->target_dihedral, err); break;
    case 2: rc = opt_number(it, key, &o->time_limit, err); break;
    case 3:
        rc = opt_count(it, key, 9007199254740992.0, "[0, 2^53]", &v, err);
        o->seed = (uint64_t)v;
        break;
    case 4:
        rc = opt_count(it, key, INT_MAX, "[0, 2147483647]", &v, err);
        o->threads = (int)v;
        break;
    default:
        if (!cJSON_IsBool(it))
            return dl_err_set(err, DL_EINPUT,
                              "options.%s: expected true or false", key);
        int on = cJSON_IsTrue(it) ? 1 : 0;
        if (k == 5)
            o->peel = on;
        else if (k == 6)
            o->snap_box = on;
        else
            o->pass = on;
    }
    return rc;
}

static int apply_options(const cJSON *obj, dl_options *o, dl_err *err)
{
    if (!cJSON_IsObject(obj))
        return dl_err_set(err, DL_EINPUT, "options: expected an object");
    unsigned seen = 0;
    for (const cJSON *it = obj->child; it != NULL; it = it->next) {
        int rc = apply_option(it, o, &seen, err);
        if (rc != DL_OK)
            return rc;
    }
    return DL_OK;
}

static int apply_box(const cJSON *arr, double box[3], dl_err *err)
{
    if (!cJSON_IsArray(arr) || cJSON_GetArraySize(arr) != 3)
        return dl_err_set(err, DL_EINPUT,
                          "box: expected an array of 3 numbers");
    int j = 0;
    for (const cJSON *it = arr->child; it != NULL; it = it->next, j++) {
        if (!cJSON_IsNumber(it))
            return dl_err_set(err, DL_EINPUT, "box[%d]: not a number", j);
        double v = it->valuedouble;
        if (!isfinite(v) || v <= 0)
            return dl_err_set(err, DL_EINPUT,
                              "box[%d] = %.17g: must be a positive finite "
                              "number", j, v);
        box[j] = v;
    }
    return DL_OK;
}

/* Parses one kept span with cJSON and applies it. */
static int small_value(const scan *sc, const span *sp, int which,
                       dlj_doc *doc)
{
    if (!sp->present)
        return DL_OK;
    cJSON *v = cJSON_ParseWithLength(sc->s + sp->start, sp->end - sp->start);
    if (v == NULL)  /* the syntax is already checked: only memory fails */
        return dl_err_set(sc->err, DL_ENOMEM, "out of memory parsing JSON");
    int rc = DL_OK;
    if (which == 0) {
        if (!cJSON_IsBool(v))
            rc = dl_err_set(sc->err, DL_EINPUT,
                            "periodic: expected true or false");
        doc->mesh.periodic = cJSON_IsTrue(v) ? 1 : 0;
    } else if (which == 1) {
        rc = apply_box(v, doc->mesh.box, sc->err);
    } else {
        rc = apply_options(v, &doc->opt, sc->err);
    }
    cJSON_Delete(v);
    return rc;
}

/* Moves the arrays into doc and checks that they fit together. */
static int assemble(scan *sc, parse_state *st, dlj_doc *doc)
{
    dl_mesh *m = &doc->mesh;
    if (!st->pts.present)
        return dl_err_set(sc->err, DL_EINPUT, "points: missing");
    m->xyz = st->pts.p;
    m->np = (int32_t)st->pts.items;
    st->pts.p = NULL;
    doc->has_tets = st->tets.present;
    m->tet = st->tets.p;
    m->nt = (int32_t)st->tets.items;
    st->tets.p = NULL;
    m->offset = st->offs.p;
    st->offs.p = NULL;
    if (st->offs.present && !st->tets.present)
        return dl_err_set(sc->err, DL_EINPUT,
                          "offsets: present without tetrahedra");
    if (st->offs.present && !m->periodic)
        return dl_err_set(sc->err, DL_EINPUT,
                          "offsets: only allowed when periodic is true");
    if (st->tets.present && m->periodic && !st->offs.present)
        return dl_err_set(sc->err, DL_EINPUT, "offsets: missing (a periodic "
                          "mesh needs an offset vector per vertex)");
    if (st->offs.present && st->offs.items != st->tets.items)
        return dl_err_set(sc->err, DL_EINPUT,
                          "offsets has %zu entries, tetrahedra has %zu",
                          st->offs.items, st->tets.items);
    if (m->periodic && m->nt > 0 && m->offset == NULL)
        return dl_err_set(sc->err, DL_ENOMEM, "out of memory");
    return DL_OK;
}

int dlj_parse(const char *text, size_t len, dlj_doc *doc, dl_err *err)
{
    memset(doc, 0, sizeof *doc);
    dl_options_default(&doc->opt);
    doc->mesh.box[0] = doc->mesh.box[1] = doc->mesh.box[2] = 1.0;
    scan sc = {text, len, 0, 0, err};
    parse_state st;
    memset(&st, 0, sizeof st);
    int rc = read_top(&sc, &st);
    if (rc == DL_OK)
        rc = small_value(&sc, &st.periodic, 0, doc);
    if (rc == DL_OK)
        rc = small_value(&sc, &st.box, 1, doc);
    if (rc == DL_OK)
        rc = small_value(&sc, &st.options, 2, doc);
    if (rc == DL_OK)
        rc = assemble(&sc, &st, doc);
    free(st.pts.p);
    free(st.tets.p);
    free(st.offs.p);
    if (rc != DL_OK) {
        dlj_doc_free(doc);
        return rc;
    }
    doc->opt.periodic = doc->mesh.periodic;
    memcpy(doc->opt.box, doc->mesh.box, sizeof doc->opt.box);
    return DL_OK;
}

int dlj_read_json_file(const char *path, dlj_doc *doc, dl_err *err)
{
    char *buf;
    size_t len;
    memset(doc, 0, sizeof *doc);
    int rc = dlj_read_all(path, &buf, &len, err);
    if (rc != DL_OK)
        return rc;
    rc = dlj_parse(buf, len, doc, err);
    free(buf);
    return rc;
}

/* dl_options_validate, its message given the option's JSON path
 * ("options.max_impact = 0.7: ..."), which the service reports. */
static int validate_options(const dl_options *o, dl_err *err)
{
    dl_err e = {DL_OK, ""};
    int rc = dl_options_validate(o, &e);
    if (rc == DL_OK)
        return DL_OK;
    for (int k = 0; k < N_OPTIONS; k++) {
        size_t n = strlen(OPTION_NAMES[k]);
        if (strncmp(e.msg, OPTION_NAMES[k], n) == 0
            && (e.msg[n] == ' ' || e.msg[n] == ':'))
            return dl_err_set(err, rc, "options.%s", e.msg);
    }
    return dl_err_set(err, rc, "%s", e.msg);
}

int dlj_doc_validate(const dlj_doc *doc, dl_err *err)
{
    const dl_mesh *m = &doc->mesh;
    int rc = validate_options(&doc->opt, err);
    if (rc == DL_OK)
        rc = dl_validate_points(m->xyz, m->np, m->periodic, m->box, err);
    if (rc == DL_OK && doc->has_tets)
        rc = dl_mesh_validate(m, err);
    return rc;
}

int dlj_is_syntax_error(const dl_err *err)
{
    return err != NULL && err->code == DL_EINPUT
        && strncmp(err->msg, "malformed JSON", 14) == 0;
}

void dlj_doc_free(dlj_doc *doc)
{
    if (doc == NULL)
        return;
    dl_mesh_free(&doc->mesh);
    memset(doc, 0, sizeof *doc);
}
