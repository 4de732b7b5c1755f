/* The onboard allocator from C: load a compiled rover (`quasistatic compile MODEL -o
 * ROVER.qsc`), run one allocation at its default state (or at the values given on the
 * command line, in the model's state order), print the status, the certificate and the
 * torques. Built and run by .ci/run:
 *   cc -I crates/onboard/include crates/onboard/examples/c/allocate.c \
 *      target/release/libqs_onboard.a -lm -lpthread -ldl -o allocate
 *   ./allocate shrimp.qsc
 */
#include <stdio.h>
#include <stdlib.h>
#include "quasistatic.h"

static const char *status_name(uint32_t s) {
    static const char *names[] = {"optimal", "uncertified", "last_certified", "infeasible",
                                  "state_open", "degenerate", "not_equilibrium", "bad_input",
                                  "failed"};
    return s < 9 ? names[s] : "unknown";
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s ROVER.qsc [STATE VALUES...]\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "rb");
    if (!f) {
        perror(argv[1]);
        return 1;
    }
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *blob = malloc((size_t)len);
    if (!blob || fread(blob, 1, (size_t)len, f) != (size_t)len) {
        fprintf(stderr, "cannot read %s\n", argv[1]);
        return 1;
    }
    fclose(f);
    /* The caller owns every byte: the blob, the allocator's memory, the arrays. */
    size_t bytes = qs_required_bytes(blob, (size_t)len);
    if (bytes == 0) {
        fprintf(stderr, "%s is not a compiled rover\n", argv[1]);
        return 1;
    }
    void *memory = aligned_alloc(16, (bytes + 15) / 16 * 16);
    uint32_t error = 0;
    QsAllocator *a = qs_allocator_init(blob, (size_t)len, memory, bytes, &error);
    if (!a) {
        fprintf(stderr, "cannot load %s (error %u)\n", argv[1], error);
        return 1;
    }
    QsSizes sizes = qs_sizes(a);
    double *state = calloc(sizes.states, sizeof(double));
    double *torques = calloc(sizes.motors, sizeof(double));
    double *normals = calloc(sizes.wheels, sizeof(double));
    qs_default_state(a, state, sizes.states);
    for (int k = 2; k < argc && (size_t)(k - 2) < sizes.states; k++) {
        state[k - 2] = atof(argv[k]);
    }
    /* The angles given, the loops closed from them (a sensed bogie angle moves its links). */
    if (!qs_close(a, state, sizes.states)) {
        fprintf(stderr, "the state's loops do not close\n");
    }
    QsResult r;
    uint32_t status = qs_allocate(a, state, sizes.states, torques, sizes.motors, normals,
                                  sizes.wheels, &r);
    printf("status %s, certified %u, ratio in [%.12g, %.12g], %u LPs, %u linearisations, "
           "%zu bytes of memory\n",
           status_name(status), r.certified, r.lower, r.upper, r.lps, r.linearisations, bytes);
    for (size_t j = 0; j < sizes.motors; j++) {
        printf("torque %zu: %.9g N m\n", j, torques[j]);
    }
    for (size_t i = 0; i < sizes.wheels; i++) {
        printf("normal %zu: %.9g N\n", i, normals[i]);
    }
    free(state);
    free(torques);
    free(normals);
    free(memory);
    free(blob);
    return status == QS_OPTIMAL ? 0 : 3;
}
