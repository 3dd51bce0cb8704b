/* The mesh partition of a distributed continuum (demfem_partition.h), every rank played in
 * one process.
 *
 * Meshes: Q4 and T3 boxes (2d), an H8 box (3d).  Owners: slabs along x, a 2 x 2 grid,
 * and a scattered assignment (node id hashed to a rank: many partners per rank, nodes of
 * one element on up to npe ranks), on 1 to 5 ranks.  Checked on every rank:
 *   1. the local numbering: owned nodes first, then halo, each in increasing global id;
 *      local_index inverts it and is -1 for nodes not held;
 *   2. holding: exactly the elements with an owned node; every node of a held element is
 *      local; over all ranks every element is counted exactly once;
 *   3. the exchange: what rank a sends to b is, in the same order, what b receives from a;
 *      every halo node is received exactly once, from its owner; after one emulated
 *      exchange from garbage, every halo value equals its owner's;
 *   4. owner computes: the internal force K u of the local mesh (demfem_fe) at the owned
 *      nodes equals the global mesh's, for a random u (to 1e-13 of the largest force).
 * And errors: an owner out of range (the node named), a rank out of range. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "demfem_fe.h"
#include "demfem_partition.h"
#include "demfem_test.h"

static const demfem_material MAT = {.lambda = 2.0, .mu = 1.0, .kappa = 0.5, .alpha = 0.1,
                                    .beta = 0.3, .gamma = 0.05, .rho = 2.0, .j = 0.1};

enum { SLABS, GRID, SCATTERED };

static int owner_of(int how, int nranks, const double *X, int dim, const double *lo,
                    const double *hi, int32_t n)
{
  double t[3];
  for (int d = 0; d < dim; d++) t[d] = (X[d] - lo[d]) / (hi[d] - lo[d]);
  if (how == SLABS) {
    int r = (int) (t[0] * nranks);
    return r < nranks ? r : nranks - 1;
  }
  if (how == GRID) { /* 2 x (nranks / 2) ranks in x and y (nranks even) */
    int ny = nranks / 2, ix = t[0] < 0.5 ? 0 : 1, iy = (int) (t[1] * ny);
    return ix * ny + (iy < ny ? iy : ny - 1);
  }
  return (int) ((uint32_t) n * 2654435761u % (uint32_t) nranks);
}

static void check_partition(demfem_elem_type type, int how, int nranks)
{
  const int dim = demfem_elem_dim(type), npe = demfem_elem_num_nodes(type);
  int32_t n[3] = {7, 5, 3};
  const double lo[3] = {0, 0, 0}, hi[3] = {3.5, 2.0, 1.2};
  demfem_error err;
  demfem_mesh *mesh = NULL;
  demfem_fe *fe = NULL;
  CHECK(demfem_mesh_create_box(type, n, lo, hi, NULL, &mesh, &err) == DEMFEM_OK);
  CHECK(demfem_fe_create(mesh, &MAT, &fe, &err) == DEMFEM_OK);
  if (!mesh || !fe) return;
  const int32_t nn = demfem_mesh_num_nodes(mesh), ne = demfem_mesh_num_elems(mesh);
  const int32_t *conn = demfem_mesh_connectivity(mesh);
  const double *X = demfem_mesh_coords(mesh);
  const int nd = demfem_fe_ndof_per_node(fe);
  int *owner = malloc((size_t) nn * sizeof *owner);
  double *u = malloc((size_t) nn * nd * sizeof *u), *F = malloc((size_t) nn * nd * sizeof *F);
  int *counted = calloc((size_t) ne, sizeof *counted);
  demfem_partition **part = calloc((size_t) nranks, sizeof *part);
  srand(12345);
  for (int32_t a = 0; a < nn; a++) owner[a] = owner_of(how, nranks, X + (size_t) a * dim, dim, lo, hi, a);
  for (int64_t k = 0; k < (int64_t) nn * nd; k++) u[k] = rand() / (double) RAND_MAX - 0.5;
  CHECK(demfem_fe_internal_force(fe, u, F, NULL, &err) == DEMFEM_OK);
  double fmax = 0.0;
  for (int64_t k = 0; k < (int64_t) nn * nd; k++) fmax = fmax > fabs(F[k]) ? fmax : fabs(F[k]);

  for (int r = 0; r < nranks; r++) {
    CHECK(demfem_partition_create(mesh, nranks, owner, r, &part[r], &err) == DEMFEM_OK);
    demfem_partition *p = part[r];
    if (!p) continue;
    const int32_t no = demfem_partition_num_owned(p), nl = demfem_partition_num_local(p);
    const int32_t *g = demfem_partition_local_nodes(p);
    /* 1. numbering */
    int ok = 1, nown = 0;
    for (int32_t a = 0; a < nn; a++) nown += owner[a] == r;
    CHECK(no == nown);
    for (int32_t l = 0; l < nl; l++) {
      ok &= (owner[g[l]] == r) == (l < no);
      if (l > 0 && l != no) ok &= g[l] > g[l - 1];
      ok &= demfem_partition_local_index(p, g[l]) == l;
    }
    CHECK(ok);
    /* 2. holding */
    const int32_t nh = demfem_partition_num_elems(p), *el = demfem_partition_elems(p);
    const unsigned char *cnt = demfem_partition_elem_counted(p);
    int32_t expect = 0, k = 0;
    ok = 1;
    for (int32_t e = 0; e < ne; e++) {
      int held = 0;
      for (int a = 0; a < npe; a++) held |= owner[conn[(size_t) e * npe + a]] == r;
      if (!held) continue;
      expect++;
      ok &= k < nh && el[k] == e;
      if (k < nh) counted[e] += cnt[k];
      for (int a = 0; a < npe; a++) ok &= demfem_partition_local_index(p, conn[(size_t) e * npe + a]) >= 0;
      k++;
    }
    CHECK(ok);
    CHECK(nh == expect);
    int held_nodes = 0;
    for (int32_t a = 0; a < nn; a++) held_nodes += demfem_partition_local_index(p, a) >= 0;
    CHECK(held_nodes == nl);
  }
  int once = 1;
  for (int32_t e = 0; e < ne; e++) once &= counted[e] == 1;
  CHECK(once);

  /* 3. the exchange, both sides */
  double **val = calloc((size_t) nranks, sizeof *val);
  for (int r = 0; r < nranks; r++) {
    if (!part[r]) continue;
    const int32_t nl = demfem_partition_num_local(part[r]), no = demfem_partition_num_owned(part[r]);
    const int32_t *g = demfem_partition_local_nodes(part[r]);
    val[r] = malloc((size_t) nl * nd * sizeof **val);
    for (int32_t l = 0; l < nl; l++)
      for (int c = 0; c < nd; c++) val[r][(size_t) l * nd + c] = l < no ? u[(size_t) g[l] * nd + c] : NAN;
  }
  int symmetric = 1, received_once = 1;
  for (int b = 0; b < nranks; b++) {
    if (!part[b]) continue;
    const demfem_partition *pb = part[b];
    const int32_t nl = demfem_partition_num_local(pb), no = demfem_partition_num_owned(pb);
    int *times = calloc((size_t) nl, sizeof *times);
    for (int k = 0; k < demfem_partition_num_neighbors(pb); k++) {
      const int a = demfem_partition_neighbor(pb, k);
      const int32_t *ri, *si = NULL;
      const int32_t m = demfem_partition_recv_list(pb, k, &ri);
      /* a's list for b */
      int32_t ms = 0;
      if (part[a])
        for (int j = 0; j < demfem_partition_num_neighbors(part[a]); j++)
          if (demfem_partition_neighbor(part[a], j) == b) ms = demfem_partition_send_list(part[a], j, &si);
      symmetric &= ms == m;
      for (int32_t i = 0; i < m && i < ms; i++) {
        const int32_t ga = demfem_partition_local_nodes(part[a])[si[i]];
        const int32_t gb = demfem_partition_local_nodes(pb)[ri[i]];
        symmetric &= ga == gb && owner[ga] == a && ri[i] >= no;
        times[ri[i]]++;
        for (int c = 0; c < nd; c++) val[b][(size_t) ri[i] * nd + c] = val[a][(size_t) si[i] * nd + c];
      }
    }
    for (int32_t l = no; l < nl; l++) received_once &= times[l] == 1;
    free(times);
  }
  CHECK(symmetric);
  CHECK(received_once);

  /* 4. owner computes */
  double worst = 0.0;
  int exchanged = 1;
  for (int r = 0; r < nranks; r++) {
    if (!part[r]) continue;
    demfem_mesh *lm = NULL;
    demfem_fe *lfe = NULL;
    CHECK(demfem_partition_local_mesh(part[r], mesh, &lm, &err) == DEMFEM_OK);
    CHECK(lm && demfem_fe_create(lm, &MAT, &lfe, &err) == DEMFEM_OK);
    const int32_t nl = demfem_partition_num_local(part[r]), no = demfem_partition_num_owned(part[r]);
    const int32_t *g = demfem_partition_local_nodes(part[r]);
    for (int64_t k = 0; k < (int64_t) nl * nd; k++)
      exchanged &= val[r][k] == u[(size_t) g[k / nd] * nd + k % nd];
    double *Fl = malloc((size_t) nl * nd * sizeof *Fl);
    if (lfe && demfem_fe_internal_force(lfe, val[r], Fl, NULL, &err) == DEMFEM_OK)
      for (int32_t l = 0; l < no; l++)
        for (int c = 0; c < nd; c++) {
          const double d = fabs(Fl[(size_t) l * nd + c] - F[(size_t) g[l] * nd + c]);
          worst = worst > d ? worst : d;
        }
    else
      CHECK(0);
    free(Fl);
    demfem_fe_destroy(lfe);
    demfem_mesh_destroy(lm);
  }
  CHECK(exchanged);
  CHECK(worst <= 1e-13 * fmax);
  printf("%s, owners %s, %d ranks: largest owned-node force difference %.2g of %.3g\n",
         demfem_elem_name(type), how == SLABS ? "slabs" : how == GRID ? "grid" : "scattered",
         nranks, worst, fmax);

  for (int r = 0; r < nranks; r++) {
    demfem_partition_destroy(part[r]);
    free(val[r]);
  }
  free(val);
  free(part);
  free(counted);
  free(owner);
  free(u);
  free(F);
  demfem_fe_destroy(fe);
  demfem_mesh_destroy(mesh);
}

static void bad_input(void)
{
  int32_t n[2] = {2, 2};
  const double lo[2] = {0, 0}, hi[2] = {1, 1};
  demfem_error err;
  demfem_mesh *mesh = NULL;
  demfem_partition *p = NULL;
  CHECK(demfem_mesh_create_box(DEMFEM_Q4, n, lo, hi, NULL, &mesh, &err) == DEMFEM_OK);
  int owner[9] = {0, 0, 0, 1, 1, 1, 0, 2, 0};
  CHECK(demfem_partition_create(mesh, 2, owner, 0, &p, &err) == DEMFEM_ERR_ARG);
  CHECK(p == NULL && strstr(err.message, "node 7 has owner 2") != NULL);
  owner[7] = 1;
  CHECK(demfem_partition_create(mesh, 2, owner, 2, &p, &err) == DEMFEM_ERR_ARG);
  CHECK(strstr(err.message, "rank 2 of 2") != NULL);
  CHECK(demfem_partition_create(mesh, 2, owner, 1, &p, &err) == DEMFEM_OK);
  demfem_partition_destroy(p);
  demfem_mesh_destroy(mesh);
}

int main(void)
{
  const demfem_elem_type types[3] = {DEMFEM_Q4, DEMFEM_T3, DEMFEM_H8};
  for (int t = 0; t < 3; t++)
    for (int P = 1; P <= 5; P++) {
      check_partition(types[t], SLABS, P);
      check_partition(types[t], SCATTERED, P);
      if (P % 2 == 0) check_partition(types[t], GRID, P);
    }
  bad_input();
  return demfem_test_summary("test_partition");
}
