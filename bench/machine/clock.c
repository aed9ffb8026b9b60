/* The clock rate the machine gives one core, from a loop of dependent 1-cycle adds
   (docs/performance.md, What bounds a step). gcc -O1 clock.c -o clock && ./clock */
#include <stdio.h>
#include <time.h>
int main(void) {
    struct timespec a, b;
    long n = 2000000000L, x = 0;
    clock_gettime(CLOCK_MONOTONIC, &a);
    __asm__ volatile("1: addq $1, %0; subq $1, %1; jnz 1b" : "+r"(x), "+r"(n));
    clock_gettime(CLOCK_MONOTONIC, &b);
    double t = (b.tv_sec - a.tv_sec) + (b.tv_nsec - a.tv_nsec) * 1e-9;
    printf("%.2f GHz (one loop iteration per cycle)\n", 2e9 / t / 1e9);
    return 0;
}
