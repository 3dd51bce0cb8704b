/* Private helpers of the test_coupling*.c programs: structured grids with
 * linear shape functions written here (bar, Q4, H8 multilinear; T3, T4 as the
 * Kuhn/Freudenthal split of each cell), particle sets, and a dense reference
 * of B built from the paper's eqs. 49-54 -- independent of the code under
 * test.  Dense matrices are fine here (tests only). */
#ifndef TEST_COUPLING_COMMON_H
#define TEST_COUPLING_COMMON_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "demfem_coupling.h"

/* ---- random numbers (xorshift64*, deterministic) ---- */
static uint64_t tc_rng_state = 88172645463325252ull;
static inline double tc_rand(void) /* uniform [0, 1) */
{
  tc_rng_state ^= tc_rng_state >> 12;
  tc_rng_state ^= tc_rng_state << 25;
  tc_rng_state ^= tc_rng_state >> 27;
  return (double)((tc_rng_state * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}
static inline double tc_randu(void) { return 2.0 * tc_rand() - 1.0; } /* [-1, 1) */

/* ---- dense linear algebra ---- */
/* Solve A x = b (n x n row-major, copied), nrhs columns of b row-major [n][nrhs].
 * Returns 0 if singular. */
static inline int tc_dense_solve(int n, const double *A, int nrhs, double *b)
{
  double *a = malloc(sizeof(double) * (size_t)(n * n + 1));
  memcpy(a, A, sizeof(double) * (size_t)(n * n));
  for (int j = 0; j < n; ++j) {
    int p = j;
    for (int i = j + 1; i < n; ++i)
      if (fabs(a[i * n + j]) > fabs(a[p * n + j])) p = i;
    if (a[p * n + j] == 0.0) {
      free(a);
      return 0;
    }
    if (p != j) {
      for (int l = 0; l < n; ++l) {
        double t = a[j * n + l];
        a[j * n + l] = a[p * n + l];
        a[p * n + l] = t;
      }
      for (int l = 0; l < nrhs; ++l) {
        double t = b[j * nrhs + l];
        b[j * nrhs + l] = b[p * nrhs + l];
        b[p * nrhs + l] = t;
      }
    }
    for (int i = j + 1; i < n; ++i) {
      double f = a[i * n + j] / a[j * n + j];
      for (int l = j; l < n; ++l) a[i * n + l] -= f * a[j * n + l];
      for (int l = 0; l < nrhs; ++l) b[i * nrhs + l] -= f * b[j * nrhs + l];
    }
  }
  for (int i = n - 1; i >= 0; --i)
    for (int l = 0; l < nrhs; ++l) {
      double v = b[i * nrhs + l];
      for (int k = i + 1; k < n; ++k) v -= a[i * n + k] * b[k * nrhs + l];
      b[i * nrhs + l] = v / a[i * n + i];
    }
  free(a);
  return 1;
}

/* ---- structured grids with linear shape functions ---- */
typedef struct tc_grid {
  int dim, simplex;  /* simplex: Kuhn split into T3 / T4 (1d: bar either way) */
  int n[3];          /* cells per axis */
  double lo[3], h[3];
} tc_grid;

static inline int tc_grid_num_nodes(const tc_grid *g)
{
  int nn = 1;
  for (int d = 0; d < g->dim; ++d) nn *= g->n[d] + 1;
  return nn;
}
static inline int tc_grid_node(const tc_grid *g, const int *ijk)
{
  int id = 0, stride = 1;
  for (int d = 0; d < g->dim; ++d) {
    id += ijk[d] * stride;
    stride *= g->n[d] + 1;
  }
  return id;
}
static inline void tc_grid_coords(const tc_grid *g, int node, double *Y)
{
  for (int d = 0; d < g->dim; ++d) {
    int i = node % (g->n[d] + 1);
    node /= g->n[d] + 1;
    Y[d] = g->lo[d] + i * g->h[d];
  }
}
/* Nodes and shape-function values of the element containing X (points on
 * the boundary of the grid belong to the adjacent cell).  Returns the number
 * of element nodes, or 0 if X is outside the grid. */
static inline int tc_grid_shape(const tc_grid *g, const double *X, int *nodes, double *N)
{
  int c[3], ijk[3];
  double xi[3];
  for (int d = 0; d < g->dim; ++d) {
    double s = (X[d] - g->lo[d]) / g->h[d];
    if (s < 0.0 || s > g->n[d]) return 0;
    c[d] = (int)floor(s);
    if (c[d] >= g->n[d]) c[d] = g->n[d] - 1;
    xi[d] = s - c[d];
  }
  if (!g->simplex || g->dim == 1) {
    int nen = 1 << g->dim;
    for (int b = 0; b < nen; ++b) {
      double v = 1.0;
      for (int d = 0; d < g->dim; ++d) {
        int bit = (b >> d) & 1;
        ijk[d] = c[d] + bit;
        v *= bit ? xi[d] : 1.0 - xi[d];
      }
      nodes[b] = tc_grid_node(g, ijk);
      N[b] = v;
    }
    return nen;
  } else {
    int perm[3] = {0, 1, 2};
    /* sort axes by xi descending */
    for (int a = 0; a < g->dim; ++a)
      for (int b = a + 1; b < g->dim; ++b)
        if (xi[perm[b]] > xi[perm[a]]) {
          int t = perm[a];
          perm[a] = perm[b];
          perm[b] = t;
        }
    for (int d = 0; d < g->dim; ++d) ijk[d] = c[d];
    nodes[0] = tc_grid_node(g, ijk);
    N[0] = 1.0 - xi[perm[0]];
    for (int v = 1; v <= g->dim; ++v) {
      ijk[perm[v - 1]] += 1;
      nodes[v] = tc_grid_node(g, ijk);
      N[v] = xi[perm[v - 1]] - (v < g->dim ? xi[perm[v]] : 0.0);
    }
    return g->dim + 1;
  }
}

/* ---- a coupled problem ---- */
enum { TC_FREE = 0, TC_FIT = 1, TC_GHOST = 2 };

/* Build the dense Nfit / Ngh matrices too (tests); benchmarks turn this off. */
static int tc_build_dense = 1;

typedef struct tc_problem {
  tc_grid g;
  int ndof, ntrans;
  int nn, *role;          /* node roles */
  int npart;              /* all particles */
  double *X;              /* [npart][dim] */
  int *prole;             /* TC_FREE (not coupled), TC_FIT, TC_GHOST */
  int nfit, nghost, *fit, *ghost; /* particle ids */
  /* CSR (owned) */
  int32_t *fit_ptr, *fit_col, *gh_ptr, *gh_col;
  double *fit_val, *gh_val;
  /* dense shape matrices */
  double *Nfit;   /* [nfit][nn] */
  double *Ngh;    /* [nghost][nn] */
  demfem_csr_view Cfit, Cgh;
} tc_problem;

/* Particles on a jittered lattice of spacing dx covering [plo, phi] per
 * axis.  Nodes with Y_0 < xP are prescribed.  Particles with X_0 < xP are free
 * (fit if inside an element with a prescribed node), those with
 * xP <= X_0 < xO inside the grid are ghosts, others free. */
static inline void tc_problem_build(tc_problem *p, const tc_grid *g, int ndof, int ntrans, const double *plo,
                             const double *phi, double dx, double jitter, double xP, double xO)
{
  int cnt[3], total = 1, dim = g->dim;
  memset(p, 0, sizeof *p);
  p->g = *g;
  p->ndof = ndof;
  p->ntrans = ntrans;
  p->nn = tc_grid_num_nodes(g);
  p->role = calloc((size_t)p->nn, sizeof(int));
  for (int a = 0; a < p->nn; ++a) {
    double Y[3];
    tc_grid_coords(g, a, Y);
    p->role[a] = Y[0] < xP ? DEMFEM_NODE_PRESCRIBED : DEMFEM_NODE_FREE;
  }
  for (int d = 0; d < dim; ++d) {
    cnt[d] = (int)floor((phi[d] - plo[d]) / dx + 1e-9) + 1;
    total *= cnt[d];
  }
  p->npart = total;
  size_t nalloc = (size_t)(total > 0 ? total : 1) * 3u;
  p->X = calloc(nalloc, sizeof(double));
  p->prole = calloc(nalloc, sizeof(int));
  p->fit = calloc(nalloc, sizeof(int));
  p->ghost = calloc(nalloc, sizeof(int));
  for (int i = 0; i < total; ++i) {
    int r = i, nodes[8];
    double N[8], *X = p->X + (size_t)i * dim;
    for (int d = 0; d < dim; ++d) {
      int id = r % cnt[d];
      r /= cnt[d];
      X[d] = plo[d] + id * dx + jitter * dx * tc_randu();
      if (X[d] < plo[d]) X[d] = plo[d];
      if (X[d] > phi[d]) X[d] = phi[d];
    }
    int nen = tc_grid_shape(g, X, nodes, N);
    p->prole[i] = TC_FREE;
    if (nen && X[0] >= xP && X[0] < xO) {
      p->prole[i] = TC_GHOST;
      p->ghost[p->nghost++] = i;
    } else if (nen && X[0] < xP) {
      int anyp = 0;
      for (int b = 0; b < nen; ++b) anyp |= p->role[nodes[b]] == DEMFEM_NODE_PRESCRIBED;
      if (anyp) {
        p->prole[i] = TC_FIT;
        p->fit[p->nfit++] = i;
      }
    }
  }
  /* CSR and dense */
  for (int set = 0; set < 2; ++set) {
    int n = set ? p->nghost : p->nfit, *ids = set ? p->ghost : p->fit, nz = 0;
    int32_t *ptr = calloc((size_t)n + 1, sizeof(int32_t)), *col = calloc((size_t)n * 8 + 1, sizeof(int32_t));
    double *val = calloc((size_t)n * 8 + 1, sizeof(double));
    double *dense = tc_build_dense ? calloc((size_t)n * p->nn + 1, sizeof(double)) : NULL;
    for (int r = 0; r < n; ++r) {
      int nodes[8];
      double N[8];
      int nen = tc_grid_shape(g, p->X + (size_t)ids[r] * dim, nodes, N);
      for (int b = 0; b < nen; ++b) {
        col[nz] = nodes[b];
        val[nz++] = N[b];
        if (dense) dense[(size_t)r * p->nn + nodes[b]] += N[b];
      }
      ptr[r + 1] = nz;
    }
    if (set) {
      p->gh_ptr = ptr, p->gh_col = col, p->gh_val = val, p->Ngh = dense;
      p->Cgh.n_rows = n, p->Cgh.row_ptr = ptr, p->Cgh.cols = col, p->Cgh.vals = val;
    } else {
      p->fit_ptr = ptr, p->fit_col = col, p->fit_val = val, p->Nfit = dense;
      p->Cfit.n_rows = n, p->Cfit.row_ptr = ptr, p->Cfit.cols = col, p->Cfit.vals = val;
    }
  }
}

static inline void tc_problem_free(tc_problem *p)
{
  free(p->role);
  free(p->X);
  free(p->prole);
  free(p->fit);
  free(p->ghost);
  free(p->fit_ptr);
  free(p->fit_col);
  free(p->fit_val);
  free(p->gh_ptr);
  free(p->gh_col);
  free(p->gh_val);
  free(p->Nfit);
  free(p->Ngh);
}

/* ---- dense scalar B from eqs. 49-54 ----
 * x = (fit [nfit], free nodes [nf]); y = (fit, ghosts, free nodes, prescribed).
 * B_D^Q = G^-1 N_QD^^T (eq. 53 with N_QD^^-1 the least-squares inverse),
 * B_D^D = -B_D^Q N_QD (54), B_Q^Q = N_Q^D^ B_D^Q (51),
 * B_Q^D = N_Q^D - B_Q^Q N_QD (52). */
typedef struct tc_dense_B {
  int nx, ny, nf, np;
  int *fnode, *pnode; /* free / prescribed node ids in order */
  double *B;          /* [ny][nx] */
} tc_dense_B;

static inline void tc_dense_B_build(const tc_problem *p, tc_dense_B *db)
{
  int nf = 0, np = 0, nfit = p->nfit, ngh = p->nghost;
  db->fnode = calloc((size_t)p->nn, sizeof(int));
  db->pnode = calloc((size_t)p->nn, sizeof(int));
  for (int a = 0; a < p->nn; ++a) {
    if (p->role[a] == DEMFEM_NODE_PRESCRIBED)
      db->pnode[np++] = a;
    else
      db->fnode[nf++] = a;
  }
  db->nf = nf;
  db->np = np;
  db->nx = nfit + nf;
  db->ny = nfit + ngh + nf + np;
  db->B = calloc((size_t)db->ny * db->nx + 1, sizeof(double));
  double *G = calloc((size_t)np * np + 1, sizeof(double));
  double *BDQ = calloc((size_t)np * nfit + 1, sizeof(double)); /* G^-1 A^T */
  for (int j = 0; j < np; ++j)
    for (int l = 0; l < np; ++l)
      for (int i = 0; i < nfit; ++i)
        G[j * np + l] += p->Nfit[(size_t)i * p->nn + db->pnode[j]] * p->Nfit[(size_t)i * p->nn + db->pnode[l]];
  for (int j = 0; j < np; ++j)
    for (int i = 0; i < nfit; ++i) BDQ[(size_t)j * nfit + i] = p->Nfit[(size_t)i * p->nn + db->pnode[j]];
  if (np) tc_dense_solve(np, G, nfit, BDQ);
  /* rows */
  for (int i = 0; i < nfit; ++i) db->B[(size_t)i * db->nx + i] = 1.0;
  for (int a = 0; a < nf; ++a) db->B[(size_t)(nfit + ngh + a) * db->nx + nfit + a] = 1.0;
  for (int j = 0; j < np; ++j) {
    double *row = db->B + (size_t)(nfit + ngh + nf + j) * db->nx;
    for (int i = 0; i < nfit; ++i) row[i] = BDQ[(size_t)j * nfit + i];
    for (int a = 0; a < nf; ++a) {
      double v = 0.0;
      for (int i = 0; i < nfit; ++i) v -= BDQ[(size_t)j * nfit + i] * p->Nfit[(size_t)i * p->nn + db->fnode[a]];
      row[nfit + a] = v;
    }
  }
  for (int g = 0; g < ngh; ++g) {
    double *row = db->B + (size_t)(nfit + g) * db->nx;
    for (int a = 0; a < nf; ++a) row[nfit + a] = p->Ngh[(size_t)g * p->nn + db->fnode[a]];
    for (int j = 0; j < np; ++j) {
      double ngp = p->Ngh[(size_t)g * p->nn + db->pnode[j]];
      const double *prow = db->B + (size_t)(nfit + ngh + nf + j) * db->nx;
      if (ngp != 0.0)
        for (int c = 0; c < db->nx; ++c) row[c] += ngp * prow[c];
    }
  }
  free(G);
  free(BDQ);
}

static inline void tc_dense_B_free(tc_dense_B *db)
{
  free(db->fnode);
  free(db->pnode);
  free(db->B);
}

/* The standard small problems of the tests: which = 0 bar, 1 Q4, 2 T3, 3 H8,
 * 4 T4.  Grid 4 x 3 x 2 unit cells from 0; nodes x = 0, 1 prescribed
 * (x < 1.5), ghosts at 1.5 <= x < 3, particles from x = -0.6 (some outside
 * the mesh) to 2.9. */
static inline const char *tc_case_name(int which)
{
  static const char *names[] = {"bar", "Q4", "T3", "H8", "T4"};
  return names[which];
}

static inline void tc_setup_case(int which, tc_problem *p)
{
  tc_grid g;
  double plo[3] = {-0.6, 0.0, 0.0}, phi[3] = {2.9, 3.0, 2.0};
  int dim = which == 0 ? 1 : which <= 2 ? 2 : 3;
  int ndof = dim == 1 ? 1 : dim == 2 ? 3 : 6;
  memset(&g, 0, sizeof g);
  g.dim = dim;
  g.simplex = which == 2 || which == 4;
  g.n[0] = 4;
  g.n[1] = 3;
  g.n[2] = 2;
  for (int d = 0; d < 3; ++d) {
    g.lo[d] = 0.0;
    g.h[d] = 1.0;
  }
  tc_problem_build(p, &g, ndof, dim, plo, phi, dim == 3 ? 0.3 : 0.22, 0.3, 1.5, 3.0);
}

/* Random masses and inertias of a coupled problem; weights of the linear ramp
 * (step = 0) or the step (step = 1) on 1.5 <= x <= 3. */
typedef struct masses {
  double *fm, *fi, *fw, *gm, *gi, *gw, *nm, *ni;
} masses;

static inline void masses_make(const tc_problem *p, int step, masses *M)
{
  int dim = p->g.dim;
  M->fm = calloc((size_t)p->nfit + 1, 8), M->fi = calloc((size_t)p->nfit + 1, 8), M->fw = calloc((size_t)p->nfit + 1, 8);
  M->gm = calloc((size_t)p->nghost + 1, 8), M->gi = calloc((size_t)p->nghost + 1, 8);
  M->gw = calloc((size_t)p->nghost + 1, 8);
  M->nm = calloc((size_t)p->nn, 8), M->ni = calloc((size_t)p->nn, 8);
  for (int i = 0; i < p->nfit; ++i) M->fm[i] = 0.5 + tc_rand(), M->fi[i] = 0.05 + 0.1 * tc_rand(), M->fw[i] = 1.0;
  for (int i = 0; i < p->nghost; ++i) {
    double s = p->X[(size_t)p->ghost[i] * dim];
    M->gm[i] = 0.5 + tc_rand(), M->gi[i] = 0.05 + 0.1 * tc_rand();
    M->gw[i] = demfem_weight_profile_eval(step ? DEMFEM_WEIGHT_STEP : DEMFEM_WEIGHT_LINEAR, s, 1.5, 3.0);
  }
  for (int a = 0; a < p->nn; ++a) {
    double Y[3];
    tc_grid_coords(&p->g, a, Y);
    /* weighted nodal masses: zero where the support lies in P (x <= 0 here);
     * with the step weight every prescribed node (x < 1.5) has none */
    int zero = step ? Y[0] < 1.5 : Y[0] < 0.5;
    M->nm[a] = zero ? 0.0 : 0.2 + tc_rand();
    M->ni[a] = zero ? 0.0 : 0.02 + 0.01 * tc_rand();
  }
}

/* the diagonal of M_ss for the rotations, from eqs. 49-54: fit particle i's own weighted inertia,
 * or node a's plus w I N_a^2 of every ghost (the floor of the lumped rotational rows) */
static inline double tc_mss_diag_rot(const tc_problem *p, const masses *M, int is_fit, int idx)
{
  if (is_fit) return M->fw[idx] * M->fi[idx];
  double d = M->ni[idx];
  for (int g = 0; g < p->nghost; ++g) {
    double n = p->Ngh[(size_t)g * p->nn + idx];
    d += M->gw[g] * M->gi[g] * n * n;
  }
  return d;
}

static inline void masses_free(masses *M)
{
  free(M->fm), free(M->fi), free(M->fw), free(M->gm), free(M->gi), free(M->gw), free(M->nm), free(M->ni);
}

/* dense M_eff (nx x nx) for class cls (0 translations, 1 rotations) */
static inline double *tc_dense_meff(const tc_problem *p, const tc_dense_B *db, const masses *M, int cls)
{
  double *my = calloc((size_t)db->ny, 8), *Me = calloc((size_t)db->nx * db->nx, 8);
  int nfit = p->nfit, ngh = p->nghost;
  for (int i = 0; i < nfit; ++i) my[i] = M->fw[i] * (cls ? M->fi[i] : M->fm[i]);
  for (int i = 0; i < ngh; ++i) my[nfit + i] = M->gw[i] * (cls ? M->gi[i] : M->gm[i]);
  for (int a = 0; a < db->nf; ++a) my[nfit + ngh + a] = cls ? M->ni[db->fnode[a]] : M->nm[db->fnode[a]];
  for (int j = 0; j < db->np; ++j) my[nfit + ngh + db->nf + j] = cls ? M->ni[db->pnode[j]] : M->nm[db->pnode[j]];
  for (int r = 0; r < db->ny; ++r) {
    const double *Br = db->B + (size_t)r * db->nx;
    if (my[r] == 0.0) continue;
    for (int i = 0; i < db->nx; ++i)
      if (Br[i] != 0.0)
        for (int j = 0; j < db->nx; ++j) Me[(size_t)i * db->nx + j] += Br[i] * my[r] * Br[j];
  }
  free(my);
  return Me;
}


#endif
