/* Calls the CasADi-generated functions of fw_casadi.c (separate translation
 * unit: no inlining or hoisting across the call) and times them.
 * which: 0 residual, 1 jacobian, 2 hessian, 3 all three at once. */
#include <stdlib.h>
#include <time.h>
#include "fw_casadi.h"

typedef int (*fun_t)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
typedef int (*work_t)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);

static const fun_t FUNS[4] = {fw_res, fw_jac, fw_hes, fw_all};
static const work_t WORKS[4] = {fw_res_work, fw_jac_work, fw_hes_work, fw_all_work};

typedef struct {
    const casadi_real *arg[3];
    casadi_real *res[3];
    casadi_int *iw;
    casadi_real *w;
} call_t;

static call_t setup(int which, const double *v, const double *p, const double *lam,
                    double *r, double *J, double *H) {
    casadi_int n_arg, n_res, n_iw, n_w;
    WORKS[which](&n_arg, &n_res, &n_iw, &n_w);
    call_t c = {{v, p, lam}, {r, J, H}, malloc(sizeof(casadi_int) * (n_iw + 1)),
                malloc(sizeof(casadi_real) * (n_w + 1))};
    if (which == 1) c.res[0] = J;
    if (which == 2) c.res[0] = H;
    return c;
}

int fw_eval(int which, const double *v, const double *p, const double *lam, double *r, double *J, double *H) {
    call_t c = setup(which, v, p, lam, r, J, H);
    int rc = FUNS[which](c.arg, c.res, c.iw, c.w, 0);
    free(c.iw);
    free(c.w);
    return rc;
}

static double now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e9 + t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Median over batches of `batch` calls of the time per call (ns), about `calls` calls in all. */
double fw_median_ns(int which, const double *v, const double *p, const double *lam, double *r, double *J,
                    double *H, long calls, int batch) {
    call_t c = setup(which, v, p, lam, r, J, H);
    fun_t f = FUNS[which];
    long nb = calls / batch > 0 ? calls / batch : 1;
    double *t = malloc(sizeof(double) * nb);
    for (int i = 0; i < batch; i++) f(c.arg, c.res, c.iw, c.w, 0); /* warm-up */
    for (long b = 0; b < nb; b++) {
        double t0 = now_ns();
        for (int i = 0; i < batch; i++) f(c.arg, c.res, c.iw, c.w, 0);
        t[b] = (now_ns() - t0) / batch;
    }
    qsort(t, nb, sizeof(double), cmp);
    double med = t[nb / 2];
    free(t);
    free(c.iw);
    free(c.w);
    return med;
}
