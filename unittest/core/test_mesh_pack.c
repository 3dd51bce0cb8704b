/* demfem_mesh_pack / demfem_mesh_unpack (how fix demfem hands the Gmsh mesh
 * that rank 0 read to the other ranks): the unpacked mesh equals the packed
 * one bitwise (element type, coordinates, connectivity, every set's name,
 * ids and order, the face sets' stored orientation and adjacent elements),
 * checked field by field through the mesh API on the Gmsh reference meshes
 * of meshes/ and on box meshes with subsets; every malformed buffer
 * (each truncation, a trailing byte, another magic number, an id out of
 * range) is an error that leaves no mesh. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "demfem_gmsh.h"
#include "demfem_mesh.h"
#include "demfem_test.h"

static const demfem_set_kind KINDS[3] = {DEMFEM_SET_NODE, DEMFEM_SET_ELEM, DEMFEM_SET_FACE};

/* set `name` of kind k: its size and ids */
static void get_set(const demfem_mesh *m, demfem_set_kind k, const char *name, int32_t *n,
                    const int32_t **ids)
{
  demfem_error err;
  demfem_code rc = k == DEMFEM_SET_NODE   ? demfem_mesh_node_set(m, name, n, ids, &err)
                   : k == DEMFEM_SET_ELEM ? demfem_mesh_elem_set(m, name, n, ids, &err)
                                          : demfem_mesh_face_set(m, name, n, ids, &err);
  CHECK(rc == DEMFEM_OK);
}

/* a and b are equal bitwise, field by field; counts the sets compared */
static void check_same(const demfem_mesh *a, const demfem_mesh *b, int nsets[3])
{
  CHECK(demfem_mesh_elem_type(a) == demfem_mesh_elem_type(b));
  CHECK(demfem_mesh_dim(a) == demfem_mesh_dim(b));
  CHECK(demfem_mesh_num_nodes(a) == demfem_mesh_num_nodes(b));
  CHECK(demfem_mesh_num_elems(a) == demfem_mesh_num_elems(b));
  if (demfem_mesh_num_nodes(a) != demfem_mesh_num_nodes(b) ||
      demfem_mesh_num_elems(a) != demfem_mesh_num_elems(b))
    return;
  const int dim = demfem_mesh_dim(a), npe = demfem_elem_num_nodes(demfem_mesh_elem_type(a));
  const int npf = demfem_elem_face_num_nodes(demfem_mesh_elem_type(a));
  CHECK(memcmp(demfem_mesh_coords(a), demfem_mesh_coords(b),
               (size_t)demfem_mesh_num_nodes(a) * dim * sizeof(double)) == 0);
  CHECK(memcmp(demfem_mesh_connectivity(a), demfem_mesh_connectivity(b),
               (size_t)demfem_mesh_num_elems(a) * npe * sizeof(int32_t)) == 0);
  for (int k = 0; k < 3; ++k) {
    const int ns = demfem_mesh_num_sets(a, KINDS[k]);
    CHECK(demfem_mesh_num_sets(b, KINDS[k]) == ns);
    for (int i = 0; i < ns; ++i) {
      const char *name = demfem_mesh_set_name(a, KINDS[k], i);
      const char *bname = demfem_mesh_set_name(b, KINDS[k], i);
      CHECK(bname && strcmp(name, bname) == 0);
      if (!bname || strcmp(name, bname)) continue;
      int32_t na = -1, nb = -2;
      const int32_t *ia = NULL, *ib = NULL;
      get_set(a, KINDS[k], name, &na, &ia);
      get_set(b, KINDS[k], name, &nb, &ib);
      CHECK(na == nb);
      if (na != nb) continue;
      const size_t w = KINDS[k] == DEMFEM_SET_FACE ? (size_t)npf : 1;
      CHECK(na == 0 || memcmp(ia, ib, (size_t)na * w * sizeof *ia) == 0);
      if (KINDS[k] == DEMFEM_SET_FACE) {
        demfem_error err;
        CHECK(demfem_mesh_face_set_elems(a, name, &na, &ia, &err) == DEMFEM_OK);
        CHECK(demfem_mesh_face_set_elems(b, name, &nb, &ib, &err) == DEMFEM_OK);
        CHECK(na == nb && (na == 0 || memcmp(ia, ib, (size_t)na * sizeof *ia) == 0));
      }
      nsets[k]++;
    }
  }
}

/* pack m into a new buffer of *size bytes */
static unsigned char *pack(const demfem_mesh *m, size_t *size)
{
  demfem_error err;
  *size = demfem_mesh_packed_size(m);
  unsigned char *buf = malloc(*size);
  CHECK(buf && demfem_mesh_pack(m, buf, *size, &err) == DEMFEM_OK);
  return buf;
}

/* pack, unpack, compare; and the repacked buffer equals the first byte for byte */
static void round_trip(const demfem_mesh *m, const char *what, int nsets[3])
{
  size_t size, size2;
  unsigned char *buf = pack(m, &size);
  demfem_mesh *u = NULL;
  demfem_error err;
  demfem_code rc = demfem_mesh_unpack(buf, size, &u, &err);
  if (rc) fprintf(stderr, "%s: %s\n", what, err.message);
  CHECK(rc == DEMFEM_OK && u);
  if (u) {
    check_same(m, u, nsets);
    unsigned char *buf2 = pack(u, &size2);
    CHECK(size2 == size && memcmp(buf, buf2, size) == 0);
    free(buf2);
  }
  printf("  %-28s %6zu bytes, %d nodes, %d elements, sets %d/%d/%d: same\n", what, size,
         (int)demfem_mesh_num_nodes(m), (int)demfem_mesh_num_elems(m),
         demfem_mesh_num_sets(m, DEMFEM_SET_NODE), demfem_mesh_num_sets(m, DEMFEM_SET_ELEM),
         demfem_mesh_num_sets(m, DEMFEM_SET_FACE));
  demfem_mesh_destroy(u);
  free(buf);
}

static void test_gmsh_meshes(void)
{
  static const char *const files[] = {
      "meshes/quad2d_v41.msh", "meshes/tri2d_v22.msh",    "meshes/hex3d_v41.msh",
      "meshes/tet3d_v41.msh",  "meshes/gmsh_quad_v41.msh", "meshes/gmsh_tri_v41.msh",
      "meshes/gmsh_tet_v41.msh", "meshes/gmsh_hex_v22.msh"};
  int nsets[3] = {0, 0, 0};
  for (size_t f = 0; f < sizeof files / sizeof *files; ++f) {
    demfem_mesh *m = NULL;
    demfem_error err;
    demfem_code rc = demfem_gmsh_read(files[f], &m, &err);
    if (rc) fprintf(stderr, "%s: %s\n", files[f], err.message);
    CHECK(rc == DEMFEM_OK);
    if (m) round_trip(m, files[f] + 7, nsets);
    demfem_mesh_destroy(m);
  }
  /* the comparison saw sets of every kind */
  CHECK(nsets[0] >= 8 && nsets[1] >= 8 && nsets[2] >= 8);
}

/* box meshes with a subset, 2d and 3d; and sets added by hand: an empty one,
 * an interior face (two adjacent elements), ids in no particular order */
static void test_box_meshes(void)
{
  int nsets[3] = {0, 0, 0};
  const int32_t n[3] = {3, 2, 2};
  const double lo[3] = {0, 0, 0}, hi[3] = {1.5, 1, 1}, g[3] = {2.0, 0.5, 1.0};
  const double plo[3] = {0.2, -HUGE_VAL, -HUGE_VAL}, phi[3] = {1.1, HUGE_VAL, HUGE_VAL};
  static const demfem_elem_type types[4] = {DEMFEM_T3, DEMFEM_Q4, DEMFEM_T4, DEMFEM_H8};
  for (int t = 0; t < 4; ++t) {
    demfem_mesh *m = NULL;
    demfem_error err;
    CHECK(demfem_mesh_create_box(types[t], n, lo, hi, g, &m, &err) == DEMFEM_OK);
    if (!m) continue;
    CHECK(demfem_mesh_add_subset(m, "part", "yhi", plo, phi, NULL, NULL, &err) == DEMFEM_OK);
    const int32_t nodes[3] = {5, 0, 3}, elems[2] = {1, 0};
    CHECK(demfem_mesh_add_node_set(m, "picked", 3, nodes, &err) == DEMFEM_OK);
    CHECK(demfem_mesh_add_node_set(m, "empty", 0, NULL, &err) == DEMFEM_OK);
    CHECK(demfem_mesh_add_elem_set(m, "two", 2, elems, &err) == DEMFEM_OK);
    if (types[t] == DEMFEM_Q4) {
      /* the edge between elements 0 and 1 (nodes 1 and 5), given in the order of element 1 */
      const int32_t face[2] = {5, 1};
      CHECK(demfem_mesh_add_face_set(m, "inner", 1, face, &err) == DEMFEM_OK);
    }
    round_trip(m, demfem_elem_name(types[t]), nsets);
    demfem_mesh_destroy(m);
  }
  CHECK(nsets[0] >= 4 * 8 && nsets[1] >= 4 * 2 && nsets[2] >= 4 * 5);
}

static void test_bad_buffers(void)
{
  demfem_mesh *m = NULL;
  demfem_error err;
  CHECK(demfem_gmsh_read("meshes/quad2d_v41.msh", &m, &err) == DEMFEM_OK);
  if (!m) return;
  size_t size;
  unsigned char *buf = pack(m, &size);
  demfem_mesh *u = m; /* must be set to NULL by every failure */

  /* too small a buffer to pack into */
  CHECK(demfem_mesh_pack(m, buf, size - 1, &err) == DEMFEM_ERR_ARG);

  /* every truncation (ASan checks that none is read past) */
  int all_fail = 1;
  for (size_t len = 0; len < size; ++len) {
    unsigned char *cut = malloc(len + 1);
    memcpy(cut, buf, len);
    demfem_code rc = demfem_mesh_unpack(cut, len, &u, &err);
    if (rc != DEMFEM_ERR_PARSE || u) all_fail = 0;
    free(cut);
  }
  CHECK(all_fail);
  printf("  every one of the %zu truncations: DEMFEM_ERR_PARSE (last: %s)\n", size, err.message);

  /* a byte after the mesh */
  unsigned char *longer = malloc(size + 1);
  memcpy(longer, buf, size);
  longer[size] = 0;
  CHECK(demfem_mesh_unpack(longer, size + 1, &u, &err) == DEMFEM_ERR_PARSE && !u);
  CHECK(strstr(err.message, "1 bytes after the mesh") != NULL);
  free(longer);

  /* another magic number (e.g. the other byte order) */
  buf[0] ^= 0xff;
  CHECK(demfem_mesh_unpack(buf, size, &u, &err) == DEMFEM_ERR_PARSE && !u);
  CHECK(strstr(err.message, "not a packed mesh") != NULL);
  buf[0] ^= 0xff;

  /* the last int32, the adjacent element of the last face of the last set: out of range */
  int32_t bad = demfem_mesh_num_nodes(m) + demfem_mesh_num_elems(m);
  memcpy(buf + size - sizeof bad, &bad, sizeof bad);
  CHECK(demfem_mesh_unpack(buf, size, &u, &err) == DEMFEM_ERR_PARSE && !u);
  CHECK(strstr(err.message, "out of range") != NULL);
  printf("  id out of range: %s\n", err.message);

  /* a corrupted coordinate that inverts an element: demfem_mesh_create's check */
  free(buf);
  buf = pack(m, &size);
  double x;
  const size_t at = 7 * sizeof(int32_t); /* node 0's x */
  memcpy(&x, buf + at, sizeof x);
  x += 100.0;
  memcpy(buf + at, &x, sizeof x);
  CHECK(demfem_mesh_unpack(buf, size, &u, &err) == DEMFEM_ERR_MESH && !u);
  printf("  moved node: %s\n", err.message);
  free(buf);
  demfem_mesh_destroy(m);
}

int main(void)
{
  test_gmsh_meshes();
  test_box_meshes();
  test_bad_buffers();
  return demfem_test_summary("test_mesh_pack");
}
