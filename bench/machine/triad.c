/* Memory bandwidth on 1 and 2 cores: a[i] = b[i] + 1.5 c[i] over three 128 MiB arrays,
   best of 8, counting 3 × 8 bytes per element (docs/performance.md).
   gcc -O2 -fopenmp triad.c -o triad && ./triad */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#define N (1L << 24)
int main(void) {
    double *a = malloc(N * 8), *b = malloc(N * 8), *c = malloc(N * 8);
#pragma omp parallel for
    for (long i = 0; i < N; i++) { a[i] = 1; b[i] = 2; c[i] = 3; }
    for (int t = 1; t <= 2; t++) {
        omp_set_num_threads(t);
        double best = 1e9;
        for (int r = 0; r < 8; r++) {
            double s = omp_get_wtime();
#pragma omp parallel for
            for (long i = 0; i < N; i++) a[i] = b[i] + 1.5 * c[i];
            double e = omp_get_wtime() - s;
            if (e < best) best = e;
        }
        printf("threads %d triad %.1f GB/s\n", t, 3.0 * N * 8 / best / 1e9);
    }
    return a[7] > 0 ? 0 : 1;
}
