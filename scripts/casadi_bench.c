/* flexjoint's generated M, n, g (its C library, generate --c-api) against CasADi-generated
   fj_M, fj_n, fj_g, timed in this one process by scripts/paired_timing.h: the same 64 states
   uniform in [-2, 2] (flexjoint bench's generator), warm-up, interleaved rounds, the median,
   min and max of the rounds' ratios flexjoint / CasADi.
   Built with -DROBOT_H='"ur5.h"' -DFJ(x)=ur5_##x by scripts/compare-casadi.sh.
   Usage: casadi_bench N SECONDS ROUNDS -> one line of JSON. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "paired_timing.h"
#include "dyn.h"
#include ROBOT_H

#define MAXN 32
#define WORK (1 << 16)

static double q[PT_STATES][MAXN], qd[PT_STATES][MAXN], out[MAXN * MAXN];
static volatile double sink;
static casadi_int iw[WORK];
static casadi_real w[WORK];

typedef int (*fn_t)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);

static void casadi(fn_t f, int k) {
  const casadi_real *arg[2] = {q[k], qd[k]};
  casadi_real *res[1] = {out};
  f(arg, res, iw, w, 0);
  sink = out[0];
}

static void ca_M(int k) { casadi(fj_M, k); }
static void ca_n(int k) { casadi(fj_n, k); }
static void ca_g(int k) { casadi(fj_g, k); }
static void fj_mass(int k) { FJ(mass_matrix)(q[k], out); sink = out[0]; }
static void fj_bias(int k) { FJ(nonlinear_effects)(q[k], qd[k], out); sink = out[0]; }
static void fj_gravity(int k) { FJ(gravity_torque)(q[k], out); sink = out[0]; }

typedef int (*work_t)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);

static int fits(work_t work) {
  casadi_int a, r, i, wk;
  return work(&a, &r, &i, &wk) == 0 && a <= 2 && r <= 1 && i <= WORK && wk <= WORK;
}

int main(int argc, char **argv) {
  if (argc != 4) return 2;
  int n = atoi(argv[1]);
  double seconds = atof(argv[2]);
  int rounds = atoi(argv[3]);
  if (n < 1 || n > MAXN) return 2;
  unsigned long long x = 0x2545F4914F6CDD1Dull;
  for (int k = 0; k < PT_STATES; k++)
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
  printf("{\"a\": \"flexjoint\", \"b\": \"casadi\", \"functions\": {");
  pt_pair("M", fj_mass, ca_M, seconds / 3, rounds, 1);
  pt_pair("n", fj_bias, ca_n, seconds / 3, rounds, 0);
  pt_pair("g", fj_gravity, ca_g, seconds / 3, rounds, 0);
  printf("}}\n");
  return 0;
}
