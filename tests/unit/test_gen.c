/* test_gen.c: deterministic point generators (gen.h), and the Hilbert keys
 * that order points for the engine (order.h). Oracles: brute-force nearest
 * cubes, brute-force and cell-grid distances of our own, and counting;
 * nothing here knows the generators' internal radius. The keys are checked
 * bit for bit against Skilling's loops written out plainly. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gen.h"
#include "order.h"
#include "testhelp.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int gen(dl_gen_kind kind, int64_t n, double jitter, int periodic,
               uint64_t seed, double **xyz, int32_t *np)
{
    dl_err err = { 0 };
    int rc = dl_gen_points(kind, n, jitter, periodic, seed, xyz, np, &err);
    CHECK(rc == DL_OK, "gen kind %d n %lld: %s", (int)kind, (long long)n,
          err.msg);
    return rc;
}

static void test_parse(void)
{
    static const char *names[] = { "grid", "jittered", "poisson", "uniform",
                                   "box" };
    static const dl_gen_kind kinds[] = { DL_GEN_GRID, DL_GEN_JITTERED,
                                         DL_GEN_POISSON, DL_GEN_UNIFORM,
                                         DL_GEN_BOX };
    for (int i = 0; i < 5; i++) {
        dl_gen_kind k = (dl_gen_kind)-1;
        CHECK(dl_gen_kind_parse(names[i], &k, NULL) == DL_OK && k == kinds[i],
              "parse %s", names[i]);
    }
    const char *bad[] = { "Grid", "", "poisson ", "gridx", "blue-noise" };
    for (int i = 0; i < 5; i++) {
        dl_err err = { 0 };
        dl_gen_kind k;
        CHECK(dl_gen_kind_parse(bad[i], &k, &err) == DL_EINPUT
              && err.code == DL_EINPUT && strstr(err.msg, "unknown") != NULL,
              "parse '%s': %s", bad[i], err.msg);
    }
    dl_err err = { 0 };
    dl_gen_kind k;
    CHECK(dl_gen_kind_parse(NULL, &k, &err) == DL_EINPUT, "parse NULL");
}

static void expect_input_error(dl_gen_kind kind, int64_t n, double jitter,
                               const char *word)
{
    dl_err err = { 0 };
    double *xyz = (double *)&err; /* must be reset to NULL */
    int32_t np = 77;
    int rc = dl_gen_points(kind, n, jitter, 0, 1, &xyz, &np, &err);
    CHECK(rc == DL_EINPUT && err.code == DL_EINPUT
          && strstr(err.msg, word) != NULL && xyz == NULL && np == 0,
          "kind %d n %lld jitter %g: rc %d msg '%s'", (int)kind,
          (long long)n, jitter, rc, err.msg);
}

static void test_bad_args(void)
{
    expect_input_error(DL_GEN_UNIFORM, 0, 0.3, "n = 0");
    expect_input_error(DL_GEN_POISSON, -5, 0.3, "n = -5");
    expect_input_error(DL_GEN_GRID, (int64_t)1 << 31, 0.3, "n = ");
    expect_input_error(DL_GEN_JITTERED, 100, 0.7, "jitter = 0.69999");
    expect_input_error(DL_GEN_JITTERED, 100, -0.1, "jitter");
    expect_input_error(DL_GEN_JITTERED, 100, NAN, "jitter");
    expect_input_error((dl_gen_kind)99, 100, 0.3, "kind");
    expect_input_error(DL_GEN_BOX, 100, 0.6, "jitter");
}

/* box: (k+1)^3 points in [0,1]^3, each face of the cube holding exactly
 * (k+1)^2 of them (coordinates exactly 0 or 1), the rest strictly inside
 * and within the jitter of their grid point; periodic refused. */
static void test_box(void)
{
    double *x = NULL;
    int32_t np = 0;
    if (gen(DL_GEN_BOX, 1000, 0.3, 0, 4, &x, &np))
        return;
    CHECK(np == 1000, "box 1000: %d points", (int)np);
    long on[3][2] = {{0, 0}, {0, 0}, {0, 0}}, bad = 0;
    for (int32_t i = 0; i < np; i++)
        for (int a = 0; a < 3; a++) {
            double c = x[3 * i + a];
            on[a][0] += c == 0.0;
            on[a][1] += c == 1.0;
            double g = c * 9, off = g - floor(g + 0.5);
            bad += !(c >= 0 && c <= 1) || fabs(off) > 0.3 + 1e-12;
        }
    for (int a = 0; a < 3; a++)
        CHECK(on[a][0] == 100 && on[a][1] == 100, "box axis %d: %ld at 0, "
              "%ld at 1, want 100", a, on[a][0], on[a][1]);
    CHECK(bad == 0, "box: %ld coordinates off the jittered grid", bad);
    free(x);
    dl_err err = { 0 };
    CHECK(dl_gen_points(DL_GEN_BOX, 1000, 0.3, 1, 4, &x, &np, &err)
          == DL_EINPUT && strstr(err.msg, "bounded") != NULL && x == NULL,
          "periodic box: %s", err.msg);
}

/* The k with k^3 closest to n, by search. */
static int64_t brute_cube(int64_t n)
{
    int64_t best = 1;
    for (int64_t k = 1; (k - 1) * (k - 1) * (k - 1) <= n; k++)
        if (llabs(k * k * k - n) < llabs(best * best * best - n))
            best = k;
    return best;
}

/* Each point's cell along one axis (a point moved by at most half a cell
 * stays in its own), and its offset from the cell centre in cells. */
static int64_t cell_of(double x, int64_t k, double *dev)
{
    double t = x * (double)k;
    int64_t c = (int64_t)floor(t);
    c = c >= k ? k - 1 : c;
    *dev = t - 0.5 - (double)c;
    return c;
}

static void check_grid_like(const double *xyz, int32_t np, int64_t k,
                            double jitter, int periodic, const char *what)
{
    CHECK(np == k * k * k, "%s: %d points, want %lld", what, (int)np,
          (long long)(k * k * k));
    char *seen = calloc((size_t)(k * k * k), 1);
    int64_t bad_dev = 0, dup = 0, out = 0;
    double maxdev = 0;
    for (int32_t p = 0; p < np; p++) {
        int64_t c[3];
        for (int j = 0; j < 3; j++) {
            double x = xyz[3 * (int64_t)p + j], dev;
            if (periodic ? !(x >= 0.0 && x < 1.0 && !signbit(x))
                         : !(x >= 0.0 && x <= 1.0))
                out++;
            c[j] = cell_of(x, k, &dev);
            if (c[j] < 0 || c[j] >= k)
                c[j] = 0, out++;
            if (fabs(dev) > jitter * (1 + 1e-9) + 1e-9)
                bad_dev++;
            maxdev = fabs(dev) > maxdev ? fabs(dev) : maxdev;
        }
        int64_t id = (c[2] * k + c[1]) * k + c[0];
        if (seen[id]++)
            dup++;
    }
    CHECK(out == 0, "%s: %lld coordinates out of range", what,
          (long long)out);
    CHECK(bad_dev == 0, "%s: %lld displacements beyond jitter %g", what,
          (long long)bad_dev, jitter);
    CHECK(dup == 0, "%s: %lld cells hit twice", what, (long long)dup);
    if (jitter > 0 && np >= 1000)
        CHECK(maxdev > 0.9 * jitter, "%s: largest displacement %g of %g",
              what, maxdev, jitter);
    free(seen);
}

static void test_grid(void)
{
    const int64_t ns[] = { 1, 2, 7, 8, 9, 27, 63, 64, 1000, 1001, 1400,
                           1500, 4913 };
    for (int i = 0; i < (int)(sizeof ns / sizeof ns[0]); i++) {
        double *xyz;
        int32_t np;
        if (gen(DL_GEN_GRID, ns[i], 0.3, 0, 1, &xyz, &np) != DL_OK)
            continue;
        int64_t k = brute_cube(ns[i]);
        char what[48];
        snprintf(what, sizeof what, "grid n=%lld", (long long)ns[i]);
        check_grid_like(xyz, np, k, 0.0, 0, what);
        /* centres exactly: (i + 0.5) / k */
        int64_t inexact = 0;
        for (int64_t q = 0; q < 3 * (int64_t)np; q++) {
            double t = xyz[q] * (double)k - 0.5;
            inexact += xyz[q] != (floor(t + 0.5) + 0.5) / (double)k;
        }
        CHECK(inexact == 0, "%s: %lld coordinates off centre", what,
              (long long)inexact);
        free(xyz);
    }
}

static void test_jittered(void)
{
    const double jit[] = { 0.0, 0.3, 0.5 };
    for (int per = 0; per <= 1; per++)
        for (int i = 0; i < 3; i++) {
            double *xyz;
            int32_t np;
            if (gen(DL_GEN_JITTERED, 3375, jit[i], per, 42, &xyz, &np))
                continue;
            char what[64];
            snprintf(what, sizeof what, "jittered %g %s", jit[i],
                     per ? "periodic" : "bounded");
            check_grid_like(xyz, np, 15, jit[i], per, what);
            double mean = 0;
            for (int64_t q = 0; q < 3 * (int64_t)np; q++)
                mean += xyz[q] * 15.0 - 0.5 - floor(xyz[q] * 15.0);
            mean /= 3.0 * np;
            CHECK(fabs(mean) < 0.05, "%s: mean displacement %g cells", what,
                  mean);
            free(xyz);
        }
    /* a large periodic set at the widest jitter stays strictly below 1 */
    double *xyz;
    int32_t np;
    if (gen(DL_GEN_JITTERED, 216000, 0.5, 1, 7, &xyz, &np) == DL_OK) {
        check_grid_like(xyz, np, 60, 0.5, 1, "jittered 0.5 periodic 60^3");
        free(xyz);
    }
}

static void test_uniform(void)
{
    for (int per = 0; per <= 1; per++) {
        double *xyz;
        int32_t np;
        if (gen(DL_GEN_UNIFORM, 100000, 0.3, per, 3, &xyz, &np))
            continue;
        CHECK(np == 100000, "uniform: %d points", (int)np);
        int64_t out = 0, oct[8] = { 0 };
        double mean = 0;
        for (int32_t p = 0; p < np; p++) {
            int o = 0;
            for (int j = 0; j < 3; j++) {
                double x = xyz[3 * (int64_t)p + j];
                out += !(x >= 0.0 && x < 1.0);
                mean += x;
                o |= (x >= 0.5) << j;
            }
            oct[o]++;
        }
        CHECK(out == 0, "uniform: %lld out of [0, 1)", (long long)out);
        CHECK(fabs(mean / (3.0 * np) - 0.5) < 0.005, "uniform mean %g",
              mean / (3.0 * np));
        for (int o = 0; o < 8; o++)
            CHECK(llabs(oct[o] - np / 8) < 600, "octant %d holds %lld", o,
                  (long long)oct[o]);
        free(xyz);
    }
}

static void test_determinism(void)
{
    const dl_gen_kind kinds[] = { DL_GEN_GRID, DL_GEN_JITTERED,
                                  DL_GEN_POISSON, DL_GEN_UNIFORM,
                                  DL_GEN_BOX };
    for (int i = 0; i < 5; i++)
        for (int per = 0; per <= (kinds[i] != DL_GEN_BOX); per++) {
            double *a, *b, *c;
            int32_t na, nb, nc;
            if (gen(kinds[i], 3000, 0.3, per, 11, &a, &na))
                continue;
            if (gen(kinds[i], 3000, 0.3, per, 11, &b, &nb)) {
                free(a);
                continue;
            }
            if (gen(kinds[i], 3000, 0.3, per, 12, &c, &nc)) {
                free(a);
                free(b);
                continue;
            }
            CHECK(na == nb && memcmp(a, b, 3 * sizeof *a * (size_t)na) == 0,
                  "kind %d periodic %d: same seed, different points", i, per);
            int same = na == nc
                       && memcmp(a, c, 3 * sizeof *a * (size_t)na) == 0;
            if (kinds[i] == DL_GEN_GRID)
                CHECK(same, "grid depends on the seed");
            else
                CHECK(!same, "kind %d periodic %d: seeds 11 and 12 give the "
                      "same points", i, per);
            free(a);
            free(b);
            free(c);
        }
}

/* A cell grid of the points for nearest-point queries (cells of side
 * >= reach, so the 27 cells around a query hold every point within reach). */
typedef struct nn {
    const double *xyz;
    int periodic, g;
    int32_t *head, *next;
} nn;

static int nn_cell(const nn *t, double x)
{
    int c = (int)floor(x * t->g);
    return c < 0 ? 0 : c >= t->g ? t->g - 1 : c;
}

static void nn_build(nn *t, const double *xyz, int32_t np, int periodic,
                     double reach)
{
    t->xyz = xyz;
    t->periodic = periodic;
    t->g = (int)floor(1.0 / reach);
    t->g = t->g < 1 ? 1 : t->g > 200 ? 200 : t->g;
    t->head = malloc(sizeof *t->head * (size_t)t->g * t->g * t->g);
    t->next = malloc(sizeof *t->next * (size_t)np);
    for (int i = 0; i < t->g * t->g * t->g; i++)
        t->head[i] = -1;
    for (int32_t p = 0; p < np; p++) {
        const double *x = xyz + 3 * (int64_t)p;
        int id = (nn_cell(t, x[2]) * t->g + nn_cell(t, x[1])) * t->g
                 + nn_cell(t, x[0]);
        t->next[p] = t->head[id];
        t->head[id] = p;
    }
}

static double pair_d2(const double *a, const double *b, int periodic)
{
    double s = 0;
    for (int j = 0; j < 3; j++) {
        double d = a[j] - b[j];
        if (periodic)
            d -= round(d);
        s += d * d;
    }
    return s;
}

/* Distance from q to the nearest point other than skip (within reach of
 * the grid; returns 1e9 when none is that close). */
static double nn_query(const nn *t, const double *q, int32_t skip)
{
    double best = 1e18;
    int c[3] = { nn_cell(t, q[0]), nn_cell(t, q[1]), nn_cell(t, q[2]) };
    for (int dz = -1; dz <= 1; dz++)
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++) {
                int u[3] = { c[0] + dx, c[1] + dy, c[2] + dz }, ok = 1;
                for (int j = 0; j < 3; j++) {
                    if (t->periodic)
                        u[j] = (u[j] + t->g) % t->g;
                    else if (u[j] < 0 || u[j] >= t->g)
                        ok = 0;
                }
                if (!ok)
                    continue;
                for (int32_t p = t->head[(u[2] * t->g + u[1]) * t->g + u[0]];
                     p >= 0; p = t->next[p]) {
                    if (p == skip)
                        continue;
                    double d2 = pair_d2(q, t->xyz + 3 * (int64_t)p,
                                        t->periodic);
                    best = d2 < best ? d2 : best;
                }
            }
    return sqrt(best);
}

static void nn_free(nn *t)
{
    free(t->head);
    free(t->next);
}

static double brute_min_dist(const double *xyz, int32_t np, int periodic)
{
    double best = 1e18;
    for (int32_t a = 0; a < np; a++)
        for (int32_t b = a + 1; b < np; b++) {
            double d2 = pair_d2(xyz + 3 * (int64_t)a, xyz + 3 * (int64_t)b,
                                periodic);
            best = d2 < best ? d2 : best;
        }
    return sqrt(best);
}

static void check_range(const double *xyz, int32_t np, int periodic,
                        const char *what)
{
    int64_t out = 0;
    for (int64_t q = 0; q < 3 * (int64_t)np; q++) {
        double x = xyz[q];
        out += periodic ? !(x >= 0.0 && x < 1.0 && !signbit(x))
                        : !(x >= 0.0 && x <= 1.0);
    }
    CHECK(out == 0, "%s: %lld coordinates out of range", what,
          (long long)out);
}

/* Well spaced: the closest pair is a fair fraction of the mean spacing,
 * and almost no location is much farther than that from the set (the
 * sampler leaves no room for another disk, save tiny voids). */
static void check_poisson(int64_t n, int periodic, int brute)
{
    double *xyz;
    int32_t np;
    char what[64];
    snprintf(what, sizeof what, "poisson n=%lld %s", (long long)n,
             periodic ? "periodic" : "bounded");
    if (gen(DL_GEN_POISSON, n, 0.3, periodic, 5, &xyz, &np))
        return;
    CHECK(np <= n && np >= 0.95 * (double)n, "%s: %d points", what, (int)np);
    check_range(xyz, np, periodic, what);
    double spacing = cbrt(1.0 / (double)n), dmin;
    nn t;
    nn_build(&t, xyz, np, periodic, 2.0 * spacing);
    if (brute) {
        dmin = brute_min_dist(xyz, np, periodic);
    } else {
        dmin = 1e18;
        for (int32_t p = 0; p < np; p++) {
            double d = nn_query(&t, xyz + 3 * (int64_t)p, p);
            dmin = d < dmin ? d : dmin;
        }
    }
    CHECK(dmin >= 0.8 * spacing, "%s: closest pair %g, spacing %g", what,
          dmin, spacing);
    uint64_t s = 99;
    int probes = 20000, far = 0;
    double worst = 0;
    for (int k = 0; k < probes; k++) {
        double q[3];
        for (int j = 0; j < 3; j++) {
            s = s * 6364136223846793005ULL + 1442695040888963407ULL;
            q[j] = (double)(s >> 11) * 0x1p-53;
        }
        double d = nn_query(&t, q, -1) / dmin;
        far += d > 1.05;
        worst = d > worst ? d : worst;
    }
    CHECK(far <= probes / 100, "%s: %d of %d probes farther than 1.05 "
          "dmin", what, far, probes);
    CHECK(worst <= 1.3, "%s: a probe %g dmin away from every point", what,
          worst);
    nn_free(&t);
    free(xyz);
}

static void test_poisson(void)
{
    check_poisson(2000, 0, 1);
    check_poisson(2000, 1, 1);
    check_poisson(test_fast() ? 20000 : 100000, 0, 0);
    check_poisson(test_fast() ? 20000 : 100000, 1, 0);
    /* small requests still give a usable set */
    for (int64_t n = 4; n <= 64; n *= 2) {
        double *xyz;
        int32_t np;
        if (gen(DL_GEN_POISSON, n, 0.3, 1, 1, &xyz, &np) == DL_OK) {
            CHECK(np >= 1 && np <= n, "poisson n=%lld: %d points",
                  (long long)n, (int)np);
            check_range(xyz, np, 1, "small poisson");
            free(xyz);
        }
    }
    /* periodic sets wrap: as many points hug one face as the opposite */
    double *xyz;
    int32_t np;
    if (gen(DL_GEN_POISSON, 20000, 0.3, 1, 8, &xyz, &np) == DL_OK) {
        int lo = 0, hi = 0;
        for (int32_t p = 0; p < np; p++) {
            lo += xyz[3 * (int64_t)p] < 0.02;
            hi += xyz[3 * (int64_t)p] >= 0.98;
        }
        CHECK(abs(lo - hi) < 120 && lo > 250, "periodic faces: %d near 0, "
              "%d near 1", lo, hi);
        free(xyz);
    }
}

/* The Hilbert key as first written: Skilling's AxesToTranspose and Gray
 * encoding as plain loops, then a bit-by-bit interleave. The library's
 * branch-free version must give exactly these keys, since they fix the
 * insertion order and so every output bit. */
static uint64_t ref_hilbert_key(const double p[3], const double lo[3],
                                const double hi[3])
{
    enum { BITS = 16 };
    uint32_t x[3];
    for (int j = 0; j < 3; j++) {
        double ext = hi[j] - lo[j];
        double u = ext > 0 ? (p[j] - lo[j]) / ext : 0.0;
        if (u < 0) u = 0;
        if (u > 1) u = 1;
        x[j] = (uint32_t)(u * ((1u << BITS) - 1));
    }
    for (uint32_t q = 1u << (BITS - 1); q > 1; q >>= 1) {
        uint32_t pm = q - 1;
        for (int i = 0; i < 3; i++) {
            if (x[i] & q) {
                x[0] ^= pm;
            } else {
                uint32_t t = (x[0] ^ x[i]) & pm;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
    }
    x[1] ^= x[0];
    x[2] ^= x[1];
    uint32_t t = 0;
    for (uint32_t q = 1u << (BITS - 1); q > 1; q >>= 1)
        if (x[2] & q)
            t ^= q - 1;
    for (int i = 0; i < 3; i++)
        x[i] ^= t;
    uint64_t key = 0;
    for (int b = BITS - 1; b >= 0; b--)
        for (int i = 0; i < 3; i++)
            key = (key << 1) | ((x[i] >> b) & 1u);
    return key;
}

static double unit(uint64_t *s)
{
    return (double)(dl_order_rand(s) >> 11) * 0x1.0p-53;
}

/* Counts the points whose key differs from the reference (reports the
 * first). */
static int key_mismatch(const double p[3], const double lo[3],
                        const double hi[3], int *bad)
{
    uint64_t k = dl_order_hilbert_key(p, lo, hi),
             r = ref_hilbert_key(p, lo, hi);
    if (k != r && (*bad)++ == 0)
        fprintf(stderr, "hilbert key (%.17g %.17g %.17g): %llx, want %llx\n",
                p[0], p[1], p[2], (unsigned long long)k,
                (unsigned long long)r);
    return k != r;
}

/* Random points in random boxes, some outside (clamped); then the box's
 * corners, faces and every 16-bit level on each axis. */
static void test_hilbert_key(void)
{
    uint64_t s = 11;
    int bad = 0, n = 0;
    for (int k = 0; k < 1000000; k++, n++) {
        double lo[3], hi[3], p[3];
        for (int j = 0; j < 3; j++) {
            lo[j] = unit(&s) * 4 - 2;
            hi[j] = lo[j] + unit(&s) * 3;
            p[j] = lo[j] + (unit(&s) * 1.2 - 0.1) * (hi[j] - lo[j]);
        }
        key_mismatch(p, lo, hi, &bad);
    }
    const double lo[3] = {-1, 0, 0.25}, hi[3] = {1, 1, 0.75};
    for (int c = 0; c < 27; c++, n++) { /* corners, edge and face centres */
        double p[3];
        for (int j = 0, d = c; j < 3; j++, d /= 3)
            p[j] = lo[j] + 0.5 * (d % 3) * (hi[j] - lo[j]);
        key_mismatch(p, lo, hi, &bad);
    }
    for (int v = 0; v < 65536; v++, n++) { /* each level, on a face */
        double u = v / 65535.0;
        double p[3] = {lo[0] + u * 2, u, hi[2] - u * 0.5};
        key_mismatch(p, lo, hi, &bad);
        double q[3] = {hi[0], 1 - u, lo[2] + u * 0.5};
        key_mismatch(q, lo, hi, &bad);
    }
    for (int k = 0; k < 10000; k++, n++) { /* lo == hi on some axes */
        double dlo[3], dhi[3], p[3];
        for (int j = 0; j < 3; j++) {
            dlo[j] = unit(&s);
            dhi[j] = (k >> j) & 1 ? dlo[j] : dlo[j] + unit(&s);
            p[j] = dlo[j] + unit(&s) * (dhi[j] - dlo[j]);
        }
        key_mismatch(p, dlo, dhi, &bad);
    }
    CHECK(bad == 0, "%d of %d hilbert keys differ from the reference", bad,
          n);
}

/* Points on a coarse lattice, many on the same site: their keys tie, and
 * ties are where a sort can lose the order it must keep. */
static double *lattice_points(int32_t n, uint64_t seed)
{
    double *x = malloc((size_t)n * 3 * sizeof *x);
    for (int32_t i = 0; x != NULL && i < 3 * n; i++)
        x[i] = (double)(dl_order_rand(&seed) % 37) / 36.0;
    return x;
}

typedef struct ref_keyed {
    uint64_t key;
    int32_t idx;
} ref_keyed;

static int cmp_ref(const void *a, const void *b)
{
    const ref_keyed *x = a, *y = b;
    if (x->key != y->key)
        return x->key < y->key ? -1 : 1;
    return (x->idx > y->idx) - (x->idx < y->idx);
}

/* Is order a permutation of 0..n-1? */
static int permutation(const int32_t *order, int32_t n)
{
    char *seen = calloc((size_t)n, 1);
    int ok = seen != NULL;
    for (int32_t i = 0; ok && i < n; i++) {
        ok = order[i] >= 0 && order[i] < n && !seen[order[i]];
        if (ok)
            seen[order[i]] = 1;
    }
    free(seen);
    return ok;
}

/* The Hilbert order against qsort of (key, index); BRIO's rounds each
 * sorted by key, one thread against two (the sort runs on two from 65536
 * points up, in halves that must interleave as one scan). */
static void test_orders(void)
{
    const int32_t sizes[] = {3000, 70001, 300000};
    const double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    for (size_t z = 0; z < sizeof sizes / sizeof sizes[0]; z++) {
        int32_t n = sizes[z];
        double *x = lattice_points(n, 5 + z);
        int32_t *o1 = malloc((size_t)n * sizeof *o1);
        int32_t *o2 = malloc((size_t)n * sizeof *o2);
        ref_keyed *r = malloc((size_t)n * sizeof *r);
        if (x == NULL || o1 == NULL || o2 == NULL || r == NULL) {
            CHECK(0, "out of memory for %d points", (int)n);
            free(x), free(o1), free(o2), free(r);
            return;
        }
        for (int32_t i = 0; i < n; i++) { /* the lattice spans [0, 1] */
            r[i].key = dl_order_hilbert_key(x + 3 * (size_t)i, lo, hi);
            r[i].idx = i;
        }
        qsort(r, (size_t)n, sizeof *r, cmp_ref);
        for (int t = 1; t <= 2; t++) {
            CHECK(dl_order_hilbert(x, n, t, o1) == DL_OK, "hilbert %d", n);
            int32_t bad = 0;
            for (int32_t i = 0; i < n; i++)
                bad += o1[i] != r[i].idx;
            CHECK(bad == 0, "hilbert order of %d points with threads = %d: %d "
                  "places differ from qsort by (key, index)", (int)n, t,
                  (int)bad);
        }
        CHECK(dl_order_brio(x, n, 9, 1, o1) == DL_OK, "brio %d", (int)n);
        CHECK(dl_order_brio(x, n, 9, 2, o2) == DL_OK, "brio %d", (int)n);
        CHECK(permutation(o1, n), "brio of %d points: not a permutation",
              (int)n);
        CHECK(memcmp(o1, o2, (size_t)n * sizeof *o1) == 0,
              "brio of %d points: one thread and two differ", (int)n);
        int32_t unsorted = 0, rounds = 0;
        for (int32_t a = 0, b = dl_order_brio_end(n, 0); a < n;
             a = b, b = dl_order_brio_end(n, b), rounds++)
            for (int32_t i = a + 1; i < b; i++)
                unsorted += dl_order_hilbert_key(x + 3 * (size_t)o1[i - 1],
                                                 lo, hi) >
                            dl_order_hilbert_key(x + 3 * (size_t)o1[i], lo,
                                                 hi);
        CHECK(unsorted == 0 && rounds > (n > 2000),
              "brio of %d points: %d of its %d rounds' neighbours out of "
              "key order", (int)n, (int)unsorted, (int)rounds);
        CHECK(dl_order_brio(x, n, 10, 2, o2) == DL_OK &&
                  memcmp(o1, o2, (size_t)n * sizeof *o1) != 0,
              "brio of %d points: seeds 9 and 10 give the same order",
              (int)n);
        free(x), free(o1), free(o2), free(r);
    }
}

/* Prints the time of a large Poisson set (not asserted: the machine may be
 * shared); sanitizer builds time a smaller one. */
static void test_timing(void)
{
#if defined(__SANITIZE_ADDRESS__)
    const int64_t n = 200000;
#else
    const int64_t n = 1000000;
#endif
    if (test_fast())
        return;
    double *xyz;
    int32_t np;
    double t0 = now();
    clock_t c0 = clock();
    if (gen(DL_GEN_POISSON, n, 0.3, 1, 1, &xyz, &np) != DL_OK)
        return;
    printf("poisson %lld periodic: %d points in %.2f s (%.2f s cpu)\n",
           (long long)n, (int)np, now() - t0,
           (double)(clock() - c0) / CLOCKS_PER_SEC);
    free(xyz);
}

int main(void)
{
    test_parse();
    test_bad_args();
    test_grid();
    test_jittered();
    test_uniform();
    test_box();
    test_determinism();
    test_poisson();
    test_hilbert_key();
    test_orders();
    test_timing();
    TEST_REPORT("test_gen");
}
