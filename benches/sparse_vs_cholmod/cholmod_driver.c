/* CHOLMOD's default analyse + factorize + solve on a Matrix Market file,
 * timed, for benches/sparse_vs_cholmod.sh only (not part of the crate).
 * usage: cholmod_driver A.mtx REPEAT
 * prints one JSON line: n, nnz_l, ordering, analyze_s, factor_s, solve_s
 * (medians over REPEAT), relative_residual (b = A 1). */
#include <cholmod.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <math.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n) {
    qsort(v, n, sizeof(double), cmp);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int main(int argc, char **argv) {
    if (argc < 3) { fprintf(stderr, "usage: %s A.mtx REPEAT\n", argv[0]); return 2; }
    int repeat = atoi(argv[2]);
    if (repeat < 1) repeat = 1;
    FILE *f = fopen(argv[1], "r");
    if (!f) { perror(argv[1]); return 1; }
    cholmod_common c;
    cholmod_start(&c);
    cholmod_sparse *A = cholmod_read_sparse(f, &c);
    fclose(f);
    if (!A) { fprintf(stderr, "cannot read %s\n", argv[1]); return 1; }
    int n = (int)A->nrow;
    cholmod_dense *ones = cholmod_ones(n, 1, CHOLMOD_REAL, &c);
    cholmod_dense *b = cholmod_zeros(n, 1, CHOLMOD_REAL, &c);
    double alpha[2] = {1, 0}, beta[2] = {0, 0};
    cholmod_sdmult(A, 0, alpha, beta, ones, b, &c);
    double *ta = malloc(repeat * sizeof(double)), *tf = malloc(repeat * sizeof(double)),
           *ts = malloc(repeat * sizeof(double));
    double resid = 0, lnz = 0, fl = 0;
    int ordering = -1, is_super = 0;
    for (int r = 0; r < repeat; r++) {
        double t0 = now();
        cholmod_factor *L = cholmod_analyze(A, &c);
        double t1 = now();
        cholmod_factorize(A, L, &c);
        double t2 = now();
        if (c.status != CHOLMOD_OK) { fprintf(stderr, "cholmod status %d\n", c.status); return 1; }
        cholmod_dense *x = cholmod_solve(CHOLMOD_A, L, b, &c);
        double t3 = now();
        ta[r] = t1 - t0; tf[r] = t2 - t1; ts[r] = t3 - t2;
        /* residual b - A x */
        cholmod_dense *res = cholmod_copy_dense(b, &c);
        double m1[2] = {-1, 0}, one[2] = {1, 0};
        cholmod_sdmult(A, 0, m1, one, x, res, &c);
        resid = cholmod_norm_dense(res, 2, &c) / cholmod_norm_dense(b, 2, &c);
        lnz = c.lnz; fl = c.fl; ordering = L->ordering; is_super = L->is_super;
        cholmod_free_dense(&res, &c);
        cholmod_free_dense(&x, &c);
        cholmod_free_factor(&L, &c);
    }
    const char *names[] = {"natural", "given", "AMD", "METIS", "NESDIS", "COLAMD", "postordered"};
    const char *oname = (ordering >= 0 && ordering <= 6) ? names[ordering] : "?";
    printf("{\"n\": %d, \"nnz_l\": %.0f, \"flops\": %.6g, \"ordering\": \"%s\", \"supernodal\": %d, "
           "\"analyze_s\": %.6f, \"factor_s\": %.6f, \"solve_s\": %.6f, \"relative_residual\": %.3e}\n",
           n, lnz, fl, oname, is_super, median(ta, repeat), median(tf, repeat), median(ts, repeat), resid);
    cholmod_free_sparse(&A, &c);
    cholmod_free_dense(&ones, &c);
    cholmod_free_dense(&b, &c);
    cholmod_finish(&c);
    return 0;
}
