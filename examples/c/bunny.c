/* A bunny pipeline: .vol → surface → II normals → measures → heat operator (t = 3 voxel²)
 * → one implicit diffusion step, geodesic distance and the first 10 eigenvalues. */
#include "digilap.h"

#include <stdio.h>
#include <stdlib.h>

#define TRY(call)                                                              \
    do {                                                                       \
        digilap_status s_ = (call);                                            \
        if (s_ != DIGILAP_OK) {                                                \
            fprintf(stderr, "%s failed (%d): %s\n", #call, (int)s_,             \
                    digilap_last_error());                                     \
            exit(1);                                                           \
        }                                                                      \
    } while (0)

int main(int argc, char **argv) {
    const char *path = argc > 1 ? argv[1] : "data/bunny-64.vol";
    digilap_volume *volume;
    digilap_surface *surface;
    digilap_normals *normals;
    digilap_measures *measures;
    digilap_operator *op;
    digilap_eigenpairs *pairs;
    TRY(digilap_volume_read_vol(NULL, path, &volume));
    TRY(digilap_surface_extract(NULL, volume, DIGILAP_ADJACENCY_INTERIOR, &surface));
    size_t n;
    TRY(digilap_surface_size(surface, &n));
    TRY(digilap_normals_estimate(NULL, surface, DIGILAP_NORMALS_II, 6.0, NULL, &normals));
    TRY(digilap_measures_new(NULL, surface, normals, &measures));
    digilap_operator_params params;
    TRY(digilap_operator_params_default(&params, sizeof params));
    params.time = DIGILAP_TIME_VALUE;
    params.time_value = 3.0;
    TRY(digilap_operator_new(NULL, surface, NULL, measures, NULL, &params, &op));

    double *mu = malloc(n * sizeof *mu), *g = calloc(n, sizeof *g), *out = malloc(n * sizeof *out);
    TRY(digilap_measures_copy(measures, mu, n));
    g[0] = 1.0 / mu[0]; /* a unit mass on surfel 0 */
    size_t iterations = 0;
    TRY(digilap_diffusion_step(NULL, op, g, n, 30.0, 1e-10, 1000, out, n, &iterations));
    double mass = 0;
    for (size_t i = 0; i < n; i++) mass += mu[i] * out[i];
    printf("%s: %zu surfels; diffusion step: %zu CG iterations, mass %.12f\n", path, n,
           iterations, mass);

    uint32_t source = 0;
    TRY(digilap_geodesic_distance(NULL, op, normals, &source, 1, 0.0, out, n));
    double far = 0;
    for (size_t i = 0; i < n; i++) far = out[i] > far ? out[i] : far;
    printf("geodesic distance from surfel 0: farthest surfel at %.2f voxels\n", far);

    TRY(digilap_eigenpairs_compute(NULL, op, 10, 0, 1e-10, &pairs));
    double values[10], residual;
    size_t k, dim;
    TRY(digilap_eigenpairs_values(pairs, values, 10));
    TRY(digilap_eigenpairs_info(pairs, &k, &dim, &residual));
    printf("first eigenvalues:");
    for (int i = 0; i < 10; i++) printf(" %.5f", values[i]);
    printf("\nresidual max %.1e\n", residual);

    free(mu);
    free(g);
    free(out);
    digilap_eigenpairs_free(pairs);
    digilap_operator_free(op);
    digilap_measures_free(measures);
    digilap_normals_free(normals);
    digilap_surface_free(surface);
    digilap_volume_free(volume);
    return (mass > 0.999999 && mass < 1.000001 && far > 10 && residual < 1e-6) ? 0 : 1;
}
