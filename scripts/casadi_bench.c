/* Times CasADi-generated fj_M, fj_n, fj_g as `flexjoint bench` times its functions: 64
   states uniform in [-2, 2], calls cycling through them, the median of 15 repetitions in
   ns per call. Usage: casadi_bench N SECONDS -> one line of JSON. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "dyn.h"

#define STATES 64
#define REPS 15
#define MAXN 32

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double q[STATES][MAXN], qd[STATES][MAXN], out[MAXN * MAXN];
static volatile double sink;

typedef int (*fn_t)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);

#define WORK (1 << 16)
static casadi_int iw[WORK];
static casadi_real w[WORK];

static void run(fn_t f, long calls) {
  for (long c = 0; c < calls; c++) {
    int k = (int)(c % STATES);
    const casadi_real *arg[2] = {q[k], qd[k]};
    casadi_real *res[1] = {out};
    f(arg, res, iw, w, 0);
    sink = out[0];
  }
}

static void time_fn(const char *name, fn_t f, double budget, int first) {
  long calls = STATES;
  for (;;) {
    double t = now();
    run(f, calls);
    double el = now() - t;
    if (el > budget / REPS / 4) {
      calls = (long)(calls * (budget / REPS) / el);
      if (calls < STATES) calls = STATES;
      break;
    }
    calls *= 2;
  }
  double ns[REPS];
  for (int r = 0; r < REPS; r++) {
    double t = now();
    run(f, calls);
    ns[r] = (now() - t) * 1e9 / calls;
  }
  qsort(ns, REPS, sizeof ns[0], cmp);
  printf("%s\"%s\":{\"ns_median\":%.3f,\"ns_min\":%.3f,\"ns_max\":%.3f}", first ? "" : ",", name, ns[REPS / 2], ns[0],
         ns[REPS - 1]);
}

typedef int (*work_t)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);

static int fits(work_t work) {
  casadi_int a, r, i, wk;
  return work(&a, &r, &i, &wk) == 0 && a <= 2 && r <= 1 && i <= WORK && wk <= WORK;
}

int main(int argc, char **argv) {
  if (argc != 3) return 2;
  int n = atoi(argv[1]);
  double seconds = atof(argv[2]);
  if (n < 1 || n > MAXN) return 2;
  unsigned long long x = 0x2545F4914F6CDD1Dull;
  for (int k = 0; k < STATES; k++)
    for (int j = 0; j < n; j++) {
      x ^= x << 13; x ^= x >> 7; x ^= x << 17;
      q[k][j] = -2.0 + 4.0 * (double)(x >> 11) / 9007199254740992.0;
      x ^= x << 13; x ^= x >> 7; x ^= x << 17;
      qd[k][j] = -2.0 + 4.0 * (double)(x >> 11) / 9007199254740992.0;
    }
  if (!fits(fj_M_work) || !fits(fj_n_work) || !fits(fj_g_work)) {
    fprintf(stderr, "casadi_bench: a function needs more work memory than %d\n", WORK);
    return 1;
  }
  printf("{\"functions\":{");
  time_fn("M", fj_M, seconds / 3, 1);
  time_fn("n", fj_n, seconds / 3, 0);
  time_fn("g", fj_g, seconds / 3, 0);
  printf("}}\n");
  return 0;
}
