/* Consumer check (C): the installed header and library, version macros, one operator. */
#include <digilap.h>
#include <stdio.h>
#include <string.h>

int main(void) {
    if (strcmp(digilap_version(), DIGILAP_VERSION_STRING) != 0) return 1;
    digilap_shape *shape = NULL;
    digilap_volume *volume = NULL;
    digilap_surface *surface = NULL;
    digilap_operator *op = NULL;
    digilap_operator_params params;
    if (digilap_shape_from_spec("sphere", &shape) != DIGILAP_OK) return 1;
    if (digilap_volume_from_shape(NULL, shape, 0.2, &volume) != DIGILAP_OK) return 1;
    if (digilap_surface_extract(NULL, volume, DIGILAP_ADJACENCY_INTERIOR, &surface) != DIGILAP_OK) return 1;
    digilap_operator_params_default(&params, sizeof params);
    params.kind = DIGILAP_OP_COMBI;
    if (digilap_operator_new(NULL, surface, NULL, NULL, NULL, &params, &op) != DIGILAP_OK) return 1;
    size_t n = 0;
    digilap_operator_size(op, &n);
    if (digilap_operator_apply(NULL, op, NULL, n, NULL, n) != DIGILAP_NULL_POINTER) return 1;
    printf("consumer (C): digilap %d.%d.%d, %zu surfels\n", DIGILAP_VERSION_MAJOR,
           DIGILAP_VERSION_MINOR, DIGILAP_VERSION_PATCH, n);
    digilap_operator_free(op);
    digilap_surface_free(surface);
    digilap_volume_free(volume);
    digilap_shape_free(shape);
    return n == 438 ? 0 : 1;
}
