/* The heat operator L_h^* converges on the unit sphere: for u = z (on the sphere), Δu = −2u.
 * Prints the relative l2 error of L_h^* u against −2u for decreasing h (exact measures, the
 * paper's kernel time) and fails unless it decreases. */
#include "digilap.h"

#include <math.h>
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

static double heat_error(const digilap_shape *sphere, double h, size_t *count) {
    digilap_volume *volume;
    digilap_surface *surface;
    digilap_normals *normals;
    digilap_measures *measures;
    digilap_operator *op;
    digilap_operator_params params;
    TRY(digilap_volume_from_shape(NULL, sphere, h, &volume));
    TRY(digilap_surface_extract(NULL, volume, DIGILAP_ADJACENCY_INTERIOR, &surface));
    TRY(digilap_normals_estimate(NULL, surface, DIGILAP_NORMALS_EXACT, 0.0, sphere, &normals));
    TRY(digilap_measures_new(NULL, surface, normals, &measures));
    TRY(digilap_operator_params_default(&params, sizeof params)); /* heat, t = 0.1·ℓ²·(h/ℓ)^(1/3), fast, ε = 1e-9 */
    TRY(digilap_operator_new(NULL, surface, NULL, measures, sphere, &params, &op));
    size_t n;
    TRY(digilap_surface_size(surface, &n));
    double *xyz = malloc(3 * n * sizeof *xyz), *u = malloc(n * sizeof *u),
           *lu = malloc(n * sizeof *lu);
    TRY(digilap_surface_centroids(surface, xyz, 3 * n));
    for (size_t i = 0; i < n; i++) {
        double r = sqrt(xyz[3 * i] * xyz[3 * i] + xyz[3 * i + 1] * xyz[3 * i + 1] +
                        xyz[3 * i + 2] * xyz[3 * i + 2]);
        u[i] = xyz[3 * i + 2] / r; /* z of the projection on the sphere */
    }
    TRY(digilap_operator_apply(NULL, op, u, n, lu, n));
    double err = 0, ref = 0;
    for (size_t i = 0; i < n; i++) {
        err += (lu[i] + 2 * u[i]) * (lu[i] + 2 * u[i]);
        ref += 4 * u[i] * u[i];
    }
    free(xyz);
    free(u);
    free(lu);
    digilap_operator_free(op);
    digilap_measures_free(measures);
    digilap_normals_free(normals);
    digilap_surface_free(surface);
    digilap_volume_free(volume);
    *count = n;
    return sqrt(err / ref);
}

int main(void) {
    digilap_shape *sphere;
    TRY(digilap_shape_from_spec("sphere", &sphere));
    printf("digilap %s: heat operator on the unit sphere, u = z\n", digilap_version());
    double previous = INFINITY;
    int ok = 1;
    for (double h = 0.2; h > 0.04; h /= 2) {
        size_t n;
        double e = heat_error(sphere, h, &n);
        printf("h = %.4f  surfels = %6zu  relative l2 error = %.4f\n", h, n, e);
        ok = ok && e < previous;
        previous = e;
    }
    digilap_shape_free(sphere);
    return ok ? 0 : 1;
}
