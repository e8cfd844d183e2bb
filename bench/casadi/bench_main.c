/*
 * Timing harness for CasADi-generated C (see codegen_bench.py).
 *
 * Build (done by codegen_bench.py):
 *   gcc -O3 -march=native -Ibuild -o build/bench bench_main.c build/youbot_casadi.c -lm
 *
 * The generated code lives in its own translation unit (no LTO), so the calls
 * cannot be inlined or hoisted; in addition every call gets a different input
 * (cycling through NIN states from bench_inputs.h) and one output entry of each
 * call is accumulated into a sink that is printed at the end.
 *
 * Usage:
 *   bench            time every function: "name median_ns min_ns max_ns n_calls"
 *                    (repetitions interleaved across the functions)
 *   bench --check    print the outputs at the first NCHECK inputs (%.17g), for
 *                    comparison with CasADi's own evaluation
 *   bench REPS MIN_MS   override repetitions (default 21) and the minimum
 *                    duration of one repetition (default 50 ms)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "youbot_casadi.h"
#include "bench_inputs.h" /* NIN, NS, NW, BENCH_S[NIN][NS], BENCH_W[NIN][NW] */
#include "bench_funcs.h"  /* BENCH_FUNCS: X(name) for each generated function */

#define NCHECK 4

typedef int (*eval_fn)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
typedef int (*work_fn)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);
typedef casadi_int (*n_out_fn)(void);
typedef const casadi_int *(*sparsity_fn)(casadi_int);

typedef struct {
    const char *name;
    eval_fn eval;
    work_fn work;
    n_out_fn n_out;
    sparsity_fn sparsity_out;
} bench_fn;

#define X(fname) {#fname, fname, fname##_work, fname##_n_out, fname##_sparsity_out},
static const bench_fn FUNCS[] = {BENCH_FUNCS};
#undef X
#define NFUNCS ((int)(sizeof(FUNCS) / sizeof(FUNCS[0])))

/* Number of stored nonzeros of a CasADi compressed sparsity pattern:
 * {nrow, ncol, 1} means dense, else {nrow, ncol, colind[ncol+1], row[nnz]}. */
static casadi_int sp_nnz(const casadi_int *sp) {
    casadi_int nrow = sp[0], ncol = sp[1];
    if (sp[2] == 1) return nrow * ncol;
    return sp[2 + ncol];
}

typedef struct {
    const casadi_real **arg;
    casadi_real **res;
    casadi_int *iw;
    casadi_real *w;
    casadi_int n_out;
    casadi_int nnz[8];
} workspace;

static void ws_alloc(const bench_fn *fn, workspace *ws) {
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    fn->work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    ws->arg = calloc((size_t)sz_arg + 1, sizeof(*ws->arg));
    ws->res = calloc((size_t)sz_res + 1, sizeof(*ws->res));
    ws->iw = calloc((size_t)sz_iw + 1, sizeof(*ws->iw));
    ws->w = calloc((size_t)sz_w + 1, sizeof(*ws->w));
    ws->n_out = fn->n_out();
    if (ws->n_out > 8) { fprintf(stderr, "too many outputs\n"); exit(1); }
    for (casadi_int k = 0; k < ws->n_out; ++k) {
        ws->nnz[k] = sp_nnz(fn->sparsity_out(k));
        ws->res[k] = calloc((size_t)ws->nnz[k] + 1, sizeof(casadi_real));
    }
}

static double now_s(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Runs n calls, cycling through the inputs; returns elapsed seconds. */
static double run(const bench_fn *fn, workspace *ws, long n, double *sink) {
    double acc = 0.0;
    casadi_real *last = ws->res[ws->n_out - 1];
    casadi_int nlast = ws->nnz[ws->n_out - 1];
    double t0 = now_s();
    for (long i = 0; i < n; ++i) {
        int k = (int)(i % NIN);
        ws->arg[0] = BENCH_S[k];
        ws->arg[1] = BENCH_W[k];
        fn->eval(ws->arg, ws->res, ws->iw, ws->w, 0);
        acc += ws->res[0][k % ws->nnz[0]] + last[(i * 7) % nlast];
    }
    double t1 = now_s();
    *sink += acc;
    return t1 - t0;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    int reps = 21;
    double min_s = 0.05;
    if (argc > 1 && strcmp(argv[1], "--check") == 0) {
        for (int f = 0; f < NFUNCS; ++f) {
            workspace ws;
            ws_alloc(&FUNCS[f], &ws);
            for (int k = 0; k < NCHECK && k < NIN; ++k) {
                ws.arg[0] = BENCH_S[k];
                ws.arg[1] = BENCH_W[k];
                FUNCS[f].eval(ws.arg, ws.res, ws.iw, ws.w, 0);
                for (casadi_int o = 0; o < ws.n_out; ++o) {
                    printf("%s %d %lld", FUNCS[f].name, k, (long long)o);
                    for (casadi_int j = 0; j < ws.nnz[o]; ++j) printf(" %.17g", ws.res[o][j]);
                    printf("\n");
                }
            }
        }
        return 0;
    }
    if (argc > 1) reps = atoi(argv[1]);
    if (argc > 2) min_s = atof(argv[2]) * 1e-3;
    if (reps < 1) reps = 1;

    double sink = 0.0;
    workspace ws[16];
    long n[16];
    double *t = malloc(sizeof(double) * (size_t)reps * NFUNCS);
    if (NFUNCS > 16) { fprintf(stderr, "too many functions\n"); return 1; }
    /* warm up (CPU clock, caches) and calibrate: double n until one
     * repetition lasts at least min_s */
    for (int f = 0; f < NFUNCS; ++f) {
        ws_alloc(&FUNCS[f], &ws[f]);
        n[f] = 256;
        while (run(&FUNCS[f], &ws[f], n[f], &sink) < min_s) n[f] *= 2;
    }
    /* repetitions interleaved across functions, so that slow phases of a
     * noisy (virtual) machine hit all functions alike */
    for (int r = 0; r < reps; ++r)
        for (int f = 0; f < NFUNCS; ++f)
            t[f * reps + r] = 1e9 * run(&FUNCS[f], &ws[f], n[f], &sink) / (double)n[f];
    for (int f = 0; f < NFUNCS; ++f) {
        double *tf = t + f * reps;
        qsort(tf, (size_t)reps, sizeof(double), cmp_double);
        printf("%s %.2f %.2f %.2f %ld\n", FUNCS[f].name, tf[reps / 2], tf[0], tf[reps - 1], n[f]);
    }
    fprintf(stderr, "sink %g\n", sink);
    free(t);
    return 0;
}
