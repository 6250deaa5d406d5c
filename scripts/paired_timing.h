/* Paired timing of two implementations of one function in one process, for the peer
   comparisons (scripts/compare-casadi.sh, scripts/compare-pinocchio.sh): both sides are
   called through a function pointer on the same PT_STATES states (cycling), after a warm-up,
   in `rounds` rounds that alternate the order (A then B, B then A); a round's figure for a
   side is the median of PT_REPS timed runs of `calls` calls. A ratio rests on the rounds:
   printed are each side's median ns per call over the rounds and the median, min and max of
   the rounds' ratios A / B. C99 and C++. */
#ifndef PAIRED_TIMING_H
#define PAIRED_TIMING_H
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define PT_STATES 64
#define PT_REPS 5
#define PT_MAX_ROUNDS 101

typedef void (*pt_call)(int state);

static double pt_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int pt_cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double pt_median(double *v, int n) {
  qsort(v, (size_t)n, sizeof v[0], pt_cmp);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* ns per call of `calls` calls of f. */
static double pt_run(pt_call f, long calls) {
  double t = pt_now();
  for (long c = 0; c < calls; c++) f((int)(c % PT_STATES));
  return (pt_now() - t) * 1e9 / (double)calls;
}

/* The median of PT_REPS runs. */
static double pt_figure(pt_call f, long calls) {
  double ns[PT_REPS];
  for (int r = 0; r < PT_REPS; r++) ns[r] = pt_run(f, calls);
  return pt_median(ns, PT_REPS);
}

/* Calls per run so that one run of f takes about `seconds`. */
static long pt_calibrate(pt_call f, double seconds) {
  long calls = PT_STATES;
  for (;;) {
    double t = pt_now();
    pt_run(f, calls);
    double el = pt_now() - t;
    if (el > seconds / 4 || calls > (1L << 30)) {
      long c = (long)((double)calls * seconds / (el > 1e-9 ? el : 1e-9));
      return c < PT_STATES ? PT_STATES : c;
    }
    calls *= 2;
  }
}

/* Times a against b within about `seconds` and prints `"name": {...}` (a JSON member). */
static void pt_pair(const char *name, pt_call a, pt_call b, double seconds, int rounds, int first) {
  if (rounds < 1) rounds = 1;
  if (rounds > PT_MAX_ROUNDS) rounds = PT_MAX_ROUNDS;
  /* A tenth of the budget warms both up (caches, branch predictors, clock); the rest is
     2 × rounds × PT_REPS runs. */
  double run = 0.9 * seconds / (2.0 * rounds * PT_REPS);
  long ca = pt_calibrate(a, run), cb = pt_calibrate(b, run);
  double warm = pt_now();
  while (pt_now() - warm < 0.1 * seconds) {
    pt_run(a, ca / 4 + 1);
    pt_run(b, cb / 4 + 1);
  }
  double fa[PT_MAX_ROUNDS], fb[PT_MAX_ROUNDS], ratio[PT_MAX_ROUNDS];
  for (int r = 0; r < rounds; r++) {
    if (r % 2 == 0) {
      fa[r] = pt_figure(a, ca);
      fb[r] = pt_figure(b, cb);
    } else {
      fb[r] = pt_figure(b, cb);
      fa[r] = pt_figure(a, ca);
    }
    ratio[r] = fa[r] / fb[r];
  }
  double ma = pt_median(fa, rounds), mb = pt_median(fb, rounds), mr = pt_median(ratio, rounds);
  printf("%s\"%s\": {\"a_ns\": %.3f, \"b_ns\": %.3f, \"ratio_median\": %.4f, \"ratio_min\": %.4f, \"ratio_max\": %.4f, \"rounds\": %d}",
         first ? "" : ", ", name, ma, mb, mr, ratio[0], ratio[rounds - 1], rounds);
}
#endif
