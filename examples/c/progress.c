#define _POSIX_C_SOURCE 199309L /* clock_gettime */
/* Progress and cancellation in plain C: the bunny pipeline in a context of 2 threads, with a
 * text progress bar on stderr driven by the context's callback.
 *
 *   example_c_progress [file.vol] [cancel_after_seconds]
 *
 * With a second argument, the eigenpairs call is cancelled that many seconds after it starts
 * (the callback returns non-zero): the program prints how long the library took to stop and
 * fails if it was 0.5 s or more, or if the call was not cancelled. */
#include "digilap.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define TRY(call)                                                              \
    do {                                                                       \
        digilap_status s_ = (call);                                            \
        if (s_ != DIGILAP_OK) {                                                \
            fprintf(stderr, "%s failed (%d): %s\n", #call, (int)s_,             \
                    digilap_last_error());                                     \
            exit(1);                                                           \
        }                                                                      \
    } while (0)

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The callback's state: when to cancel (< 0: never) and when it asked to. */
typedef struct {
    double cancel_at;
    double asked;
    int reports;
} progress_state;

/* Draws "stage [=====     ]  50%" on stderr; returns non-zero to cancel. */
static int show_progress(void *user, double fraction, const char *stage) {
    progress_state *state = (progress_state *)user;
    static const char bar[] = "========================================";
    const int width = (int)(sizeof bar - 1);
    int filled = (int)(fraction * width + 0.5);
    fprintf(stderr, "\r%-30s [%.*s%*s] %3.0f%%", stage, filled, bar, width - filled, "",
            100.0 * fraction);
    if (fraction >= 1.0) fputc('\n', stderr);
    state->reports++;
    if (state->cancel_at >= 0 && now() >= state->cancel_at) {
        if (state->asked == 0) state->asked = now();
        return 1;
    }
    return 0;
}

int main(int argc, char **argv) {
    const char *path = argc > 1 ? argv[1] : "data/bunny-64.vol";
    const double cancel_after = argc > 2 ? atof(argv[2]) : -1.0;
    progress_state state = {-1.0, 0.0, 0};

    digilap_context_options options;
    TRY(digilap_context_options_default(&options, sizeof options));
    options.threads = 2;
    options.progress = show_progress;
    options.progress_user = &state;
    digilap_context *ctx;
    TRY(digilap_context_new(&options, &ctx));

    digilap_volume *volume;
    digilap_surface *surface;
    digilap_normals *normals;
    digilap_measures *measures;
    digilap_operator *op;
    TRY(digilap_volume_read_vol(ctx, path, &volume));
    TRY(digilap_surface_extract(ctx, volume, DIGILAP_ADJACENCY_INTERIOR, &surface));
    TRY(digilap_normals_estimate(ctx, surface, DIGILAP_NORMALS_II, 6.0, NULL, &normals));
    TRY(digilap_measures_new(ctx, surface, normals, &measures));
    digilap_operator_params params;
    TRY(digilap_operator_params_default(&params, sizeof params));
    params.time = DIGILAP_TIME_VALUE;
    params.time_value = 3.0;
    TRY(digilap_operator_new(ctx, surface, NULL, measures, NULL, &params, &op));

    int status = 0;
    digilap_eigenpairs *pairs = NULL;
    if (cancel_after >= 0) state.cancel_at = now() + cancel_after;
    digilap_status s = digilap_eigenpairs_compute(ctx, op, 20, 0, 1e-10, &pairs);
    if (s == DIGILAP_CANCELLED) {
        double latency = now() - state.asked;
        char message[256];
        digilap_context_last_error(ctx, message, sizeof message, NULL);
        fputc('\n', stderr);
        printf("eigenpairs cancelled after %.2f s (%s): the library stopped %.3f s after the "
               "request, %d reports\n",
               cancel_after, message, latency, state.reports);
        status = latency < 0.5 && pairs == NULL ? 0 : 1;
    } else if (s == DIGILAP_OK) {
        double values[20];
        TRY(digilap_eigenpairs_values(pairs, values, 20));
        printf("%s: λ1 = %.6f, λ19 = %.6f (%d progress reports)\n", path, values[1], values[19],
               state.reports);
        status = cancel_after >= 0; /* asked to cancel, but the call finished first */
        if (status) printf("the call finished before the cancellation request\n");
    } else {
        fprintf(stderr, "eigenpairs failed (%d): %s\n", (int)s, digilap_last_error());
        status = 1;
    }
    digilap_eigenpairs_free(pairs);
    digilap_operator_free(op);
    digilap_measures_free(measures);
    digilap_normals_free(normals);
    digilap_surface_free(surface);
    digilap_volume_free(volume);
    digilap_context_free(ctx);
    return status;
}
