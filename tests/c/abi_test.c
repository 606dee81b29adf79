/* The C ABI from C: every function with NULL, wrong lengths and NaN gets a status (no crash),
 * then the whole pipeline runs on the unit sphere. Written from include/digilap.h only. */
#include "digilap.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double PI = 3.14159265358979323846;
static int failures = 0;

#define CHECK(cond)                                                                   \
    do {                                                                              \
        if (!(cond)) {                                                                \
            fprintf(stderr, "%s:%d: check failed: %s (last error: %s)\n", __FILE__,   \
                    __LINE__, #cond, digilap_last_error());                           \
            failures++;                                                               \
        }                                                                             \
    } while (0)

/* Each expectation is also printed (call, status) for crates/digilap-capi/tests/abi.rs, which
 * checks that every status a function is seen to return is named in its header comment. */
#define EXPECT(call, status)                                                          \
    do {                                                                              \
        printf("status-check\t%s\t%s\n", #call, #status);                             \
        CHECK((call) == (status));                                                    \
    } while (0)

/* Writes `text` to `path`; returns 0 on success. */
static int write_text(const char *path, const char *text) {
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    size_t n = strlen(text);
    int ok = fwrite(text, 1, n, f) == n;
    return (fclose(f) == 0 && ok) ? 0 : -1;
}

static int sphere_fn(void *user, const double *p, double *value) {
    int *calls = (int *)user;
    (*calls)++;
    *value = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] - 1.0;
    return 0;
}

/* The vectorized sphere: counts its calls in calls[0] and its points in calls[1]. */
static int sphere_points_fn(void *user, const double *p, size_t count, double *values) {
    int *calls = (int *)user;
    calls[0]++;
    calls[1] += (int)count;
    for (size_t i = 0; i < count; i++) {
        const double *q = p + 3 * i;
        values[i] = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] - 1.0;
    }
    return 0;
}

static int failing_points_fn(void *user, const double *p, size_t count, double *values) {
    (void)user;
    (void)p;
    for (size_t i = 0; i < count; i++) values[i] = 0.0;
    return 5;
}

static int failing_fn(void *user, const double *p, double *value) {
    (void)user;
    (void)p;
    *value = 0.0;
    return 7;
}

/* Range of t² for t in [a, b]. */
static void square_range(double a, double b, double *lo, double *hi) {
    double qa = a * a, qb = b * b;
    *hi = qa > qb ? qa : qb;
    *lo = (a <= 0.0 && b >= 0.0) ? 0.0 : (qa < qb ? qa : qb);
}

/* An enclosure of sphere_fn over the box lo..hi (counted in the same int). */
static int sphere_interval(void *user, const double *lo, const double *hi, double *range) {
    int *calls = (int *)user;
    (*calls)++;
    range[0] = -1.0;
    range[1] = -1.0;
    for (int a = 0; a < 3; a++) {
        double l, h;
        square_range(lo[a], hi[a], &l, &h);
        range[0] += l;
        range[1] += h;
    }
    return 0;
}

/* Progress callbacks: record what the library reports; cancel at the k-th report (0: never). */
typedef struct {
    int calls;
    int cancel_at;
    double first, last;
    int monotone;
    char stage[64];
} progress_log;

static void put_be32(FILE *f, uint32_t v) {
    unsigned char b[4] = {(unsigned char)(v >> 24), (unsigned char)(v >> 16),
                          (unsigned char)(v >> 8), (unsigned char)v};
    fwrite(b, 1, 4, f);
}

/* An octahedron of radius r as FreeSurfer's binary triangle surface (big-endian). */
static int write_freesurfer_octahedron(const char *path, double r) {
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    static const char stamp[] = "\xff\xff\xfe" "created by abi_test\n\n";
    fwrite(stamp, 1, sizeof stamp - 1, f);
    put_be32(f, 6);
    put_be32(f, 8);
    const float v[18] = {(float)r, 0, 0, (float)-r, 0, 0, 0, (float)r, 0,
                         0, (float)-r, 0, 0, 0, (float)r, 0, 0, (float)-r};
    for (int i = 0; i < 18; i++) {
        uint32_t bits;
        memcpy(&bits, &v[i], 4);
        put_be32(f, bits);
    }
    const uint32_t t[24] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    for (int i = 0; i < 24; i++) put_be32(f, t[i]);
    return fclose(f);
}

static int record_progress(void *user, double fraction, const char *stage) {
    progress_log *log = (progress_log *)user;
    if (log->calls == 0) log->first = fraction;
    if (fraction < log->last) log->monotone = 0;
    log->last = fraction;
    snprintf(log->stage, sizeof log->stage, "%s", stage);
    log->calls++;
    return log->cancel_at != 0 && log->calls >= log->cancel_at;
}

int main(void) {
    const double nan = NAN;
    CHECK(strcmp(digilap_version(), DIGILAP_VERSION_STRING) == 0);
    CHECK(digilap_last_error() != NULL);

    /* ---- NULLs, wrong lengths, NaN: statuses, never a crash ---- */
    digilap_shape *shape = NULL;
    EXPECT(digilap_shape_from_spec(NULL, &shape), DIGILAP_NULL_POINTER);
    CHECK(strlen(digilap_last_error()) > 0);
    EXPECT(digilap_shape_from_spec("sphere", NULL), DIGILAP_NULL_POINTER);
    EXPECT(digilap_shape_from_spec("blob:x=1", &shape), DIGILAP_PARSE_ERROR);
    EXPECT(digilap_shape_from_spec("sphere:radius=-1", &shape), DIGILAP_INVALID_ARGUMENT);
    digilap_volume *volume = NULL;
    EXPECT(digilap_volume_from_shape(NULL, NULL, 0.1, &volume), DIGILAP_NULL_POINTER);
    EXPECT(digilap_volume_read_vol(NULL, NULL, &volume), DIGILAP_NULL_POINTER);
    EXPECT(digilap_volume_read_vol(NULL, "/nonexistent.vol", &volume), DIGILAP_IO_ERROR);
    double lo[3] = {-1, -1, -1}, hi[3] = {1, 1, 1};
    EXPECT(digilap_volume_from_function(NULL, NULL, lo, hi, 0.1, &volume), DIGILAP_NULL_POINTER);
    EXPECT(digilap_volume_from_function(sphere_fn, NULL, NULL, hi, 0.1, &volume),
           DIGILAP_NULL_POINTER);
    EXPECT(digilap_volume_from_function(failing_fn, NULL, lo, hi, 0.5, &volume),
           DIGILAP_CALLBACK_FAILED);
    int calls = 0;
    EXPECT(digilap_volume_from_function(sphere_fn, &calls, lo, hi, nan, &volume),
           DIGILAP_INVALID_ARGUMENT);
    unsigned char mask[8] = {0, 0, 0, 0, 0, 0, 0, 1};
    EXPECT(digilap_volume_from_mask(mask, 7, 2, 2, 2, 1.0, &volume), DIGILAP_WRONG_LENGTH);
    EXPECT(digilap_volume_from_mask(NULL, 8, 2, 2, 2, 1.0, &volume), DIGILAP_NULL_POINTER);
    EXPECT(digilap_volume_from_mask(mask, 8, 2, 2, 2, -1.0, &volume), DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_volume_from_mask(mask, 8, (size_t)1 << 40, (size_t)1 << 40, 2, 1.0, &volume),
           DIGILAP_TOO_LARGE);
    size_t dims[3], inside = 0, n = 0;
    EXPECT(digilap_volume_info(NULL, dims, &inside), DIGILAP_NULL_POINTER);
    digilap_surface *surface = NULL;
    EXPECT(digilap_surface_extract(NULL, NULL, DIGILAP_ADJACENCY_INTERIOR, &surface),
           DIGILAP_NULL_POINTER);
    EXPECT(digilap_surface_size(NULL, &n), DIGILAP_NULL_POINTER);
    EXPECT(digilap_surface_centroids(NULL, NULL, 0), DIGILAP_NULL_POINTER);
    EXPECT(digilap_surface_trivial_normals(NULL, NULL, 0), DIGILAP_NULL_POINTER);
    EXPECT(digilap_surface_adjacency(NULL, NULL, 0), DIGILAP_NULL_POINTER);
    digilap_mesh *mesh = NULL;
    EXPECT(digilap_mesh_from_surface(NULL, NULL, &mesh), DIGILAP_NULL_POINTER);
    EXPECT(digilap_mesh_size(NULL, &n, &n), DIGILAP_NULL_POINTER);
    EXPECT(digilap_mesh_vertices(NULL, NULL, 0), DIGILAP_NULL_POINTER);
    EXPECT(digilap_mesh_triangles(NULL, NULL, 0), DIGILAP_NULL_POINTER);
    digilap_normals *normals = NULL;
    EXPECT(digilap_normals_estimate(NULL, NULL, DIGILAP_NORMALS_TRIVIAL, 0, NULL, &normals),
           DIGILAP_NULL_POINTER);
    EXPECT(digilap_normals_from_array(NULL, NULL, 0, &normals), DIGILAP_NULL_POINTER);
    EXPECT(digilap_normals_copy(NULL, NULL, 0), DIGILAP_NULL_POINTER);
    digilap_measures *measures = NULL;
    EXPECT(digilap_measures_new(NULL, NULL, NULL, &measures), DIGILAP_NULL_POINTER);
    EXPECT(digilap_measures_copy(NULL, NULL, 0), DIGILAP_NULL_POINTER);
    digilap_operator_params params;
    EXPECT(digilap_operator_params_default(NULL, sizeof params), DIGILAP_NULL_POINTER);
    EXPECT(digilap_operator_params_default(&params, sizeof params), DIGILAP_OK);
    CHECK(params.struct_size == sizeof params && params.kind == DIGILAP_OP_HEAT);
    EXPECT(digilap_operator_params_default(&params, 4), DIGILAP_INVALID_ARGUMENT);
    CHECK(params.struct_size == sizeof params); /* untouched on failure */
    /* The thread's message, copied (hosts that read it on another thread). */
    {
        size_t needed = 0;
        char small[8], big[512];
        EXPECT(digilap_last_error_copy(NULL, 0, &needed), DIGILAP_BUFFER_TOO_SMALL);
        CHECK(needed == strlen(digilap_last_error()) + 1 && needed > 8);
        EXPECT(digilap_last_error_copy(small, sizeof small, NULL), DIGILAP_BUFFER_TOO_SMALL);
        CHECK(strlen(small) == 7 && strncmp(small, digilap_last_error(), 7) == 0);
        EXPECT(digilap_last_error_copy(big, sizeof big, &needed), DIGILAP_OK);
        CHECK(strcmp(big, digilap_last_error()) == 0 && strstr(big, "struct_size") != NULL);
    }
    digilap_operator *op = NULL;
    EXPECT(digilap_operator_new(NULL, NULL, NULL, NULL, NULL, &params, &op), DIGILAP_NULL_POINTER);
    EXPECT(digilap_operator_size(NULL, &n), DIGILAP_NULL_POINTER);
    EXPECT(digilap_operator_weights(NULL, NULL, 0), DIGILAP_NULL_POINTER);
    EXPECT(digilap_operator_time(NULL, NULL), DIGILAP_NULL_POINTER);
    EXPECT(digilap_operator_apply(NULL, NULL, NULL, 0, NULL, 0), DIGILAP_NULL_POINTER);
    EXPECT(digilap_operator_csr(NULL, NULL, 0, &n, NULL, 0, NULL, NULL, 0), DIGILAP_NULL_POINTER);
    EXPECT(digilap_diffusion_step(NULL, NULL, NULL, 0, 0.1, 1e-10, 10, NULL, 0, NULL),
           DIGILAP_NULL_POINTER);
    EXPECT(digilap_geodesic_distance(NULL, NULL, NULL, NULL, 0, 0, NULL, 0), DIGILAP_NULL_POINTER);
    digilap_eigenpairs *pairs = NULL;
    EXPECT(digilap_eigenpairs_compute(NULL, NULL, 3, 0, 1e-10, &pairs), DIGILAP_NULL_POINTER);
    EXPECT(digilap_eigenpairs_info(NULL, &n, &n, NULL), DIGILAP_NULL_POINTER);
    EXPECT(digilap_eigenpairs_values(NULL, NULL, 0), DIGILAP_NULL_POINTER);
    EXPECT(digilap_eigenpairs_vector(NULL, 0, NULL, 0), DIGILAP_NULL_POINTER);
    /* Freeing NULL is allowed. */
    digilap_shape_free(NULL);
    digilap_volume_free(NULL);
    digilap_surface_free(NULL);
    digilap_mesh_free(NULL);
    digilap_normals_free(NULL);
    digilap_measures_free(NULL);
    digilap_operator_free(NULL);
    digilap_eigenpairs_free(NULL);
    digilap_image_free(NULL);

    /* ---- the pipeline on the unit sphere ---- */
    EXPECT(digilap_shape_from_spec("sphere", &shape), DIGILAP_OK);
    EXPECT(digilap_volume_from_shape(NULL, shape, nan, &volume), DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_volume_from_shape(NULL, shape, 0.2, &volume), DIGILAP_OK);
    EXPECT(digilap_volume_info(volume, dims, &inside), DIGILAP_OK);
    /* The callback digitization gives the same voxels. */
    digilap_volume *by_callback = NULL;
    calls = 0;
    EXPECT(digilap_volume_from_function(sphere_fn, &calls, lo, hi, 0.2, &by_callback),
           DIGILAP_OK);
    size_t dims2[3], inside2 = 0;
    EXPECT(digilap_volume_info(by_callback, dims2, &inside2), DIGILAP_OK);
    CHECK(inside2 == inside && calls == (int)(dims2[0] * dims2[1] * dims2[2]));
    digilap_volume_free(by_callback);
    /* Vectorized: one call per row of x, the same voxels. */
    {
        int counts[2] = {0, 0};
        digilap_volume *by_rows = NULL;
        EXPECT(digilap_volume_from_points_function(NULL, NULL, counts, lo, hi, 0.2, &by_rows),
               DIGILAP_NULL_POINTER);
        EXPECT(digilap_volume_from_points_function(NULL, failing_points_fn, NULL, lo, hi, 0.2,
                                                   &by_rows),
               DIGILAP_CALLBACK_FAILED);
        EXPECT(digilap_volume_from_points_function(NULL, sphere_points_fn, counts, lo, hi, nan,
                                                   &by_rows),
               DIGILAP_INVALID_ARGUMENT);
        CHECK(by_rows == NULL);
        EXPECT(digilap_volume_from_points_function(NULL, sphere_points_fn, counts, lo, hi, 0.2,
                                                   &by_rows),
               DIGILAP_OK);
        size_t dims3[3], inside3 = 0;
        EXPECT(digilap_volume_info(by_rows, dims3, &inside3), DIGILAP_OK);
        CHECK(inside3 == inside);
        CHECK(counts[0] == (int)(dims3[1] * dims3[2]) && counts[1] == calls);
        digilap_volume_free(by_rows);
    }

    /* Enumerations are ints: unknown values are rejected, not undefined behaviour. */
    EXPECT(digilap_surface_extract(NULL, volume, 42, &surface), DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_surface_extract(NULL, volume, DIGILAP_ADJACENCY_INTERIOR, &surface), DIGILAP_OK);
    EXPECT(digilap_surface_size(surface, &n), DIGILAP_OK);
    CHECK(n == 438); /* the README's count at h = 0.2 */
    /* Straight into bricks: the same surfels, in the same order. */
    digilap_surface *bricked = NULL;
    EXPECT(digilap_surface_from_shape(NULL, NULL, 0.2, DIGILAP_ADJACENCY_INTERIOR, &bricked),
           DIGILAP_NULL_POINTER);
    EXPECT(digilap_surface_from_shape(NULL, shape, nan, DIGILAP_ADJACENCY_INTERIOR, &bricked),
           DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_surface_from_shape(NULL, shape, 0.2, 42, &bricked), DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_surface_from_shape(NULL, shape, 0.2, DIGILAP_ADJACENCY_INTERIOR, NULL),
           DIGILAP_NULL_POINTER);
    CHECK(bricked == NULL);
    EXPECT(digilap_surface_from_shape(NULL, shape, 0.2, DIGILAP_ADJACENCY_INTERIOR, &bricked),
           DIGILAP_OK);
    {
        size_t nb = 0;
        EXPECT(digilap_surface_size(bricked, &nb), DIGILAP_OK);
        CHECK(nb == n);
        double *a = calloc(3 * n, sizeof(double)), *b = calloc(3 * n, sizeof(double));
        EXPECT(digilap_surface_centroids(surface, a, 3 * n), DIGILAP_OK);
        EXPECT(digilap_surface_centroids(bricked, b, 3 * n), DIGILAP_OK);
        CHECK(memcmp(a, b, 3 * n * sizeof(double)) == 0);
        free(a);
        free(b);
    }
    digilap_surface_free(bricked);
    /* A caller's function by bricks, with and without its enclosure: the same surfels. */
    {
        digilap_surface *by_function = NULL;
        const double one_lo[3] = {-1, -1, -1}, one_hi[3] = {1, 1, 1};
        EXPECT(digilap_surface_from_function(NULL, NULL, NULL, NULL, one_lo, one_hi, 0.2,
                                             DIGILAP_ADJACENCY_INTERIOR, &by_function),
               DIGILAP_NULL_POINTER);
        EXPECT(digilap_surface_from_function(NULL, failing_fn, NULL, NULL, one_lo, one_hi, 0.2,
                                             DIGILAP_ADJACENCY_INTERIOR, &by_function),
               DIGILAP_CALLBACK_FAILED);
        EXPECT(digilap_surface_from_function(NULL, sphere_fn, sphere_interval, &calls, one_lo,
                                             one_hi, nan, DIGILAP_ADJACENCY_INTERIOR,
                                             &by_function),
               DIGILAP_INVALID_ARGUMENT);
        CHECK(by_function == NULL);
        double *a = calloc(3 * n, sizeof(double)), *b = calloc(3 * n, sizeof(double));
        EXPECT(digilap_surface_centroids(surface, a, 3 * n), DIGILAP_OK);
        int with_enclosure = 0;
        for (int pass = 0; pass < 2; pass++) {
            calls = 0;
            EXPECT(digilap_surface_from_function(NULL, sphere_fn,
                                                 pass == 0 ? sphere_interval : NULL, &calls,
                                                 one_lo, one_hi, 0.2,
                                                 DIGILAP_ADJACENCY_INTERIOR, &by_function),
                   DIGILAP_OK);
            size_t nf = 0;
            EXPECT(digilap_surface_size(by_function, &nf), DIGILAP_OK);
            CHECK(nf == n);
            EXPECT(digilap_surface_centroids(by_function, b, 3 * n), DIGILAP_OK);
            CHECK(memcmp(a, b, 3 * n * sizeof(double)) == 0);
            digilap_surface_free(by_function);
            by_function = NULL;
            if (pass == 0) {
                with_enclosure = calls;
            } else {
                /* Without the enclosure every voxel of the box is evaluated. */
                CHECK(calls == (int)(dims[0] * dims[1] * dims[2]));
                CHECK(with_enclosure < calls);
            }
        }
        /* Vectorized by bricks: batches of at most 64 points, the same surfels. */
        int counts[2] = {0, 0};
        EXPECT(digilap_surface_from_points_function(NULL, NULL, NULL, counts, one_lo, one_hi,
                                                    0.2, DIGILAP_ADJACENCY_INTERIOR,
                                                    &by_function),
               DIGILAP_NULL_POINTER);
        EXPECT(digilap_surface_from_points_function(NULL, failing_points_fn, NULL, NULL, one_lo,
                                                    one_hi, 0.2, DIGILAP_ADJACENCY_INTERIOR,
                                                    &by_function),
               DIGILAP_CALLBACK_FAILED);
        EXPECT(digilap_surface_from_points_function(NULL, sphere_points_fn, sphere_interval,
                                                    counts, one_lo, one_hi, 0.2, 42,
                                                    &by_function),
               DIGILAP_INVALID_ARGUMENT);
        CHECK(by_function == NULL);
        counts[0] = counts[1] = 0;
        EXPECT(digilap_surface_from_points_function(NULL, sphere_points_fn, NULL, counts, one_lo,
                                                    one_hi, 0.2, DIGILAP_ADJACENCY_INTERIOR,
                                                    &by_function),
               DIGILAP_OK);
        size_t nv = 0;
        EXPECT(digilap_surface_size(by_function, &nv), DIGILAP_OK);
        CHECK(nv == n);
        EXPECT(digilap_surface_centroids(by_function, b, 3 * n), DIGILAP_OK);
        CHECK(memcmp(a, b, 3 * n * sizeof(double)) == 0);
        /* Every voxel of the box once (no enclosure), in far fewer calls. */
        CHECK(counts[1] == (int)(dims[0] * dims[1] * dims[2]) && counts[0] * 8 < counts[1]);
        digilap_surface_free(by_function);
        free(a);
        free(b);
    }
    double *xyz = calloc(3 * n, sizeof(double));
    double *mu = calloc(n, sizeof(double));
    double *u = calloc(n, sizeof(double));
    double *lu = calloc(n, sizeof(double));
    uint32_t *adjacency = calloc(4 * n, sizeof(uint32_t));
    EXPECT(digilap_surface_centroids(surface, xyz, 3 * n - 1), DIGILAP_BUFFER_TOO_SMALL);
    EXPECT(digilap_surface_centroids(surface, NULL, 3 * n), DIGILAP_NULL_POINTER);
    EXPECT(digilap_surface_centroids(surface, xyz, 3 * n), DIGILAP_OK);
    EXPECT(digilap_surface_adjacency(surface, adjacency, 4 * n), DIGILAP_OK);
    for (size_t i = 0; i < 4 * n; i++) CHECK(adjacency[i] < n);

    EXPECT(digilap_mesh_from_surface(NULL, surface, &mesh), DIGILAP_OK);
    size_t vertices = 0, triangles = 0;
    EXPECT(digilap_mesh_size(mesh, &vertices, &triangles), DIGILAP_OK);
    CHECK(vertices == n && triangles == 872);
    uint32_t *tri = calloc(3 * triangles, sizeof(uint32_t));
    EXPECT(digilap_mesh_triangles(mesh, tri, 3 * triangles), DIGILAP_OK);
    free(tri);

    EXPECT(digilap_normals_estimate(NULL, surface, DIGILAP_NORMALS_EXACT, 0, NULL, &normals),
           DIGILAP_NULL_POINTER);
    EXPECT(digilap_normals_estimate(NULL, surface, -1, 0, NULL, &normals), DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_normals_estimate(NULL, surface, DIGILAP_NORMALS_II, nan, NULL, &normals),
           DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_normals_estimate(NULL, surface, DIGILAP_NORMALS_EXACT, 0, shape, &normals),
           DIGILAP_OK);
    EXPECT(digilap_measures_new(NULL, surface, normals, &measures), DIGILAP_OK);
    EXPECT(digilap_measures_copy(measures, mu, n), DIGILAP_OK);
    double area = 0;
    for (size_t i = 0; i < n; i++) area += mu[i];
    CHECK(fabs(area - 4 * PI) < 0.1 * 4 * PI);

    /* Heat operator: L z ≈ −2 z on the unit sphere. */
    params.tolerance = nan;
    EXPECT(digilap_operator_new(NULL, surface, mesh, measures, shape, &params, &op),
           DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_operator_params_default(&params, sizeof params), DIGILAP_OK);
    params.kind = 17;
    EXPECT(digilap_operator_new(NULL, surface, mesh, measures, shape, &params, &op),
           DIGILAP_INVALID_ARGUMENT);
    params.kind = DIGILAP_OP_HEAT;
    /* Options structs grow: a caller compiled against a newer header (a longer struct) is
     * accepted while the fields this library does not know are zero, refused otherwise; an
     * uninitialised size is refused. */
    {
        struct {
            digilap_operator_params known;
            double later_field;
        } newer;
        memset(&newer, 0xff, sizeof newer);
        EXPECT(digilap_operator_params_default(&newer.known, sizeof newer), DIGILAP_OK);
        CHECK(newer.known.struct_size == sizeof newer && newer.later_field == 0.0);
        CHECK(newer.known.tolerance == 1e-9);
        digilap_operator *grown = NULL;
        EXPECT(digilap_operator_new(NULL, surface, mesh, measures, shape, &newer.known, &grown),
               DIGILAP_OK);
        digilap_operator_free(grown);
        grown = NULL;
        newer.later_field = 1.0;
        EXPECT(digilap_operator_new(NULL, surface, mesh, measures, shape, &newer.known, &grown),
               DIGILAP_INVALID_ARGUMENT);
        CHECK(grown == NULL && strstr(digilap_last_error(), "newer header") != NULL);
        digilap_operator_params unset = params;
        unset.struct_size = 0;
        EXPECT(digilap_operator_new(NULL, surface, mesh, measures, shape, &unset, &grown),
               DIGILAP_INVALID_ARGUMENT);
    }
    params.time = 9;
    EXPECT(digilap_operator_new(NULL, surface, mesh, measures, shape, &params, &op),
           DIGILAP_INVALID_ARGUMENT);
    params.time = DIGILAP_TIME_PAPER;
    params.evaluation = -3;
    EXPECT(digilap_operator_new(NULL, surface, mesh, measures, shape, &params, &op),
           DIGILAP_INVALID_ARGUMENT);
    params.evaluation = DIGILAP_EVAL_FAST;
    EXPECT(digilap_operator_new(NULL, surface, mesh, NULL, shape, &params, &op),
           DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_operator_new(NULL, surface, mesh, measures, shape, &params, &op), DIGILAP_OK);
    double t = 0;
    EXPECT(digilap_operator_time(op, NULL), DIGILAP_NULL_POINTER);
    EXPECT(digilap_operator_time(op, &t), DIGILAP_OK);
    double ell = 0;
    EXPECT(digilap_surface_length_scale(NULL, &ell), DIGILAP_NULL_POINTER);
    EXPECT(digilap_surface_length_scale(surface, NULL), DIGILAP_NULL_POINTER);
    EXPECT(digilap_surface_length_scale(surface, &ell), DIGILAP_OK);
    CHECK(fabs(ell - 1) < 0.05); /* the unit sphere (0.964 at h = 0.2) */
    CHECK(fabs(t - 0.1 * cbrt(0.2)) < 1e-15); /* params.time = DIGILAP_TIME_PAPER above */
    {
        /* The default t is the paper's rule made dimensionless: 0.1·ℓ²·(h/ℓ)^(1/3). */
        digilap_operator_params defaults;
        EXPECT(digilap_operator_params_default(&defaults, sizeof defaults), DIGILAP_OK);
        CHECK(defaults.time == DIGILAP_TIME_AUTO);
        digilap_operator *scaled = NULL;
        EXPECT(digilap_operator_new(NULL, surface, NULL, measures, NULL, &defaults, &scaled),
               DIGILAP_OK);
        double ts = 0;
        EXPECT(digilap_operator_time(scaled, &ts), DIGILAP_OK);
        CHECK(fabs(ts - 0.1 * ell * ell * cbrt(0.2 / ell)) < 1e-15);
        digilap_operator_free(scaled);
    }
    for (size_t i = 0; i < n; i++) u[i] = xyz[3 * i + 2];
    EXPECT(digilap_operator_apply(NULL, op, u, n - 1, lu, n), DIGILAP_WRONG_LENGTH);
    EXPECT(digilap_operator_apply(NULL, op, u, n, lu, n + 1), DIGILAP_BUFFER_TOO_SMALL);
    u[0] = nan;
    EXPECT(digilap_operator_apply(NULL, op, u, n, lu, n), DIGILAP_INVALID_ARGUMENT);
    u[0] = xyz[2];
    EXPECT(digilap_operator_apply(NULL, op, u, n, lu, n), DIGILAP_OK);
    /* A block of two vectors (z, then 2z): each equals its single application, bit for bit. */
    {
        double *block = calloc(2 * n, sizeof(double));
        double *lblock = calloc(2 * n, sizeof(double));
        for (size_t i = 0; i < n; i++) {
            block[i] = u[i];
            block[n + i] = 2 * u[i];
        }
        EXPECT(digilap_operator_apply_block(NULL, op, 2, block, 2 * n - 1, lblock, 2 * n),
               DIGILAP_WRONG_LENGTH);
        EXPECT(digilap_operator_apply_block(NULL, op, SIZE_MAX, block, 2 * n, lblock, 2 * n),
               DIGILAP_WRONG_LENGTH);
        EXPECT(digilap_operator_apply_block(NULL, op, 2, block, 2 * n, lblock, 2 * n + 1),
               DIGILAP_BUFFER_TOO_SMALL);
        EXPECT(digilap_operator_apply_block(NULL, op, 2, NULL, 2 * n, lblock, 2 * n),
               DIGILAP_NULL_POINTER);
        EXPECT(digilap_operator_apply_block(NULL, op, 2, block, 2 * n, lblock, 2 * n), DIGILAP_OK);
        double *l2 = calloc(n, sizeof(double));
        EXPECT(digilap_operator_apply(NULL, op, block + n, n, l2, n), DIGILAP_OK);
        for (size_t i = 0; i < n; i++) {
            CHECK(memcmp(&lblock[i], &lu[i], sizeof(double)) == 0);
            CHECK(memcmp(&lblock[n + i], &l2[i], sizeof(double)) == 0);
        }
        EXPECT(digilap_operator_apply_block(NULL, op, 0, block, 0, lblock, 0), DIGILAP_OK);
        free(l2);
        free(block);
        free(lblock);
    }
    double err = 0, ref = 0;
    for (size_t i = 0; i < n; i++) {
        err += (lu[i] + 2 * u[i]) * (lu[i] + 2 * u[i]);
        ref += 4 * u[i] * u[i];
    }
    printf("heat operator, L z + 2 z: relative l2 %.4f\n", sqrt(err / ref));
    CHECK(sqrt(err / ref) < 0.25); /* 0.20 measured: the O(t) bias at h = 0.2 */

    size_t nnz = 0;
    EXPECT(digilap_operator_csr(NULL, op, 1e-12, &nnz, NULL, 0, NULL, NULL, 0), DIGILAP_OK);
    CHECK(nnz > n);
    size_t *row_ptr = calloc(n + 1, sizeof(size_t));
    uint32_t *cols = calloc(nnz, sizeof(uint32_t));
    double *vals = calloc(nnz, sizeof(double));
    EXPECT(digilap_operator_csr(NULL, op, 1e-12, &nnz, row_ptr, n + 1, cols, vals, nnz - 1),
           DIGILAP_BUFFER_TOO_SMALL);
    EXPECT(digilap_operator_csr(NULL, op, 1e-12, &nnz, row_ptr, n, cols, vals, nnz),
           DIGILAP_BUFFER_TOO_SMALL); /* row_ptr one short (found by fuzzing) */
    EXPECT(digilap_operator_csr(NULL, op, 1e-12, &nnz, row_ptr, n + 1, cols, vals, nnz), DIGILAP_OK);
    CHECK(row_ptr[n] == nnz);
    free(row_ptr);
    free(cols);
    free(vals);

    /* Eigenpairs: λ0 = 0, then the l = 1 triple. */
    EXPECT(digilap_eigenpairs_compute(NULL, op, n + 1, 0, 1e-10, &pairs), DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_eigenpairs_compute(NULL, op, 4, 0, nan, &pairs), DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_eigenpairs_compute(NULL, op, 4, 0, 1e-10, &pairs), DIGILAP_OK);
    size_t k = 0, dim = 0;
    double residual = 1;
    EXPECT(digilap_eigenpairs_info(pairs, &k, &dim, &residual), DIGILAP_OK);
    CHECK(k == 4 && dim == n && residual < 1e-7);
    double values[4];
    EXPECT(digilap_eigenpairs_values(pairs, values, 4), DIGILAP_OK);
    CHECK(fabs(values[0]) < 1e-9 && fabs(values[1] - 2.0) < 0.4 && fabs(values[3] - values[1]) < 1e-6);
    EXPECT(digilap_eigenpairs_vector(pairs, 4, u, n), DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_eigenpairs_vector(pairs, 1, u, n), DIGILAP_OK);
    digilap_eigenpairs_free(pairs);

    /* One implicit diffusion step conserves the μ-mass. */
    memset(u, 0, n * sizeof(double));
    u[0] = 1.0 / mu[0];
    size_t iterations = 0;
    EXPECT(digilap_diffusion_step(NULL, op, u, n, nan, 1e-10, 500, lu, n, &iterations),
           DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_diffusion_step(NULL, op, u, n - 1, 0.01, 1e-10, 500, lu, n, &iterations),
           DIGILAP_WRONG_LENGTH);
    /* One CG iteration cannot reach 1e-14: its own status, not INVALID_ARGUMENT. */
    EXPECT(digilap_diffusion_step(NULL, op, u, n, 0.01, 1e-14, 1, lu, n, &iterations),
           DIGILAP_NOT_CONVERGED);
    EXPECT(digilap_diffusion_step(NULL, op, u, n, 0.01, 1e-10, 500, lu, n, &iterations), DIGILAP_OK);
    double mass = 0;
    for (size_t i = 0; i < n; i++) mass += mu[i] * lu[i];
    CHECK(fabs(mass - 1.0) < 1e-8 && iterations > 0);

    /* Geodesic distance from the surfel of largest z: the antipode is about π away. */
    uint32_t top = 0;
    for (uint32_t i = 0; i < n; i++)
        if (xyz[3 * i + 2] > xyz[3 * top + 2]) top = i;
    EXPECT(digilap_geodesic_distance(NULL, op, normals, &top, 1, 0, lu, n - 1),
           DIGILAP_BUFFER_TOO_SMALL);
    uint32_t bad = (uint32_t)n;
    EXPECT(digilap_geodesic_distance(NULL, op, normals, &bad, 1, 0, lu, n), DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_geodesic_distance(NULL, op, normals, &top, 1, 0, lu, n), DIGILAP_OK);
    double far = 0;
    for (size_t i = 0; i < n; i++) far = lu[i] > far ? lu[i] : far;
    CHECK(fabs(far - PI) < 0.5);
    digilap_operator_free(op);

    /* The heat-extrapolated operator extrapolates the heat method at t and t/2: closer to the
     * great-circle distance than the heat operator's (its O(t) bias removed). */
    params.kind = DIGILAP_OP_HEAT_EXTRAPOLATED;
    EXPECT(digilap_operator_new(NULL, surface, NULL, measures, NULL, &params, &op), DIGILAP_OK);
    double *extrapolated = calloc(n, sizeof(double));
    EXPECT(digilap_geodesic_distance(NULL, op, normals, &top, 1, 0, extrapolated, n), DIGILAP_OK);
    {
        double e_heat = 0, e_extrapolated = 0, pt = sqrt(xyz[3 * top] * xyz[3 * top] +
                                                          xyz[3 * top + 1] * xyz[3 * top + 1] +
                                                          xyz[3 * top + 2] * xyz[3 * top + 2]);
        for (size_t i = 0; i < n; i++) {
            double pi_ = sqrt(xyz[3 * i] * xyz[3 * i] + xyz[3 * i + 1] * xyz[3 * i + 1] +
                              xyz[3 * i + 2] * xyz[3 * i + 2]);
            double c = (xyz[3 * i] * xyz[3 * top] + xyz[3 * i + 1] * xyz[3 * top + 1] +
                        xyz[3 * i + 2] * xyz[3 * top + 2]) / (pi_ * pt);
            double exact = acos(fmax(-1.0, fmin(1.0, c)));
            e_heat += fabs(lu[i] - exact);
            e_extrapolated += fabs(extrapolated[i] - exact);
        }
        printf("geodesic mean error: heat %.4f, heat-extrapolated %.4f\n", e_heat / n,
               e_extrapolated / n);
        CHECK(e_extrapolated < e_heat);
    }
    free(extrapolated);
    digilap_operator_free(op);
    params.kind = DIGILAP_OP_HEAT;

    /* What each kind needs, from the library (hosts do not repeat the rule). */
    int needs_measures = -1, needs_shape = -1, needs_mesh = -1;
    const char *kind_name = NULL;
    EXPECT(digilap_operator_kind_info(DIGILAP_OP_HEAT_EXTRAPOLATED, &needs_measures, &needs_shape,
                                      &needs_mesh, &kind_name),
           DIGILAP_OK);
    CHECK(needs_measures == 1 && needs_shape == 0 && needs_mesh == 0);
    CHECK(strcmp(kind_name, "heat-extrapolated") == 0);
    EXPECT(digilap_operator_kind_info(DIGILAP_OP_MESH_PROJECTED, &needs_measures, &needs_shape,
                                      NULL, NULL),
           DIGILAP_OK);
    CHECK(needs_measures == 0 && needs_shape == 1);
    needs_mesh = 7;
    EXPECT(digilap_operator_kind_info(DIGILAP_OP_POLYGONAL, &needs_measures, &needs_shape,
                                      &needs_mesh, &kind_name),
           DIGILAP_OK);
    CHECK(needs_measures == 1 && needs_shape == 0 && needs_mesh == 1);
    CHECK(strcmp(kind_name, "polygonal") == 0);
    needs_mesh = 7;
    EXPECT(digilap_operator_kind_info(9, &needs_measures, &needs_shape, &needs_mesh, &kind_name),
           DIGILAP_INVALID_ARGUMENT);
    CHECK(needs_mesh == 7); /* untouched on failure */

    /* Polygonal: its degrees of freedom are the pointels, with their own positions; the
     * measures handle carries the normals it was made from. */
    {
        params.kind = DIGILAP_OP_POLYGONAL;
        params.polygonal_lambda = 0.0;
        EXPECT(digilap_operator_new(NULL, surface, NULL, measures, NULL, &params, &op),
               DIGILAP_INVALID_ARGUMENT);
        params.polygonal_lambda = 0.01;
        EXPECT(digilap_operator_new(NULL, surface, NULL, NULL, NULL, &params, &op),
               DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_operator_new(NULL, surface, NULL, measures, NULL, &params, &op),
               DIGILAP_OK);
        size_t np = 0, none = 7;
        EXPECT(digilap_operator_size(op, &np), DIGILAP_OK);
        CHECK(np == n + 2); /* a sphere's quads: V − E + F = 2 */
        EXPECT(digilap_operator_points(op, NULL, 0, &none), DIGILAP_OK);
        CHECK(none == np);
        double *pts = calloc(3 * np, sizeof(double));
        double *pu = calloc(np, sizeof(double)), *plu = calloc(np, sizeof(double));
        EXPECT(digilap_operator_points(op, pts, 3 * np - 1, &none), DIGILAP_BUFFER_TOO_SMALL);
        EXPECT(digilap_operator_points(op, pts, 3 * np, &none), DIGILAP_OK);
        /* z at the projected pointels: L z ≈ −2 z (first order; λ = 0.01). */
        for (size_t i = 0; i < np; i++) {
            double r = sqrt(pts[3 * i] * pts[3 * i] + pts[3 * i + 1] * pts[3 * i + 1] +
                            pts[3 * i + 2] * pts[3 * i + 2]);
            pu[i] = pts[3 * i + 2] / r;
        }
        EXPECT(digilap_operator_apply(NULL, op, pu, np, plu, np), DIGILAP_OK);
        double err = 0;
        for (size_t i = 0; i < np; i++) err += (plu[i] + 2 * pu[i]) * (plu[i] + 2 * pu[i]);
        CHECK(sqrt(err / np) < 0.5);
        /* Pointel values to the surfels (then to a caller's mesh): a constant stays exact, x
         * at the pointels gives the surfel centroids' x within a voxel (h = 0.2). */
        {
            double *fields = calloc(2 * np, sizeof(double));
            double *at = calloc(2 * n, sizeof(double)), *cxyz = calloc(3 * n, sizeof(double));
            for (size_t i = 0; i < np; i++) {
                fields[i] = 1.5;
                fields[np + i] = pts[3 * i];
            }
            EXPECT(digilap_surface_pointel_values_at_surfels(NULL, fields, 2 * np, 2, at, 2 * n),
                   DIGILAP_NULL_POINTER);
            EXPECT(digilap_surface_pointel_values_at_surfels(surface, fields, 2 * np, 0, at,
                                                             2 * n),
                   DIGILAP_INVALID_ARGUMENT);
            EXPECT(digilap_surface_pointel_values_at_surfels(surface, fields, 2 * np - 1, 2, at,
                                                             2 * n),
                   DIGILAP_INVALID_ARGUMENT);
            EXPECT(digilap_surface_pointel_values_at_surfels(surface, fields, 2 * n, 2, at,
                                                             2 * n),
                   DIGILAP_INVALID_ARGUMENT);
            EXPECT(digilap_surface_pointel_values_at_surfels(surface, fields, 2 * np, 2, at,
                                                             2 * n - 1),
                   DIGILAP_BUFFER_TOO_SMALL);
            EXPECT(digilap_surface_pointel_values_at_surfels(surface, fields, 2 * np, 2, at,
                                                             2 * n),
                   DIGILAP_OK);
            EXPECT(digilap_surface_centroids(surface, cxyz, 3 * n), DIGILAP_OK);
            double worst = 0.0;
            for (size_t i = 0; i < n; i++) {
                CHECK(at[i] == 1.5);
                worst = fmax(worst, fabs(at[n + i] - cxyz[3 * i]));
            }
            CHECK(worst < 0.2);
            free(fields);
            free(at);
            free(cxyz);
        }
        free(pts);
        free(pu);
        free(plu);
        digilap_operator_free(op);
        /* Surfel operators have no points of their own. */
        params.kind = DIGILAP_OP_MEAN_VALUE;
        EXPECT(digilap_operator_new(NULL, surface, NULL, NULL, NULL, &params, &op), DIGILAP_OK);
        EXPECT(digilap_operator_points(op, NULL, 0, &none), DIGILAP_OK);
        CHECK(none == 0);
        /* Not self-adjoint: no eigenpairs. */
        digilap_eigenpairs *mv_pairs = NULL;
        EXPECT(digilap_eigenpairs_compute(NULL, op, 3, 0, 1e-10, &mv_pairs), DIGILAP_INVALID_ARGUMENT);
        CHECK(mv_pairs == NULL);
        digilap_operator_free(op);
        params.kind = DIGILAP_OP_INTRINSIC_DELAUNAY;
        EXPECT(digilap_operator_new(NULL, surface, NULL, NULL, NULL, &params, &op), DIGILAP_OK);
        digilap_operator_free(op);
        params = (digilap_operator_params){0};
        EXPECT(digilap_operator_params_default(&params, sizeof params), DIGILAP_OK);
        CHECK(params.polygonal_lambda == 1.0);
    }

    /* COMBI has no measures; the heat method refuses it. */
    params.kind = DIGILAP_OP_COMBI;
    EXPECT(digilap_operator_new(NULL, surface, NULL, NULL, NULL, &params, &op), DIGILAP_OK);
    EXPECT(digilap_geodesic_distance(NULL, op, normals, &top, 1, 0, lu, n), DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_operator_weights(op, mu, n), DIGILAP_OK);
    CHECK(mu[0] == 1.0);
    EXPECT(digilap_operator_time(op, &t), DIGILAP_INVALID_ARGUMENT);
    digilap_operator_free(op);

    /* Images: a caller's buffer, its geometry, DGtal's threshold, labels. */
    uint16_t ramp[24];
    for (int i = 0; i < 24; i++) ramp[i] = (uint16_t)i;
    const size_t idims[3] = {4, 3, 2};
    const double spacing[3] = {0.5, 0.5, 0.5}, origin[3] = {1.0, 0.0, -0.5};
    digilap_image *image = NULL;
    EXPECT(digilap_image_from_buffer(DIGILAP_DTYPE_U16, ramp, 23, idims, spacing, origin, NULL,
                                     &image),
           DIGILAP_WRONG_LENGTH);
    EXPECT(digilap_image_from_buffer(99, ramp, 24, idims, NULL, NULL, NULL, &image),
           DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_image_from_buffer(DIGILAP_DTYPE_U16, NULL, 24, idims, NULL, NULL, NULL, &image),
           DIGILAP_NULL_POINTER);
    CHECK(image == NULL);
    EXPECT(digilap_image_from_buffer(DIGILAP_DTYPE_U16, ramp, 24, idims, spacing, origin, NULL,
                                     &image),
           DIGILAP_OK);
    size_t got[3] = {0, 0, 0};
    int dtype = -1;
    double direction[9], got_origin[3];
    EXPECT(digilap_image_info(NULL, got, &dtype, NULL, NULL, NULL), DIGILAP_NULL_POINTER);
    EXPECT(digilap_image_info(image, got, &dtype, NULL, got_origin, direction), DIGILAP_OK);
    CHECK(got[0] == 4 && got[1] == 3 && got[2] == 2 && dtype == DIGILAP_DTYPE_U16);
    CHECK(got_origin[0] == 1.0 && direction[0] == 1.0 && direction[1] == 0.0 && direction[8] == 1.0);
    double vmin = 0, vmax = 0;
    size_t nans = 7;
    EXPECT(digilap_image_range(image, &vmin, &vmax, &nans), DIGILAP_OK);
    CHECK(vmin == 0.0 && vmax == 23.0 && nans == 0);
    digilap_selection selection;
    EXPECT(digilap_selection_default(NULL, sizeof selection), DIGILAP_NULL_POINTER);
    EXPECT(digilap_selection_default(&selection, sizeof selection), DIGILAP_OK);
    CHECK(selection.struct_size == sizeof selection && selection.hi_closed == 1);
    selection.kind = DIGILAP_SELECT_THRESHOLD; /* DGtal's ]10, 20]: 11 … 20 */
    selection.lo = 10;
    selection.hi = 20;
    size_t selected = 0, in_volume = 0, vdims[3];
    digilap_volume *from_image = NULL;
    EXPECT(digilap_volume_from_image(NULL, image, &selection, &from_image, &selected), DIGILAP_OK);
    EXPECT(digilap_volume_info(from_image, vdims, &in_volume), DIGILAP_OK);
    CHECK(selected == 10 && in_volume == 10 && vdims[0] == 4);
    digilap_volume_free(from_image);
    const int64_t labels[2] = {3, 5};
    selection.kind = DIGILAP_SELECT_LABELS;
    selection.labels = labels;
    selection.label_count = 2;
    EXPECT(digilap_volume_from_image(NULL, image, &selection, &from_image, &selected), DIGILAP_OK);
    CHECK(selected == 2);
    digilap_volume_free(from_image);
    selection.labels = NULL;
    EXPECT(digilap_volume_from_image(NULL, image, &selection, &from_image, NULL), DIGILAP_NULL_POINTER);
    selection.kind = DIGILAP_SELECT_THRESHOLD;
    selection.lo = nan;
    EXPECT(digilap_volume_from_image(NULL, image, &selection, &from_image, NULL),
           DIGILAP_INVALID_ARGUMENT);
    selection.kind = 9;
    EXPECT(digilap_volume_from_image(NULL, image, &selection, &from_image, NULL),
           DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_volume_from_image(NULL, image, NULL, &from_image, &selected), DIGILAP_OK);
    CHECK(selected == 23); /* non-zero */
    digilap_volume_free(from_image);
    digilap_image_free(image);
    /* Sub-voxel crossings and gradient normals of a grey ramp (value = x + 4y + 12z). */
    {
        digilap_image *grey = NULL;
        EXPECT(digilap_image_from_buffer(DIGILAP_DTYPE_U16, ramp, 24, idims, NULL, NULL, NULL,
                                         &grey),
               DIGILAP_OK);
        digilap_selection above;
        EXPECT(digilap_selection_default(&above, sizeof above), DIGILAP_OK);
        above.kind = DIGILAP_SELECT_THRESHOLD;
        above.lo = 10.5; /* ]10.5, +inf[ */
        digilap_volume *upper = NULL;
        EXPECT(digilap_volume_from_image(NULL, grey, &above, &upper, NULL), DIGILAP_OK);
        digilap_surface *plain = NULL, *placed = NULL;
        EXPECT(digilap_surface_extract(NULL, upper, DIGILAP_ADJACENCY_INTERIOR, &plain), DIGILAP_OK);
        EXPECT(digilap_surface_at_crossings(NULL, NULL, grey, &above, &placed), DIGILAP_NULL_POINTER);
        EXPECT(digilap_surface_at_crossings(NULL, plain, grey, &above, &placed), DIGILAP_OK);
        size_t np = 0, nq = 0;
        EXPECT(digilap_surface_size(plain, &np), DIGILAP_OK);
        EXPECT(digilap_surface_size(placed, &nq), DIGILAP_OK);
        CHECK(np == nq && np > 0);
        /* Positions are the dual mesh's vertices (centroids stay the faces' centres). */
        double *cp = malloc(3 * np * sizeof(double)), *cq = malloc(3 * np * sizeof(double));
        digilap_mesh *mp = NULL, *mq = NULL;
        EXPECT(digilap_mesh_from_surface(NULL, plain, &mp), DIGILAP_OK);
        EXPECT(digilap_mesh_from_surface(NULL, placed, &mq), DIGILAP_OK);
        EXPECT(digilap_mesh_vertices(mp, cp, 3 * np), DIGILAP_OK);
        EXPECT(digilap_mesh_vertices(mq, cq, 3 * np), DIGILAP_OK);
        digilap_mesh_free(mp);
        digilap_mesh_free(mq);
        /* Surfels between a value ≤ 10 and one ≥ 11 leave their centroids (the crossing of
           10.5), none by more than half a voxel; faces on the box keep theirs. */
        int moved = 0;
        for (size_t k = 0; k < 3 * np; k++) {
            CHECK(fabs(cp[k] - cq[k]) <= 0.5);
            moved += cp[k] != cq[k];
        }
        CHECK(moved > 0);
        free(cp);
        free(cq);
        digilap_normals *grad = NULL;
        EXPECT(digilap_normals_from_image_gradient(NULL, plain, NULL, &grad), DIGILAP_NULL_POINTER);
        EXPECT(digilap_normals_from_image_gradient(NULL, plain, grey, &grad), DIGILAP_OK);
        digilap_normals_free(grad);
        digilap_surface_free(placed);
        digilap_surface_free(plain);
        digilap_volume_free(upper);
        digilap_image_free(grey);
    }
    /* Anisotropic, rotated images pass their grid on to the volume. */
    const double anisotropic[3] = {0.5, 0.5, 1.25};
    const double shift[3] = {1.0, -2.0, 0.5};
    const double turn[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
    EXPECT(digilap_image_from_buffer(DIGILAP_DTYPE_U16, ramp, 24, idims, anisotropic, shift, turn,
                                     &image),
           DIGILAP_OK);
    EXPECT(digilap_volume_from_image(NULL, image, NULL, &from_image, &selected), DIGILAP_OK);
    CHECK(selected == 23);
    double grid_spacing[3], grid_origin[3], grid_direction[9];
    EXPECT(digilap_volume_grid(NULL, grid_spacing, NULL, NULL), DIGILAP_NULL_POINTER);
    EXPECT(digilap_volume_grid(from_image, grid_spacing, grid_origin, grid_direction), DIGILAP_OK);
    CHECK(grid_spacing[2] == 1.25 && grid_origin[1] == -2.0 && grid_direction[1] == -1.0);
    digilap_volume_free(from_image);
    digilap_image_free(image);
    /* A mask on a reflecting grid: centroids in the world, x mirrored. */
    const uint8_t one_voxel[1] = {1};
    const size_t one_dims[3] = {1, 1, 1};
    const double mirror[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
    const double skew[9] = {1, 0.5, 0, 0, 1, 0, 0, 0, 1};
    digilap_volume *on_grid = NULL;
    EXPECT(digilap_volume_from_mask_on_grid(one_voxel, 1, one_dims, anisotropic, NULL, skew,
                                            &on_grid),
           DIGILAP_INVALID_ARGUMENT);
    EXPECT(digilap_volume_from_mask_on_grid(one_voxel, 2, one_dims, anisotropic, NULL, mirror,
                                            &on_grid),
           DIGILAP_WRONG_LENGTH);
    EXPECT(digilap_volume_from_mask_on_grid(NULL, 1, one_dims, NULL, NULL, NULL, &on_grid),
           DIGILAP_NULL_POINTER);
    EXPECT(digilap_volume_from_mask_on_grid(one_voxel, 1, one_dims, anisotropic, shift, mirror,
                                            &on_grid),
           DIGILAP_OK);
    digilap_surface *cube = NULL;
    EXPECT(digilap_surface_extract(NULL, on_grid, DIGILAP_ADJACENCY_INTERIOR, &cube), DIGILAP_OK);
    double cube_xyz[18];
    EXPECT(digilap_surface_centroids(cube, cube_xyz, 18), DIGILAP_OK);
    /* Surfel 0 is the -x face: grid-frame centroid (-0.25, 0, 0), world (1 + 0.25, -2, 0.5). */
    CHECK(cube_xyz[0] == 1.25 && cube_xyz[1] == -2.0 && cube_xyz[2] == 0.5);
    int64_t inner_voxels[18], outer_voxels[18];
    EXPECT(digilap_surface_voxels(cube, NULL, NULL, 18), DIGILAP_NULL_POINTER);
    EXPECT(digilap_surface_voxels(cube, inner_voxels, outer_voxels, 17),
           DIGILAP_BUFFER_TOO_SMALL);
    EXPECT(digilap_surface_voxels(cube, inner_voxels, outer_voxels, 18), DIGILAP_OK);
    /* Surfels -x, +x, -y, +y, -z, +z of voxel (0, 0, 0). */
    CHECK(inner_voxels[0] == 0 && inner_voxels[17] == 0);
    CHECK(outer_voxels[0] == -1 && outer_voxels[3] == 1 && outer_voxels[16] == 0 &&
          outer_voxels[17] == 1);
    digilap_surface_free(cube);
    digilap_volume_free(on_grid);
    EXPECT(digilap_image_read(NULL, NULL, 0, &image), DIGILAP_NULL_POINTER);
    EXPECT(digilap_image_read(NULL, "/nonexistent.nii", 0, &image), DIGILAP_IO_ERROR);
    EXPECT(digilap_image_read(NULL, "/nonexistent.xyz", 0, &image), DIGILAP_INVALID_ARGUMENT);
    {
        /* Headers promising 10^15 voxels: a size error before any allocation, in every format. */
        const char *tmp = getenv("TMPDIR");
        char path[4096];
        static const char *files[][2] = {
            {"absurd.vol", "X: 100000\nY: 100000\nZ: 100000\nVoxel-Size: 1\nInt-Endian: 0123\n"
                           "Voxel-Endian: 0\nAlpha-Color: 0\nVersion: 2\n.\nabcd"},
            {"absurd.mha", "ObjectType = Image\nNDims = 3\nDimSize = 100000 100000 100000\n"
                           "ElementType = MET_UCHAR\nElementDataFile = LOCAL\nabcd"},
            {"absurd.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 100000 100000 100000\n"
                            "encoding: raw\n\nabcd"},
        };
        for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
            snprintf(path, sizeof path, "%s/digilap-abi-%s", tmp ? tmp : "/tmp", files[i][0]);
            CHECK(write_text(path, files[i][1]) == 0);
            EXPECT(digilap_image_read(NULL, path, 0, &image), DIGILAP_TOO_LARGE);
            CHECK(strstr(digilap_last_error(), files[i][0]) != NULL);
            if (i == 0) {
                EXPECT(digilap_volume_read_vol(NULL, path, &volume), DIGILAP_TOO_LARGE);
            }
            remove(path);
        }
    }

    /* Files of the repository's data/ (DIGILAP_DATA): a .vol and a NIfTI label map. */
    const char *data = getenv("DIGILAP_DATA");
    if (data) {
        char path[4096];
        snprintf(path, sizeof path, "%s/bunny-32.vol", data);
        digilap_volume *bunny = NULL;
        EXPECT(digilap_volume_read_vol(NULL, path, &bunny), DIGILAP_OK);
        digilap_surface *s = NULL;
        EXPECT(digilap_surface_extract(NULL, bunny, DIGILAP_ADJACENCY_INTERIOR, &s), DIGILAP_OK);
        size_t count = 0;
        EXPECT(digilap_surface_size(s, &count), DIGILAP_OK);
        CHECK(count == 3496);
        digilap_surface_free(s);
        digilap_volume_free(bunny);
        snprintf(path, sizeof path, "%s/images/spheres-u8.nii.gz", data);
        EXPECT(digilap_image_read(NULL, path, 0, &image), DIGILAP_OK);
        const int64_t two = 2;
        selection.kind = DIGILAP_SELECT_LABELS;
        selection.labels = &two;
        selection.label_count = 1;
        EXPECT(digilap_volume_from_image(NULL, image, &selection, &from_image, &selected), DIGILAP_OK);
        CHECK(selected == 257);
        digilap_volume_free(from_image);
        digilap_image_free(image);
    }

    /* ---- Contexts: options, threads, progress, cancellation, budget, last error ---- */
    {
        digilap_context_options options;
        EXPECT(digilap_context_options_default(NULL, sizeof options), DIGILAP_NULL_POINTER);
        EXPECT(digilap_context_options_default(&options, 3), DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_context_options_default(&options, sizeof options), DIGILAP_OK);
        CHECK(options.struct_size == sizeof options && options.threads == 0);
        CHECK(options.memory_budget == 0 && options.progress == NULL);
        digilap_context *ctx = NULL;
        EXPECT(digilap_context_new(&options, NULL), DIGILAP_NULL_POINTER);
        EXPECT(digilap_context_threads(NULL, NULL), DIGILAP_NULL_POINTER);
        progress_log log = {0, 0, -1.0, 0.0, 1, ""};
        options.threads = 1;
        options.progress = record_progress;
        options.progress_user = &log;
        EXPECT(digilap_context_new(&options, &ctx), DIGILAP_OK);
        size_t threads = 0;
        EXPECT(digilap_context_threads(ctx, &threads), DIGILAP_OK);
        CHECK(threads == 1);
        /* A call reports 0 first and 1 last, monotonically, naming its stage. */
        params.kind = DIGILAP_OP_HEAT;
        digilap_operator *in_ctx = NULL;
        EXPECT(digilap_operator_new(ctx, surface, NULL, measures, NULL, &params, &in_ctx),
               DIGILAP_OK);
        CHECK(log.calls >= 2 && log.first == 0.0 && log.last == 1.0 && log.monotone);
        CHECK(strcmp(log.stage, "operator") == 0);
        /* The same operator as without a context (one thread or all: the same sums). */
        double *a = calloc(n, sizeof(double)), *b = calloc(n, sizeof(double));
        EXPECT(digilap_operator_apply(ctx, in_ctx, u, n, a, n), DIGILAP_OK);
        EXPECT(digilap_operator_apply(NULL, in_ctx, u, n, b, n), DIGILAP_OK);
        CHECK(memcmp(a, b, n * sizeof(double)) == 0);
        /* Cancelled at the first report: DIGILAP_CANCELLED, *out untouched, on the context. */
        log = (progress_log){0, 1, -1.0, 0.0, 1, ""};
        digilap_eigenpairs *cancelled = (digilap_eigenpairs *)&log;
        EXPECT(digilap_eigenpairs_compute(ctx, in_ctx, 4, 0, 1e-8, &cancelled),
               DIGILAP_CANCELLED);
        CHECK(cancelled == (digilap_eigenpairs *)&log && log.calls == 1);
        char message[512];
        size_t needed = 0;
        EXPECT(digilap_context_last_error(ctx, message, sizeof message, &needed), DIGILAP_OK);
        CHECK(strstr(message, "cancelled") != NULL && needed == strlen(message) + 1);
        EXPECT(digilap_context_last_error(ctx, message, 4, NULL), DIGILAP_BUFFER_TOO_SMALL);
        CHECK(strlen(message) == 3);
        EXPECT(digilap_context_last_error(NULL, message, sizeof message, NULL),
               DIGILAP_NULL_POINTER);
        /* The context stays usable: the next call runs to the end. */
        log.cancel_at = 0;
        digilap_eigenpairs *pairs_in_ctx = NULL;
        EXPECT(digilap_eigenpairs_compute(ctx, in_ctx, 4, 0, 1e-8, &pairs_in_ctx), DIGILAP_OK);
        CHECK(pairs_in_ctx != NULL && log.last == 1.0);
        EXPECT(digilap_context_last_error(ctx, message, sizeof message, &needed), DIGILAP_OK);
        CHECK(needed == 1 && message[0] == 0);
        digilap_eigenpairs_free(pairs_in_ctx);
        digilap_context_free(ctx);
        /* A memory budget refuses the dense problem (2·8·n² bytes) before allocating. */
        EXPECT(digilap_context_options_default(&options, sizeof options), DIGILAP_OK);
        options.memory_budget = 1 << 20;
        options.threads = 2;
        EXPECT(digilap_context_new(&options, &ctx), DIGILAP_OK);
        EXPECT(digilap_context_threads(ctx, &threads), DIGILAP_OK);
        CHECK(threads == 2);
        EXPECT(digilap_eigenpairs_compute(ctx, in_ctx, 4, 1, 0, &pairs_in_ctx),
               DIGILAP_TOO_LARGE);
        EXPECT(digilap_context_last_error(ctx, message, sizeof message, NULL), DIGILAP_OK);
        CHECK(strstr(message, "budget") != NULL);
        digilap_context_free(ctx);
        digilap_context_free(NULL);
        /* NULL options: the defaults. */
        EXPECT(digilap_context_new(NULL, &ctx), DIGILAP_OK);
        digilap_context_free(ctx);
        free(a);
        free(b);
        digilap_operator_free(in_ctx);
    }

    /* Meshes in: voxelization of a caller's mesh, operators on it, values back on points. */
    {
        const double oct[18] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
        const uint32_t faces[24] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4,
                                    2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
        digilap_volume *solid = NULL;
        EXPECT(digilap_volume_from_mesh(NULL, oct, 6, faces, 8, 0, -0.1, &solid),
               DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_volume_from_mesh(NULL, NULL, 6, faces, 8, 0, 0.1, &solid),
               DIGILAP_NULL_POINTER);
        const uint32_t bad[3] = {0, 1, 6};
        EXPECT(digilap_volume_from_mesh(NULL, oct, 6, bad, 1, 0, 0.1, &solid),
               DIGILAP_INVALID_ARGUMENT);
        CHECK(solid == NULL);
        EXPECT(digilap_volume_from_mesh(NULL, oct, 6, faces, 8, 0, 0.1, &solid), DIGILAP_OK);
        size_t mdims[3] = {0, 0, 0}, minside = 0;
        EXPECT(digilap_volume_info(solid, mdims, &minside), DIGILAP_OK);
        /* |x|+|y|+|z| < 1 at 0.1·p: 1 + Σ_{m=1..9} (4m² + 2) lattice points strictly inside
         * (the 4·10² + 2 on the faces may go either way). */
        CHECK(mdims[0] == 25 && minside >= 1159 && minside <= 1159 + 402);
        uint8_t *bytes = calloc(25 * 25 * 25, 1);
        EXPECT(digilap_volume_mask(solid, bytes, 25 * 25 * 25 - 1), DIGILAP_BUFFER_TOO_SMALL);
        EXPECT(digilap_volume_mask(solid, bytes, 25 * 25 * 25), DIGILAP_OK);
        size_t set = 0;
        for (size_t i = 0; i < 25 * 25 * 25; i++) set += bytes[i];
        CHECK(set == minside && bytes[12 + 25 * (12 + 25 * 12)] == 1 && bytes[0] == 0);
        free(bytes);
        digilap_volume *by_resolution = NULL;
        EXPECT(digilap_volume_from_mesh(NULL, oct, 6, faces, 8, 20, 0, &by_resolution),
               DIGILAP_OK);
        size_t rdims[3] = {0, 0, 0}, rinside = 0;
        EXPECT(digilap_volume_info(by_resolution, rdims, &rinside), DIGILAP_OK);
        CHECK(rdims[0] == 25 && rinside == minside);
        digilap_volume_free(by_resolution);
        digilap_volume_free(solid);

        /* The dual mesh passed back as a caller's mesh: the same cotan operator. */
        double *dual_xyz = calloc(3 * vertices, sizeof(double));
        uint32_t *dual_tri = calloc(3 * triangles, sizeof(uint32_t));
        EXPECT(digilap_mesh_vertices(mesh, dual_xyz, 3 * vertices), DIGILAP_OK);
        EXPECT(digilap_mesh_triangles(mesh, dual_tri, 3 * triangles), DIGILAP_OK);
        digilap_operator_params cot;
        EXPECT(digilap_operator_params_default(&cot, sizeof cot), DIGILAP_OK);
        cot.kind = DIGILAP_OP_COTAN;
        digilap_operator *ours = NULL, *theirs = NULL;
        EXPECT(digilap_operator_from_mesh(NULL, dual_xyz, vertices, dual_tri, triangles, &cot,
                                          &ours),
               DIGILAP_OK);
        EXPECT(digilap_operator_new(NULL, surface, mesh, NULL, NULL, &cot, &theirs), DIGILAP_OK);
        double *wa = calloc(vertices, sizeof(double)), *wb = calloc(vertices, sizeof(double));
        EXPECT(digilap_operator_weights(ours, wa, vertices), DIGILAP_OK);
        EXPECT(digilap_operator_weights(theirs, wb, vertices), DIGILAP_OK);
        CHECK(memcmp(wa, wb, vertices * sizeof(double)) == 0);
        /* A non-manifold fin: cotan refused, pointing to the voxelization. */
        const double fin_xyz[21] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1,
                                    0.7, 0.7, 0.5};
        uint32_t fin_faces[27];
        memcpy(fin_faces, faces, sizeof faces);
        fin_faces[24] = 0;
        fin_faces[25] = 2;
        fin_faces[26] = 6;
        digilap_operator *refused = NULL;
        EXPECT(digilap_operator_from_mesh(NULL, fin_xyz, 7, fin_faces, 9, &cot, &refused),
               DIGILAP_INVALID_ARGUMENT);
        CHECK(refused == NULL && strstr(digilap_last_error(), "voxelize") != NULL);
        cot.kind = DIGILAP_OP_MESH;
        EXPECT(digilap_operator_from_mesh(NULL, fin_xyz, 7, fin_faces, 9, &cot, &refused),
               DIGILAP_OK);
        digilap_operator_free(refused);

        /* Values back on points: constants exactly, wrong lengths refused. */
        double *ones = calloc(2 * n, sizeof(double));
        for (size_t i = 0; i < 2 * n; i++) ones[i] = i < n ? 1.0 : 3.0;
        double back[20];
        EXPECT(digilap_transfer_to_points(NULL, surface, measures, xyz, 10, 0, ones, 2, back, 19),
               DIGILAP_BUFFER_TOO_SMALL);
        EXPECT(digilap_transfer_to_points(NULL, surface, measures, xyz, 10, nan, ones, 2, back,
                                          20),
               DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_transfer_to_points(NULL, surface, measures, xyz, 10, 0, ones, 2, back, 20),
               DIGILAP_OK);
        for (int i = 0; i < 20; i++) CHECK(fabs(back[i] - (i < 10 ? 1.0 : 3.0)) < 1e-12);
        /* And from points to surfels: the surfel nearest each of the first ten centroids is
           itself; constants carried from the dual mesh's vertices come back exactly. */
        uint32_t nearest[10];
        EXPECT(digilap_surface_nearest(NULL, surface, xyz, 10, nearest, 9), DIGILAP_BUFFER_TOO_SMALL);
        EXPECT(digilap_surface_nearest(NULL, surface, xyz, 10, nearest, 10), DIGILAP_OK);
        for (uint32_t i = 0; i < 10; i++) CHECK(nearest[i] == i);
        double *at_vertices = calloc(vertices, sizeof(double));
        double *on_surfels = calloc(n, sizeof(double));
        for (size_t i = 0; i < vertices; i++) at_vertices[i] = -2.25;
        EXPECT(digilap_transfer_to_surface(NULL, surface, dual_xyz, vertices, 0, at_vertices, 1,
                                           on_surfels, n - 1),
               DIGILAP_BUFFER_TOO_SMALL);
        EXPECT(digilap_transfer_to_surface(NULL, surface, dual_xyz, vertices, 0, at_vertices, 1,
                                           on_surfels, n),
               DIGILAP_OK);
        for (size_t i = 0; i < n; i++) CHECK(fabs(on_surfels[i] + 2.25) < 1e-12);
        EXPECT(digilap_transfer_to_surface(NULL, surface, dual_xyz, 0, 0, at_vertices, 1,
                                           on_surfels, n),
               DIGILAP_INVALID_ARGUMENT);
        /* Normals at a caller's vertices (no surface): for the heat method on its mesh. */
        double *vertex_normals = calloc(3 * vertices, sizeof(double));
        for (size_t i = 0; i < vertices; i++) vertex_normals[3 * i + 2] = 2.0;
        digilap_normals *at_mesh = NULL;
        EXPECT(digilap_normals_from_array(NULL, vertex_normals, 3 * vertices - 1, &at_mesh),
               DIGILAP_WRONG_LENGTH);
        EXPECT(digilap_normals_from_array(NULL, vertex_normals, 3 * vertices, &at_mesh),
               DIGILAP_OK);
        EXPECT(digilap_normals_copy(at_mesh, vertex_normals, 3 * vertices), DIGILAP_OK);
        CHECK(vertex_normals[2] == 1.0 && vertex_normals[3 * vertices - 1] == 1.0);
        digilap_normals_free(at_mesh);
        free(vertex_normals);
        free(at_vertices);
        free(on_surfels);
        free(ones);
        free(wa);
        free(wb);
        free(dual_xyz);
        free(dual_tri);
        digilap_operator_free(ours);
        digilap_operator_free(theirs);
    }

    /* Shape descriptors of a label map: two balls (labels 1 and 2) in a 24³ image, a
     * Left/Right pair, an absent structure; then kernel signatures of one ball's eigenpairs. */
    {
        enum { N = 24 };
        int32_t *labels = malloc(sizeof(int32_t) * N * N * N);
        for (int z = 0; z < N; z++)
            for (int y = 0; y < N; y++)
                for (int x = 0; x < N; x++) {
                    double a = (x - 7.3) * (x - 7.3) + (y - 11.8) * (y - 11.8) + (z - 12.1) * (z - 12.1);
                    double b = (x - 17.2) * (x - 17.2) + (y - 12.3) * (y - 12.3) + (z - 11.6) * (z - 11.6);
                    labels[(z * N + y) * N + x] = a <= 25.0 ? 1 : (b <= 16.0 ? 2 : 0);
                }
        size_t ldims[3] = {N, N, N};
        digilap_image *label_image = NULL;
        EXPECT(digilap_image_from_buffer(DIGILAP_DTYPE_I32, labels, N * N * N, ldims, NULL, NULL,
                                         NULL, &label_image),
               DIGILAP_OK);
        size_t aseg = 0;
        EXPECT(digilap_shape_dna_aseg_count(NULL), DIGILAP_NULL_POINTER);
        EXPECT(digilap_shape_dna_aseg_count(&aseg), DIGILAP_OK);
        CHECK(aseg == 25);
        const char *aseg_name = NULL;
        const int64_t *aseg_labels = NULL;
        size_t aseg_label_count = 0;
        EXPECT(digilap_shape_dna_aseg(0, &aseg_name, &aseg_labels, &aseg_label_count), DIGILAP_OK);
        CHECK(strcmp(aseg_name, "CorpusCallosum") == 0 && aseg_label_count == 5 &&
              aseg_labels[0] == 251);
        EXPECT(digilap_shape_dna_aseg(25, &aseg_name, &aseg_labels, &aseg_label_count),
               DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_shape_dna_aseg(0, NULL, &aseg_labels, &aseg_label_count),
               DIGILAP_NULL_POINTER);

        digilap_shape_dna_options dna_options;
        EXPECT(digilap_shape_dna_options_default(NULL, sizeof dna_options), DIGILAP_NULL_POINTER);
        EXPECT(digilap_shape_dna_options_default(&dna_options, 8), DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_shape_dna_options_default(&dna_options, sizeof dna_options), DIGILAP_OK);
        CHECK(dna_options.k == 50 && dna_options.operator_kind == DIGILAP_OP_POLYGONAL &&
              dna_options.components == DIGILAP_COMPONENTS_LARGEST);
        dna_options.k = 6;
        dna_options.eigenvectors = 1;
        const char *names[3] = {"Left-ball", "Right-ball", "Gone"};
        int64_t structure_labels[3] = {1, 2, 99};
        size_t label_counts[3] = {1, 1, 1};
        digilap_shape_dna *dna = NULL;
        EXPECT(digilap_shape_dna_compute(NULL, NULL, 3, names, structure_labels, label_counts,
                                         &dna_options, &dna),
               DIGILAP_NULL_POINTER);
        EXPECT(digilap_shape_dna_compute(NULL, label_image, 0, names, structure_labels,
                                         label_counts, &dna_options, &dna),
               DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_shape_dna_compute(NULL, label_image, 3, names, NULL, label_counts,
                                         &dna_options, &dna),
               DIGILAP_NULL_POINTER);
        dna_options.operator_kind = 99;
        EXPECT(digilap_shape_dna_compute(NULL, label_image, 3, names, structure_labels,
                                         label_counts, &dna_options, &dna),
               DIGILAP_INVALID_ARGUMENT);
        dna_options.operator_kind = DIGILAP_OP_POLYGONAL;
        dna_options.tolerance = nan;
        EXPECT(digilap_shape_dna_compute(NULL, label_image, 3, names, structure_labels,
                                         label_counts, &dna_options, &dna),
               DIGILAP_INVALID_ARGUMENT);
        dna_options.tolerance = 1e-10;
        EXPECT(digilap_shape_dna_compute(NULL, label_image, 3, names, structure_labels,
                                         label_counts, &dna_options, &dna),
               DIGILAP_OK);
        size_t dna_count = 0, dna_k = 0;
        EXPECT(digilap_shape_dna_info(NULL, &dna_count, &dna_k), DIGILAP_NULL_POINTER);
        EXPECT(digilap_shape_dna_info(dna, &dna_count, &dna_k), DIGILAP_OK);
        CHECK(dna_count == 3 && dna_k == 6);
        const char *row_name = NULL, *row_error = NULL;
        EXPECT(digilap_shape_dna_name(dna, 0, &row_name, &row_error), DIGILAP_OK);
        CHECK(strcmp(row_name, "Left-ball") == 0 && row_error == NULL);
        EXPECT(digilap_shape_dna_name(dna, 2, &row_name, &row_error), DIGILAP_OK);
        CHECK(row_error != NULL && strcmp(row_error, "Gone: label 99 absent") == 0);
        EXPECT(digilap_shape_dna_name(dna, 3, &row_name, &row_error), DIGILAP_INVALID_ARGUMENT);
        size_t row_voxels = 0, row_components = 0, row_surfels = 0;
        double row_area = 0.0, row_volume = 0.0;
        EXPECT(digilap_shape_dna_measures(dna, 0, &row_voxels, &row_components, &row_surfels,
                                          &row_area, &row_volume),
               DIGILAP_OK);
        CHECK(row_components == 1 && row_volume == (double)row_voxels);
        CHECK(fabs(row_area - 4.0 * PI * 25.0) < 0.05 * 4.0 * PI * 25.0);
        EXPECT(digilap_shape_dna_measures(dna, 0, NULL, &row_components, &row_surfels, &row_area,
                                          &row_volume),
               DIGILAP_NULL_POINTER);
        EXPECT(digilap_shape_dna_measures(dna, 2, &row_voxels, &row_components, &row_surfels,
                                          &row_area, &row_volume),
               DIGILAP_OK);
        CHECK(isnan(row_area) && isnan(row_volume));
        double ev[6];
        EXPECT(digilap_shape_dna_eigenvalues(dna, 0, ev, 5), DIGILAP_BUFFER_TOO_SMALL);
        EXPECT(digilap_shape_dna_eigenvalues(dna, 9, ev, 6), DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_shape_dna_eigenvalues(dna, 0, ev, 6), DIGILAP_OK);
        CHECK(fabs(ev[0]) < 1e-8 && fabs(ev[1] - 2.0 / 25.0) < 0.05 * 2.0 / 25.0);
        EXPECT(digilap_shape_dna_eigenvalues(dna, 2, ev, 6), DIGILAP_OK);
        CHECK(isnan(ev[0]));
        digilap_eigenpairs *ball = NULL;
        EXPECT(digilap_shape_dna_eigenpairs(dna, 2, &ball), DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_shape_dna_eigenpairs(dna, 0, NULL), DIGILAP_NULL_POINTER);
        EXPECT(digilap_shape_dna_eigenpairs(dna, 0, &ball), DIGILAP_OK);
        const char *dna_tmp = getenv("TMPDIR");
        char dna_dir[4096], dna_file[4200];
        snprintf(dna_dir, sizeof dna_dir, "%s/digilap-abi-dna", dna_tmp ? dna_tmp : "/tmp");
        EXPECT(digilap_shape_dna_write_brainprint(dna, NULL, "sub", DIGILAP_NORMALIZE_NONE, 0),
               DIGILAP_NULL_POINTER);
        EXPECT(digilap_shape_dna_write_brainprint(dna, dna_dir, "a/b",
                                                  DIGILAP_NORMALIZE_NONE, 0),
               DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_shape_dna_write_brainprint(dna, dna_dir, "sub", 9, 0),
               DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_shape_dna_write_brainprint(dna, "/proc/abi-test-dna", "sub",
                                                  DIGILAP_NORMALIZE_NONE, 0),
               DIGILAP_IO_ERROR);
        EXPECT(digilap_shape_dna_write_brainprint(dna, dna_dir, "sub", DIGILAP_NORMALIZE_VOLUME,
                                                  1),
               DIGILAP_OK);
        snprintf(dna_file, sizeof dna_file, "%s/sub.brainprint.csv", dna_dir);
        FILE *table = fopen(dna_file, "rb");
        char header[64] = {0};
        CHECK(table != NULL && fgets(header, sizeof header, table) != NULL);
        CHECK(strcmp(header, ",Gone,Left-ball,Right-ball\n") == 0);
        if (table) fclose(table);
        remove(dna_file);
        snprintf(dna_file, sizeof dna_file, "%s/sub.brainprint.asymmetry.csv", dna_dir);
        FILE *asym = fopen(dna_file, "rb");
        CHECK(asym != NULL);
        if (asym) fclose(asym);
        remove(dna_file);
        const char *kept[2] = {"Left-ball", "Right-ball"};
        for (int i = 0; i < 2; i++) {
            snprintf(dna_file, sizeof dna_file, "%s/eigenvectors/sub.brainprint.evecs-%s.csv",
                     dna_dir, kept[i]);
            CHECK(remove(dna_file) == 0);
        }
        snprintf(dna_file, sizeof dna_file, "%s/eigenvectors", dna_dir);
        remove(dna_file);
        /* A caller's mesh after the label map's rows; a subject's cortical surfaces. */
        {
            const double r = 10.0;
            const double octa_v[18] = {r, 0, 0, -r, 0, 0, 0, r, 0, 0, -r, 0, 0, 0, r, 0, 0, -r};
            const uint32_t octa_t[24] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4,
                                         2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
            const char *mesh_names[1] = {"octahedron"};
            const double *mesh_v[1] = {octa_v};
            const uint32_t *mesh_t[1] = {octa_t};
            size_t mesh_nv[1] = {6}, mesh_nt[1] = {8};
            digilap_shape_dna *with_mesh = NULL;
            EXPECT(digilap_shape_dna_compute_meshes(NULL, dna, 1, mesh_names, NULL, mesh_nv,
                                                    mesh_t, mesh_nt, &dna_options, &with_mesh),
                   DIGILAP_NULL_POINTER);
            EXPECT(digilap_shape_dna_compute_meshes(NULL, dna, 0, mesh_names, mesh_v, mesh_nv,
                                                    mesh_t, mesh_nt, &dna_options, &with_mesh),
                   DIGILAP_INVALID_ARGUMENT);
            dna_options.mass = 9;
            EXPECT(digilap_shape_dna_compute_meshes(NULL, dna, 1, mesh_names, mesh_v, mesh_nv,
                                                    mesh_t, mesh_nt, &dna_options, &with_mesh),
                   DIGILAP_INVALID_ARGUMENT);
            dna_options.mass = DIGILAP_MASS_CONSISTENT;
            dna_options.k = 5;
            EXPECT(digilap_shape_dna_compute_meshes(NULL, dna, 1, mesh_names, mesh_v, mesh_nv,
                                                    mesh_t, mesh_nt, &dna_options, &with_mesh),
                   DIGILAP_INVALID_ARGUMENT);
            dna_options.k = 6;
            const uint32_t bad_t[24] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4,
                                        2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 6};
            const uint32_t *mesh_bad[1] = {bad_t};
            EXPECT(digilap_shape_dna_compute_meshes(NULL, dna, 1, mesh_names, mesh_v, mesh_nv,
                                                    mesh_bad, mesh_nt, &dna_options, &with_mesh),
                   DIGILAP_INVALID_ARGUMENT);
            EXPECT(digilap_shape_dna_compute_meshes(NULL, dna, 1, mesh_names, mesh_v, mesh_nv,
                                                    mesh_t, mesh_nt, &dna_options, &with_mesh),
                   DIGILAP_OK);
            size_t mesh_count = 0, mesh_k = 0;
            EXPECT(digilap_shape_dna_info(with_mesh, &mesh_count, &mesh_k), DIGILAP_OK);
            CHECK(mesh_count == 4 && mesh_k == 6);
            const char *mesh_row = NULL, *mesh_error = NULL;
            EXPECT(digilap_shape_dna_name(with_mesh, 3, &mesh_row, &mesh_error), DIGILAP_OK);
            CHECK(strcmp(mesh_row, "octahedron") == 0 && mesh_error == NULL);
            size_t mv = 1, mc = 0, ms = 0;
            double ma = 0.0, mvol = 0.0;
            EXPECT(digilap_shape_dna_measures(with_mesh, 3, &mv, &mc, &ms, &ma, &mvol),
                   DIGILAP_OK);
            /* Area 4√3·r², volume 4r³/3. */
            CHECK(mv == 0 && mc == 1 && ms == 6);
            CHECK(fabs(ma - 4.0 * sqrt(3.0) * r * r) < 1e-9 * ma);
            CHECK(fabs(mvol - 4.0 * r * r * r / 3.0) < 1e-9 * mvol);
            double mesh_ev[6];
            EXPECT(digilap_shape_dna_eigenvalues(with_mesh, 3, mesh_ev, 6), DIGILAP_OK);
            CHECK(fabs(mesh_ev[0]) < 1e-9 && mesh_ev[1] > 0.0 && mesh_ev[5] >= mesh_ev[1]);
            /* The same name twice is refused. */
            digilap_shape_dna *twice = NULL;
            EXPECT(digilap_shape_dna_compute_meshes(NULL, with_mesh, 1, mesh_names, mesh_v,
                                                    mesh_nv, mesh_t, mesh_nt, &dna_options,
                                                    &twice),
                   DIGILAP_INVALID_ARGUMENT);
            CHECK(twice == NULL);

            char surf_file[4300];
            snprintf(surf_file, sizeof surf_file, "%s/lh.white", dna_dir);
            CHECK(write_freesurfer_octahedron(surf_file, r) == 0);
            digilap_shape_dna *surfaces = NULL;
            EXPECT(digilap_shape_dna_compute_surfaces(NULL, NULL, NULL, &dna_options, &surfaces),
                   DIGILAP_NULL_POINTER);
            EXPECT(digilap_shape_dna_compute_surfaces(NULL, NULL, "/nonexistent-subject",
                                                      &dna_options, &surfaces),
                   DIGILAP_INVALID_ARGUMENT);
            EXPECT(digilap_shape_dna_compute_surfaces(NULL, NULL, dna_dir, &dna_options,
                                                      &surfaces),
                   DIGILAP_OK);
            EXPECT(digilap_shape_dna_info(surfaces, &mesh_count, &mesh_k), DIGILAP_OK);
            CHECK(mesh_count == 4);
            EXPECT(digilap_shape_dna_name(surfaces, 0, &mesh_row, &mesh_error), DIGILAP_OK);
            CHECK(strcmp(mesh_row, "lh-white-2d") == 0 && mesh_error == NULL);
            double surf_ev[6];
            EXPECT(digilap_shape_dna_eigenvalues(surfaces, 0, surf_ev, 6), DIGILAP_OK);
            for (int i = 0; i < 6; i++) CHECK(fabs(surf_ev[i] - mesh_ev[i]) <= 1e-9 * mesh_ev[5]);
            EXPECT(digilap_shape_dna_name(surfaces, 1, &mesh_row, &mesh_error), DIGILAP_OK);
            CHECK(strcmp(mesh_row, "rh-white-2d") == 0 && mesh_error != NULL);
            remove(surf_file);
            digilap_shape_dna_free(surfaces);
            digilap_shape_dna_free(with_mesh);
        }
        remove(dna_dir);

        /* Kernel signatures of the ball's 6 pairs. */
        size_t pk = 0, pn = 0;
        double pres = 0.0;
        EXPECT(digilap_eigenpairs_info(ball, &pk, &pn, &pres), DIGILAP_OK);
        double times[3], energies[2], sigma = 0.0;
        EXPECT(digilap_heat_times_default(NULL, 3, times, 3), DIGILAP_NULL_POINTER);
        EXPECT(digilap_heat_times_default(ball, 3, times, 2), DIGILAP_BUFFER_TOO_SMALL);
        EXPECT(digilap_heat_times_default(ball, 3, times, 3), DIGILAP_OK);
        CHECK(times[0] < times[1] && times[1] < times[2]);
        double *hks = malloc(sizeof(double) * 3 * pn);
        EXPECT(digilap_heat_kernel_signature(NULL, ball, times, 3, 0, hks, 3 * pn - 1),
               DIGILAP_BUFFER_TOO_SMALL);
        double bad_times[1] = {-1.0};
        EXPECT(digilap_heat_kernel_signature(NULL, ball, bad_times, 1, 0, hks, pn),
               DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_heat_kernel_signature(NULL, NULL, times, 3, 0, hks, 3 * pn),
               DIGILAP_NULL_POINTER);
        EXPECT(digilap_heat_kernel_signature(NULL, ball, times, 3, 1, hks, 3 * pn), DIGILAP_OK);
        double first = 0.0;
        for (size_t i = 0; i < pn; i++) first += hks[i];
        CHECK(first > 0.0);
        EXPECT(digilap_wave_energies_default(ball, 2, energies, 2, NULL), DIGILAP_NULL_POINTER);
        EXPECT(digilap_wave_energies_default(ball, 0, energies, 0, &sigma),
               DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_wave_energies_default(ball, 2, energies, 2, &sigma), DIGILAP_OK);
        CHECK(sigma > 0.0 && energies[0] < energies[1]);
        double *wks = malloc(sizeof(double) * 2 * pn);
        EXPECT(digilap_wave_kernel_signature(NULL, ball, energies, 2, 0.0, wks, 2 * pn),
               DIGILAP_INVALID_ARGUMENT);
        EXPECT(digilap_wave_kernel_signature(NULL, ball, energies, 2, sigma, wks, 2 * pn + 1),
               DIGILAP_BUFFER_TOO_SMALL);
        EXPECT(digilap_wave_kernel_signature(NULL, NULL, energies, 2, sigma, wks, 2 * pn),
               DIGILAP_NULL_POINTER);
        EXPECT(digilap_wave_kernel_signature(NULL, ball, energies, 2, sigma, wks, 2 * pn),
               DIGILAP_OK);
        CHECK(wks[0] >= 0.0);
        free(hks);
        free(wks);
        digilap_eigenpairs_free(ball);
        digilap_shape_dna_free(dna);
        digilap_shape_dna_free(NULL);
        digilap_image_free(label_image);
        free(labels);
    }

    free(xyz);
    free(mu);
    free(u);
    free(lu);
    free(adjacency);
    digilap_measures_free(measures);
    digilap_normals_free(normals);
    digilap_mesh_free(mesh);
    digilap_surface_free(surface);
    digilap_volume_free(volume);
    digilap_shape_free(shape);
    if (failures) {
        printf("%d checks failed\n", failures);
        return 1;
    }
    printf("all checks passed\n");
    return 0;
}
